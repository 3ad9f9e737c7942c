//! Time `tss2rmat`'s core against the 3D Delaunay that feeds it, in one run on one
//! surface (`scripts/compare/rmat.sh` runs it; figures in docs/benchmarks.md):
//!
//! `cargo run --release -p quarry-core --example rmat -- INPUT [--threads T] [--runs R]`
//!
//! INPUT is `tunnels:N` (the demo network at about N points, reconstructed closed
//! first, untimed) or a closed mesh file. Each run times, on the surface's vertices:
//! `delaunay3` alone, then the whole of `rmat` (tetrahedra, poles, reduction), and
//! prints wall and CPU seconds, their ratio and the skeleton's counts.

use quarry_core::DVec3;
use quarry_core::analyse::rmat::{RmatKind, RmatOptions, rmat};
use quarry_core::demo::{TunnelOptions, tunnel_points};
use quarry_core::mesh::Mesh;
use quarry_core::read::{ReadOptions, read};
use quarry_core::reconstruct::delaunay3::{Delaunay3Options, delaunay3};
use quarry_core::reconstruct::{ClosedOptions, closed};
use std::time::Instant;

mod common;
use common::cpu_seconds;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let spec = args.next().ok_or("usage: rmat INPUT [--threads T] [--runs R]")?;
    let (mut threads, mut runs) = (1usize, 1usize);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--threads" => threads = args.next().ok_or("--threads needs a number")?.parse()?,
            "--runs" => runs = args.next().ok_or("--runs needs a number")?.parse()?,
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
    let mesh = if let Some(n) = spec.strip_prefix("tunnels:") {
        let t = tunnel_points(&TunnelOptions::with_points(n.parse()?));
        let o = t.origin;
        let pts: Vec<DVec3> = t.points.iter().map(|p| *p - o).collect();
        pool.install(|| closed(&pts, &ClosedOptions::default()))?.0
    } else {
        let bytes = std::fs::read(&spec)?;
        let s = read(&spec, &bytes, &ReadOptions::default())?;
        let mut m = Mesh::new(s.vertices, s.triangles);
        let c = m.bounds().center();
        for p in &mut m.vertices {
            *p -= c;
        }
        m
    };
    let mut dopts = Delaunay3Options::default();
    dopts.threads = threads;
    let mut ropts = RmatOptions::default();
    ropts.tets.delaunay.threads = threads;
    for _ in 0..runs {
        let (start, cpu0) = (Instant::now(), cpu_seconds());
        let dt = pool.install(|| delaunay3(&mesh.vertices, &dopts))?;
        let (d_wall, d_cpu) = (start.elapsed().as_secs_f64(), cpu_seconds() - cpu0);
        let (start, cpu0) = (Instant::now(), cpu_seconds());
        let r = pool.install(|| rmat(&mesh, &ropts))?;
        let (r_wall, r_cpu) = (start.elapsed().as_secs_f64(), cpu_seconds() - cpu0);
        println!(
            "points {}  delaunay3 {d_wall:.4} s cpu {d_cpu:.4} s ({} tets)  rmat {r_wall:.4} s cpu {r_cpu:.4} s  ratio wall {:.2} cpu {:.2}  nodes {} (junctions {}, corners {}, ends {}) segments {} poles {} spikes {}",
            mesh.vertices.len(),
            dt.finite_count(),
            r_wall / d_wall,
            r_cpu / d_cpu,
            r.nodes.len(),
            r.count(RmatKind::Junction),
            r.count(RmatKind::Corner),
            r.count(RmatKind::End),
            r.segments.len(),
            r.poles,
            r.spikes
        );
    }
    Ok(())
}
