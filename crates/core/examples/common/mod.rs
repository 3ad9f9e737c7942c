//! Helpers shared by the timing examples.

/// CPU time of this process so far (all threads; Linux `/proc`, else zero), which a
/// loaded machine disturbs far less than the wall clock.
pub fn cpu_seconds() -> f64 {
    let Ok(dir) = std::fs::read_dir("/proc/self/task") else { return 0.0 };
    dir.flatten()
        .filter_map(|e| std::fs::read_to_string(e.path().join("schedstat")).ok())
        .filter_map(|s| s.split_whitespace().next().and_then(|x| x.parse::<f64>().ok()))
        .sum::<f64>()
        * 1e-9
}

/// Shift the points so their box is centred on the origin (rounded to whole units),
/// as the pipeline's origin shift does, so the predicates see small coordinates.
#[allow(dead_code, reason = "the examples that read raw points use it, not all")]
pub fn centre(pts: &mut [quarry_core::DVec3]) {
    let lo = pts.iter().fold(quarry_core::DVec3::splat(f64::INFINITY), |a, p| a.min(*p));
    let hi = pts.iter().fold(quarry_core::DVec3::splat(f64::NEG_INFINITY), |a, p| a.max(*p));
    let c = ((lo + hi) * 0.5).round();
    for p in pts {
        *p -= c;
    }
}
