//! Time `tss2rmat`'s core against the 3D Delaunay that feeds it, in one run on one
//! surface (`scripts/compare/rmat.sh` runs it; figures in docs/benchmarks.md):
//!
//! `cargo run --release -p quarry-core --example rmat -- INPUT [--threads T] [--runs R]
//! [--quality | --conforming] [--centroids | --corners | --slabs | --surface]`
//!
//! INPUT is `tunnels:N` (the demo network at about N points, reconstructed closed
//! first, untimed) or a closed mesh file. Each run times, on the surface's vertices:
//! `delaunay3` alone, then the whole of `rmat` (tetrahedra, poles, reduction), and
//! prints wall and CPU seconds (tetrahedra and reduction apart), their ratio and the
//! skeleton's counts; for `tunnels:N` also each generator node's nearest skeleton node.
//! The default is `tss2rmat`'s ([`RmatOptions::default`]: a closed reconstruction's
//! Delaunay tetrahedra as they are, cut into slabs); `--quality` refines the tetrahedra
//! first, `--conforming` never does; `--centroids`, `--corners`, `--slabs`, `--surface`
//! choose the [`SliceOrder`].

use quarry_core::DVec3;
use quarry_core::analyse::rmat::{RmatKind, RmatOptions, SliceOrder, reduce};
use quarry_core::analyse::tets::{QualityBound, tetrahedralize};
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
    let (mut threads, mut runs, mut quality, mut ordering) = (1usize, 1usize, None, SliceOrder::Auto);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--quality" => quality = Some(true),
            "--conforming" => quality = Some(false),
            "--surface" => ordering = SliceOrder::Surface,
            "--corners" => ordering = SliceOrder::Corners,
            "--centroids" => ordering = SliceOrder::Centroids,
            "--slabs" => ordering = SliceOrder::Slabs,
            "--threads" => threads = args.next().ok_or("--threads needs a number")?.parse()?,
            "--runs" => runs = args.next().ok_or("--runs needs a number")?.parse()?,
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
    let mut layout = None;
    let mesh = if let Some(n) = spec.strip_prefix("tunnels:") {
        let t = tunnel_points(&TunnelOptions::with_points(n.parse()?));
        let o = t.origin;
        layout = Some(t.layout.clone());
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
    ropts.ordering = ordering;
    match quality {
        Some(true) => {
            ropts.tets.quality = Some(QualityBound::default());
            ropts.tets.delaunay_first = false;
        }
        Some(false) => ropts.tets.quality = None,
        None => {}
    }
    for _ in 0..runs {
        let (start, cpu0) = (Instant::now(), cpu_seconds());
        let dt = pool.install(|| delaunay3(&mesh.vertices, &dopts))?;
        let (d_wall, d_cpu) = (start.elapsed().as_secs_f64(), cpu_seconds() - cpu0);
        let (start, cpu0) = (Instant::now(), cpu_seconds());
        let tets = pool.install(|| tetrahedralize(&mesh, &ropts.tets))?;
        let (t_wall, t_cpu) = (start.elapsed().as_secs_f64(), cpu_seconds() - cpu0);
        let r = pool.install(|| reduce(&tets, &ropts))?.0;
        let (r_wall, r_cpu) = (start.elapsed().as_secs_f64(), cpu_seconds() - cpu0);
        println!(
            "  tetrahedra {t_wall:.4} s cpu {t_cpu:.4} s ({} inside, {} added on the surface, {} inside)  reduction {:.4} s cpu {:.4} s",
            tets.tets.len(),
            tets.steiner,
            tets.inside,
            r_wall - t_wall,
            r_cpu - t_cpu
        );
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
        println!("  scale {:.3} slices {}", r.scale, r.slices);
        for (i, g) in r.segments.iter().enumerate() {
            println!("  segment {i}: {} - {} length {:.2}", g.from, g.to, r.length(i));
        }
        if let Some(l) = &layout {
            let deg = l.degrees();
            for (i, g) in l.nodes.iter().enumerate() {
                let (k, d) = r
                    .nodes
                    .iter()
                    .enumerate()
                    .map(|(k, n)| (k, n.position.distance(g.position)))
                    .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
                println!(
                    "  generator node {i} degree {} -> node {k} {:?} at {d:.2}",
                    deg[i], r.nodes[k].kind
                );
            }
            for (k, n) in r.nodes.iter().enumerate() {
                let d = l.nodes.iter().map(|g| n.position.distance(g.position)).fold(f64::INFINITY, f64::min);
                println!(
                    "  node {k} {:?} {:.1} {:.1} {:.1} r {:.2}: nearest generator node {d:.2}",
                    n.kind, n.position.x, n.position.y, n.position.z, n.radius
                );
            }
        }
    }
    Ok(())
}
