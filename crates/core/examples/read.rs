//! Read survey files as the pipeline does and report what they hold, how fast, and the
//! peak memory (Linux: VmHWM), for the large-file benchmark (scripts/compare/read_large.sh):
//!
//!     cargo run --release -p quarry-core --example read -- [--ground] [--thin N] [--chord D] FILE...
//!
//! Prints one line: `files MB seconds MB/s vertices triangles result_MB peak_MB`.

use quarry_core::read::{self, Classes, ReadOptions};
use std::time::Instant;

/// Peak resident memory of this process in MB, from /proc/self/status (0 elsewhere).
fn peak_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            let line = s.lines().find(|l| l.starts_with("VmHWM:"))?.to_string();
            line.split_whitespace().nth(1)?.parse::<f64>().ok()
        })
        .map_or(0.0, |kb| kb / 1024.0)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut opts = ReadOptions::default();
    let mut paths = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--ground" => opts.classes = Classes::Ground,
            "--thin" => opts.thin = args.next().ok_or("--thin N")?.parse()?,
            "--chord" => opts.chord = Some(args.next().ok_or("--chord D")?.parse()?),
            _ => paths.push(a),
        }
    }
    if paths.is_empty() {
        return Err("usage: read [--ground] [--thin N] [--chord D] FILE...".into());
    }
    let files: Vec<(String, Vec<u8>)> =
        paths.iter().map(|p| std::fs::read(p).map(|b| (p.clone(), b))).collect::<Result<_, _>>()?;
    let bytes: usize = files.iter().map(|f| f.1.len()).sum();
    let set: Vec<(&str, &[u8])> = files.iter().map(|(n, b)| (n.as_str(), b.as_slice())).collect();
    let start = Instant::now();
    let surveys = read::read_set(&set, &opts)?;
    let secs = start.elapsed().as_secs_f64();
    let (v, t): (usize, usize) =
        surveys.iter().fold((0, 0), |(v, t), (_, s)| (v + s.vertices.len(), t + s.triangles.len()));
    let result = (v * 24 + t * 12) as f64 / 1e6;
    let mb = bytes as f64 / 1e6;
    println!("{} {mb:.1} {secs:.3} {:.1} {v} {t} {result:.1} {:.1}", paths.join(","), mb / secs, peak_mb());
    Ok(())
}
