//! Time the 3D Delaunay tetrahedralization on one point set (the peer comparison in
//! `scripts/compare/delaunay3.sh` runs this beside CGAL and scipy):
//!
//! `cargo run --release -p quarry-core --example delaunay3 -- INPUT [--threads T] [--runs R] [--check] [--digest]`
//!
//! INPUT is a point file (any format `read::read` takes), `random:N` (N uniform
//! points in the unit cube, seeded), or `tunnels:N` (the demo tunnel network at about
//! N points). The points are shifted to their bounding box's centre first, as the
//! pipeline does. Prints one line per run: seconds, points, finite tetrahedra;
//! `--digest` adds a hash of the whole output (equal hashes: byte-identical output).

use quarry_core::DVec3;
use quarry_core::demo::{TunnelOptions, tunnel_points};
use quarry_core::read::{ReadOptions, read};
use quarry_core::reconstruct::delaunay3::{Delaunay3Options, delaunay3};
use std::time::Instant;

mod common;
use common::cpu_seconds;

fn points(spec: &str) -> Result<Vec<DVec3>, Box<dyn std::error::Error>> {
    if let Some(n) = spec.strip_prefix("random:") {
        let n: usize = n.parse()?;
        let mut s = 12345u64;
        let mut next = || {
            s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = s;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        };
        return Ok((0..n).map(|_| DVec3::new(next(), next(), next())).collect());
    }
    if let Some(n) = spec.strip_prefix("tunnels:") {
        let t = tunnel_points(&TunnelOptions::with_points(n.parse()?));
        return Ok(t.points);
    }
    let bytes = std::fs::read(spec)?;
    Ok(read(spec, &bytes, &ReadOptions::default())?.vertices)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let spec = args.next().ok_or("usage: delaunay3 INPUT [--threads T] [--runs R] [--check] [--digest]")?;
    let (mut threads, mut runs, mut check, mut digest) = (1usize, 1usize, false, false);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--threads" => threads = args.next().ok_or("--threads needs a number")?.parse()?,
            "--runs" => runs = args.next().ok_or("--runs needs a number")?.parse()?,
            "--check" => check = true,
            "--digest" => digest = true,
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    let mut pts = points(&spec)?;
    common::centre(&mut pts);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
    let mut opts = Delaunay3Options::default();
    opts.threads = threads;
    for _ in 0..runs {
        let (start, cpu0) = (Instant::now(), cpu_seconds());
        let dt = pool.install(|| delaunay3(&pts, &opts))?;
        let secs = start.elapsed().as_secs_f64();
        let cpu = cpu_seconds() - cpu0;
        println!(
            "quarry delaunay3 {secs:.4} s  cpu {cpu:.4} s  points {}  finite tets {}  repeated {}  threads {threads}",
            pts.len(),
            dt.finite_count(),
            dt.duplicates().len()
        );
        if digest {
            // FNV-1a over every array of the output: equal digests, equal bytes.
            let mut h = 0xcbf2_9ce4_8422_2325u64;
            let words = dt.tets().iter().chain(dt.neighbours()).flatten().copied();
            let dups = dt.duplicates().iter().flat_map(|d| [d.point, d.vertex]);
            for w in words.chain(dups) {
                for b in w.to_le_bytes() {
                    h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
                }
            }
            println!("digest {h:016x}  tets {}", dt.tets().len());
        }
        if check {
            let problems = dt.sanity_check();
            println!(
                "sanity check: {} problems {:?}",
                problems.len(),
                problems.iter().take(5).collect::<Vec<_>>()
            );
        }
    }
    Ok(())
}
