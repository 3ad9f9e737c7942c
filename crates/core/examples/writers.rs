//! The two writers side by side on one level, in the same run:
//! `cargo run --release -p quarry-core --example writers -- FILE [RUNS] [THREADS]`
//! (`OVERLAP=deform` etc. sets the overlap handler, which the scan needs; `TOLERANCE=none`
//! etc. the simplification (default `auto`); `ONLY=torque` or `ONLY=map` runs one writer
//! RUNS times (default once), e.g. under perf or callgrind; with `ONLY=torque`,
//! `ZIP=path` also saves the package, with `ONLY=map`, `MAP=path` the `.map`).
//!
//! Converts FILE once, then writes its level with `write::quake3::write_map` and
//! `write::torque::write_package` RUNS times each, interleaved, and prints each run's
//! wall and CPU time (of the whole process, all threads, from
//! /proc/self/task/*/schedstat, else /proc/self/stat), the medians, the Torque / .map ratio, and a checksum of each
//! output (FNV-1a of the bytes) to compare builds.

use quarry_core::pipeline::{ConvertOptions, Input, convert};
use quarry_core::write::torque::{self, TorqueOptions};
use quarry_core::write::{MapOptions, quake3};
use std::time::Instant;

/// CPU seconds used by the process so far, all threads: the scheduler's nanoseconds
/// (`/proc/self/task/*/schedstat`), or user + system in 1/100 s ticks.
fn cpu() -> f64 {
    let sched = std::fs::read_dir("/proc/self/task").ok().map(|tasks| {
        tasks
            .filter_map(|t| std::fs::read_to_string(t.ok()?.path().join("schedstat")).ok())
            .filter_map(|s| s.split_whitespace().next()?.parse::<f64>().ok())
            .sum::<f64>()
            * 1e-9
    });
    match sched {
        Some(s) if s > 0.0 => s,
        _ => cpu_ticks(),
    }
}

/// CPU seconds used by the process so far (user + system, all threads, 1/100 s ticks).
fn cpu_ticks() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else { return f64::NAN };
    // After the command name in parentheses come fields 3 (state) on: utime and stime
    // (fields 14 and 15, clock ticks of 1/100 s) are the 12th and 13th.
    let rest = &stat[stat.rfind(')').map_or(0, |i| i + 2)..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(f64::NAN);
    (ticks(11) + ticks(12)) / 100.0
}

fn fnv(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args.next().ok_or("usage: writers FILE [RUNS] [THREADS]")?;
    let runs: usize = args.next().map(|t| t.parse()).transpose()?.unwrap_or(5).max(1);
    let threads: usize = args.next().map(|t| t.parse()).transpose()?.unwrap_or(0);
    let mut opts = ConvertOptions::default();
    opts.torque = false;
    if let Ok(h) = std::env::var("OVERLAP") {
        opts.overlap = Some(h.parse()?);
    }
    if let Ok(t) = std::env::var("TOLERANCE") {
        opts.tolerance = t.parse()?;
    }
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
    let bytes = std::fs::read(&path)?;
    let input = Input::new(path.clone(), bytes);
    let out = pool.install(|| convert(&[input], &opts, &mut quarry_core::NoProgress))?;
    let level = &out.level;
    let map_opts = MapOptions::default();
    let torque_opts = TorqueOptions::default();
    let once = std::env::args().nth(2).is_none();
    let runs_only = if once { 1 } else { runs };
    match std::env::var("ONLY").as_deref() {
        Ok("torque") => {
            for _ in 1..runs_only {
                pool.install(|| torque::write_package(level, &torque_opts))?;
            }
            let p = pool.install(|| torque::write_package(level, &torque_opts))?;
            println!("torque {:016x} {} bytes", fnv(&p.zip), p.zip.len());
            if let Ok(to) = std::env::var("ZIP") {
                std::fs::write(to, &p.zip)?;
            }
            return Ok(());
        }
        Ok("map") => {
            for _ in 1..runs_only {
                pool.install(|| quake3::write_map(level, &map_opts));
            }
            let m = pool.install(|| quake3::write_map(level, &map_opts));
            println!("map {:016x} {} bytes", fnv(&m), m.len());
            if let Ok(to) = std::env::var("MAP") {
                std::fs::write(to, &m)?;
            }
            return Ok(());
        }
        _ => {}
    }
    println!("{} brushes, {} threads, {runs} runs each", level.brushes.len(), pool.current_num_threads());
    let (mut mw, mut mc, mut tw, mut tc) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut map_sum, mut zip_sum) = (0, 0);
    for run in 0..runs {
        let (t, c) = (Instant::now(), cpu());
        let m = pool.install(|| quake3::write_map(level, &map_opts));
        let (w1, c1) = (t.elapsed().as_secs_f64(), cpu() - c);
        let (t, c) = (Instant::now(), cpu());
        let p = pool.install(|| torque::write_package(level, &torque_opts))?;
        let (w2, c2) = (t.elapsed().as_secs_f64(), cpu() - c);
        println!(
            "run {run}: map {w1:.3} s wall {c1:.3} s cpu; torque {w2:.3} s wall {c2:.3} s cpu ({} pieces)",
            p.pieces.len()
        );
        (map_sum, zip_sum) = (fnv(&m), fnv(&p.zip));
        mw.push(w1);
        mc.push(c1);
        tw.push(w2);
        tc.push(c2);
    }
    let (mw, mc, tw, tc) = (median(&mut mw), median(&mut mc), median(&mut tw), median(&mut tc));
    println!("median: map {mw:.3} s wall {mc:.3} s cpu; torque {tw:.3} s wall {tc:.3} s cpu");
    println!("torque / map: {:.2}x wall, {:.2}x cpu", tw / mw, tc / mc);
    println!("checksums: map {map_sum:016x}, torque zip {zip_sum:016x}");
    Ok(())
}
