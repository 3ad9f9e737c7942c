//! Time the closed-surface reconstruction on one point set (the peer comparison in
//! `CLOSED=1 scripts/compare/delaunay3.sh` runs this beside CGAL's advancing front):
//!
//! `cargo run --release -p quarry-core --example closed -- INPUT [--threads T] [--runs R] [--obj OUT.obj]`
//!
//! INPUT is a point or mesh file (its vertices are the points; a mesh's own volume
//! is printed as the reference) or `tunnels:N` (the demo network at about N points,
//! its exact volume the reference). Prints seconds, triangles, surfaces, genus,
//! volume and its error against the reference, and the report.

use quarry_core::DVec3;
use quarry_core::demo::{TunnelOptions, tunnel_points};
use quarry_core::mesh::Mesh;
use quarry_core::read::{ReadOptions, read};
use quarry_core::reconstruct::{ClosedOptions, closed};
use std::time::Instant;

mod common;
use common::cpu_seconds;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let spec = args.next().ok_or("usage: closed INPUT [--threads T] [--runs R] [--obj OUT.obj]")?;
    let (mut threads, mut runs, mut obj) = (1usize, 1usize, None);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--threads" => threads = args.next().ok_or("--threads needs a number")?.parse()?,
            "--runs" => runs = args.next().ok_or("--runs needs a number")?.parse()?,
            "--obj" => obj = Some(args.next().ok_or("--obj needs a file")?),
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    let (mut pts, reference) = if let Some(n) = spec.strip_prefix("tunnels:") {
        let t = tunnel_points(&TunnelOptions::with_points(n.parse()?));
        let o = t.origin;
        (t.points.iter().map(|p| *p - o).collect::<Vec<DVec3>>(), Some(t.volume))
    } else {
        let bytes = std::fs::read(&spec)?;
        let s = read(&spec, &bytes, &ReadOptions::default())?;
        let reference = (!s.triangles.is_empty())
            .then(|| Mesh::new(s.vertices.clone(), s.triangles.clone()).signed_volume());
        (s.vertices, reference)
    };
    common::centre(&mut pts);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
    let mut opts = ClosedOptions::default();
    opts.delaunay.threads = threads;
    for _ in 0..runs {
        let (start, cpu0) = (Instant::now(), cpu_seconds());
        let (mesh, report, warnings) = pool.install(|| closed(&pts, &opts))?;
        let secs = start.elapsed().as_secs_f64();
        let cpu = cpu_seconds() - cpu0;
        let v = mesh.signed_volume();
        let err = reference
            .map_or(String::new(), |r| format!("  reference {r:.3}  error {:+.3} %", (v / r - 1.0) * 100.0));
        println!(
            "quarry closed {secs:.4} s  cpu {cpu:.4} s  points {}  triangles {}  surfaces {}  genus {}  volume {v:.3}{err}  area {:.3}",
            pts.len(),
            mesh.triangles.len(),
            report.surfaces,
            report.genus,
            mesh.area()
        );
        println!(
            "  tets {}  inside {}  islands {}  bubbles {}  mended {:?}  unused {}  bridged {}",
            report.tets,
            report.inside,
            report.islands,
            report.bubbles,
            report.mended,
            report.unused_samples(),
            report.bridging_triangles()
        );
        for w in &warnings {
            println!("  warning: {w}");
        }
        if let Some(path) = &obj {
            let mut s = String::new();
            for p in &mesh.vertices {
                s.push_str(&format!("v {} {} {}\n", p.x, p.y, p.z));
            }
            for t in &mesh.triangles {
                s.push_str(&format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1));
            }
            std::fs::write(path, s)?;
        }
    }
    Ok(())
}
