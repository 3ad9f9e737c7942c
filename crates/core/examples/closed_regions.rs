//! The closed reconstruction serially and in k-d regions, on 1 and 2 threads, with a
//! check that the surfaces are equal:
//! `cargo run --release -p quarry-core --example closed_regions -- tunnels:POINTS|FILE [MAX_POINTS] [RUNS] [THREADS]`
//! (`tunnels:1000000` is the 1M-point tunnel cloud). With `ONLY=serial` or
//! `ONLY=regions` it runs that one alone, without the check (for `/usr/bin/time`).

use quarry_core::Survey;
use quarry_core::cloud::{self, CombineOptions};
use quarry_core::demo::{self, TunnelOptions};
use quarry_core::read::{self, ReadOptions};
use quarry_core::reconstruct::regions::{RegionOptions, closed_in_regions};
use quarry_core::reconstruct::{ClosedOptions, closed};
use std::time::Instant;

fn median(mut t: Vec<f64>) -> f64 {
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let what =
        args.next().ok_or("usage: closed_regions tunnels:POINTS|FILE [MAX_POINTS] [RUNS] [THREADS]")?;
    let max: usize = args.next().map(|t| t.parse()).transpose()?.unwrap_or(RegionOptions::DEFAULT_MAX_POINTS);
    let runs: usize = args.next().map(|t| t.parse()).transpose()?.unwrap_or(3);
    let thread_counts: Vec<usize> = match args.next() {
        Some(t) => vec![t.parse()?],
        None => vec![1, 2],
    };
    let only = std::env::var("ONLY").ok();
    let survey = if let Some(n) = what.strip_prefix("tunnels:") {
        let vertices = demo::tunnel_points(&TunnelOptions::with_points(n.parse()?)).points;
        Survey { vertices, ..Survey::default() }
    } else {
        let bytes = std::fs::read(&what)?;
        read::read(&what, &bytes, &ReadOptions::default())?
    };
    let points = cloud::combine(&[survey], &CombineOptions::default()).points;
    let opts = ClosedOptions::default();
    let regions = RegionOptions::with_max_points(max);
    println!("{what}: {} points, regions of at most {max}", points.len());
    if let Some(only) = only {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(thread_counts[0]).build()?;
        for _ in 0..runs {
            let t = Instant::now();
            let faces = match only.as_str() {
                "serial" => pool.install(|| closed(&points, &opts))?.0.triangles.len(),
                _ => pool.install(|| closed_in_regions(&points, &opts, &regions))?.0.triangles.len(),
            };
            println!("{only}: {faces} faces, {:.3} s", t.elapsed().as_secs_f64());
        }
        return Ok(());
    }
    for threads in thread_counts {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
        let (mut serial, mut split) = (Vec::new(), Vec::new());
        for run in 0..runs {
            let t = Instant::now();
            let (whole, _, _) = pool.install(|| closed(&points, &opts))?;
            serial.push(t.elapsed().as_secs_f64());
            let t = Instant::now();
            let (parts, _, _, stats) = pool.install(|| closed_in_regions(&points, &opts, &regions))?;
            split.push(t.elapsed().as_secs_f64());
            if whole != parts {
                return Err(format!("the surfaces differ ({threads} threads, {stats:?})").into());
            }
            if run == 0 {
                println!(
                    "same {} faces serially and in {} regions ({} border points, {} widened)",
                    whole.triangles.len(),
                    stats.leaves,
                    stats.border_points,
                    stats.widened
                );
            }
        }
        let (s, r) = (median(serial), median(split));
        println!("{threads} thread(s): serial {s:.3} s, regions {r:.3} s, serial/regions {:.2}x", s / r);
    }
    Ok(())
}
