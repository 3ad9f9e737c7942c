//! Time `tss2tets`' core on one closed surface, and say how good its tetrahedra are
//! (issue 8; `scripts/compare/tets.sh` runs TetGen beside it):
//!
//! `cargo run --release -p quarry-core --example tets -- INPUT [--rmat] [--write F.obj] [--runs R] [-q RATIO] [-d DEGREES]`
//!
//! INPUT is `mine` (the demo mine of 6,813 points as the page keeps it: the closed
//! reconstruction, simplified to the default tolerance), `tunnels:N` (the demo network
//! at about N points, reconstructed closed, not simplified) or a closed mesh file.
//! `--write` saves the surface (OBJ) for TetGen and the tests; `--rmat` also times the
//! skeleton on it.

use quarry_core::analyse::rmat::{RmatKind, RmatOptions, rmat};
use quarry_core::analyse::tets::{QualityBound, TetOptions, tetrahedralize};
use quarry_core::demo::{TunnelOptions, tunnel_points, tunnels};
use quarry_core::mesh::Mesh;
use quarry_core::pipeline::{ConvertOptions, Input, read_inputs, simplify_surface, split_tolerance, surface};
use quarry_core::read::{ReadOptions, read};
use quarry_core::reconstruct::{ClosedOptions, closed};
use std::time::Instant;

mod common;
use common::cpu_seconds;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let spec =
        args.next().ok_or("usage: tets INPUT [--rmat] [--write F.obj] [--runs R] [-q RATIO] [-d DEGREES]")?;
    let (mut runs, mut with_rmat, mut write, mut ratio, mut dihedral) = (1usize, false, None, 2.0, 0.0);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--runs" => runs = args.next().ok_or("--runs needs a number")?.parse()?,
            "--rmat" => with_rmat = true,
            "--write" => write = Some(args.next().ok_or("--write needs a file")?),
            "-q" => ratio = args.next().ok_or("-q needs a ratio")?.parse()?,
            "-d" => dihedral = args.next().ok_or("-d needs an angle")?.parse()?,
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    let mesh = if spec == "mine" {
        let opts = ConvertOptions::default();
        let input = Input::new("demo-mine.xyz", tunnels(&TunnelOptions::with_points(6_813)));
        let (surveys, _) = read_inputs(&[input], &opts, &mut quarry_core::NoProgress)?;
        let mut warnings = Vec::new();
        let s = surface(&surveys, &opts, &mut quarry_core::NoProgress, &mut warnings)?;
        let (tol, _, most) =
            split_tolerance(opts.tolerance, s.mesh.median_edge_length(), s.mesh.triangles.len());
        simplify_surface(s.mesh, tol, most, &mut quarry_core::NoProgress).0
    } else if let Some(n) = spec.strip_prefix("tunnels:") {
        let t = tunnel_points(&TunnelOptions::with_points(n.parse()?));
        let o = t.origin;
        let pts: Vec<_> = t.points.iter().map(|p| *p - o).collect();
        closed(&pts, &ClosedOptions::default())?.0
    } else {
        let bytes = std::fs::read(&spec)?;
        let s = read(&spec, &bytes, &ReadOptions::default())?;
        Mesh::new(s.vertices, s.triangles)
    };
    if let Some(path) = write {
        let comment = format!("quarry {spec}: {} triangles", mesh.triangles.len());
        std::fs::write(
            &path,
            quarry_core::write::obj::write_mesh(&mesh.vertices, &mesh.triangles, &comment),
        )?;
    }
    let mut topts = TetOptions::default();
    topts.quality = Some(QualityBound { radius_edge: ratio, min_dihedral: dihedral });
    for _ in 0..runs {
        let (start, cpu0) = (Instant::now(), cpu_seconds());
        let t = tetrahedralize(&mesh, &topts)?;
        let (wall, cpu) = (start.elapsed().as_secs_f64(), cpu_seconds() - cpu0);
        let exact = quarry_core::analyse::measures::signed_volume(&mesh).abs();
        println!(
            "{} triangles: tets {wall:.3} s cpu {cpu:.3} s, {} tetrahedra, {} points (+{} surface, +{} inside), volume {:.6e} vs {:.6e} ({:.2e} rel), {} unrefined, {:?}, {:?}",
            mesh.triangles.len(),
            t.tets.len(),
            t.points.len(),
            t.steiner,
            t.inside,
            t.volume(),
            exact,
            (t.volume() - exact).abs() / exact,
            t.unrefined,
            t.flips,
            t.quality()
        );
        if with_rmat {
            let (start, cpu0) = (Instant::now(), cpu_seconds());
            let r = rmat(&mesh, &RmatOptions::default())?;
            println!(
                "rmat {:.3} s cpu {:.3} s: nodes {} (junctions {}, corners {}, ends {}) segments {}",
                start.elapsed().as_secs_f64(),
                cpu_seconds() - cpu0,
                r.nodes.len(),
                r.count(RmatKind::Junction),
                r.count(RmatKind::Corner),
                r.count(RmatKind::End),
                r.segments.len()
            );
        }
    }
    Ok(())
}
