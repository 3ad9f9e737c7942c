//! What the benches share.

use criterion::Criterion;
use std::time::Duration;

/// Two cores and big inputs: few samples, short windows.
pub fn config() -> Criterion {
    Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4))
}

#[allow(dead_code)] // the pipeline bench's; the others share this module
/// CPU seconds the process has used so far (user + system, every thread), from
/// /proc/self/stat (Linux; NaN elsewhere): on a shared machine the fair measure of work.
pub fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else { return f64::NAN };
    // After the command name in parentheses come fields 3 (state) on: utime and stime
    // (fields 14 and 15, clock ticks of 1/100 s) are the 12th and 13th.
    let rest = &stat[stat.rfind(')').map_or(0, |i| i + 2)..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(f64::NAN);
    (ticks(11) + ticks(12)) / 100.0
}

#[allow(dead_code)] // the pipeline bench's
/// Median CPU seconds of `a` and `b` over `runs` interleaved runs each.
pub fn cpu_side_by_side<A, B>(runs: usize, mut a: impl FnMut() -> A, mut b: impl FnMut() -> B) -> (f64, f64) {
    let (mut ta, mut tb) = (Vec::new(), Vec::new());
    for _ in 0..runs {
        let c = cpu_seconds();
        std::hint::black_box(a());
        ta.push(cpu_seconds() - c);
        let c = cpu_seconds();
        std::hint::black_box(b());
        tb.push(cpu_seconds() - c);
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    (median(&mut ta), median(&mut tb))
}
