//! A benched open pit with a haul ramp, as a point file (the web app's demo).

use super::next;
use crate::geom::DVec3;
use std::fmt::Write as _;

/// Shape of the generated pit (metres).
#[derive(Clone, Debug, PartialEq)]
pub struct PitOptions {
    /// Samples along each side of the square survey area (grid x grid points).
    pub grid: usize,
    /// Side of the survey area.
    pub extent: f64,
    /// Radius of the pit floor along x (y is 0.7 times this).
    pub floor_radius: f64,
    /// Benches from the floor to the rim.
    pub benches: usize,
    /// Height of one bench face.
    pub bench_height: f64,
    /// Horizontal run of one bench face.
    pub face_run: f64,
    /// Width of the berm on top of each bench.
    pub berm: f64,
    /// Width of the haul ramp.
    pub ramp_width: f64,
    /// Seed of the jitter.
    pub seed: u64,
    /// Survey origin added to every point (UTM-like, so the origin shift is exercised).
    pub origin: [f64; 3],
}

impl Default for PitOptions {
    fn default() -> Self {
        PitOptions {
            grid: 120,
            extent: 400.0,
            floor_radius: 40.0,
            benches: 6,
            bench_height: 10.0,
            face_run: 5.0,
            berm: 9.0,
            ramp_width: 18.0,
            seed: 1,
            origin: [500_000.0, 7_000_000.0, 300.0],
        }
    }
}

/// Height of the pit surface at (x, y) relative to the rim (0 at the rim, negative below).
fn height(o: &PitOptions, x: f64, y: f64) -> f64 {
    let depth = o.benches as f64 * o.bench_height;
    // Elliptical distance, in metres along x.
    let s = (x * x + (y / 0.7) * (y / 0.7)).sqrt();
    let step = o.face_run + o.berm;
    let terraces = if s <= o.floor_radius {
        -depth
    } else {
        let u = s - o.floor_radius;
        let k = (u / step).floor();
        let within = u - k * step;
        let base = -depth + k * o.bench_height;
        if k >= o.benches as f64 {
            0.0
        } else if within < o.face_run {
            base + o.bench_height * within / o.face_run
        } else {
            base + o.bench_height
        }
    };
    // A straight haul ramp down the +x wall at a steady grade, cut into the benches.
    let rim = o.floor_radius + o.benches as f64 * step;
    if x > 0.0 && y.abs() < o.ramp_width * 0.5 && s > o.floor_radius && s < rim {
        let ramp = -depth + depth * (s - o.floor_radius) / (rim - o.floor_radius);
        return ramp.min(0.0);
    }
    terraces
}

/// The pit's points (file coordinates, `origin` added).
pub fn pit_points(o: &PitOptions) -> Vec<DVec3> {
    let n = o.grid.max(2);
    let spacing = o.extent / (n - 1) as f64;
    let mut state = o.seed;
    let origin = DVec3::from_array(o.origin);
    let mut out = Vec::with_capacity(n * n);
    for j in 0..n {
        for i in 0..n {
            let jx = (next(&mut state) - 0.5) * 0.4 * spacing;
            let jy = (next(&mut state) - 0.5) * 0.4 * spacing;
            let x = -o.extent * 0.5 + i as f64 * spacing + jx;
            let y = -o.extent * 0.5 + j as f64 * spacing + jy;
            let z = height(o, x, y) + (next(&mut state) - 0.5) * 0.1;
            out.push(origin + DVec3::new(x, y, z));
        }
    }
    out
}

/// The pit as an ASCII point file (`x y z` per line, millimetres), as a survey
/// instrument would export it.
pub fn pit(o: &PitOptions) -> Vec<u8> {
    let pts = pit_points(o);
    let mut s = String::with_capacity(pts.len() * 36 + 64);
    s.push_str("# Quarry demo: benched open pit with a haul ramp (x y z, metres)\n");
    for p in pts {
        let _ = writeln!(s, "{:.3} {:.3} {:.3}", p.x, p.y, p.z);
    }
    s.into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pit_has_benches_and_is_reproducible() {
        let o = PitOptions { grid: 40, ..Default::default() };
        assert_eq!(pit(&o), pit(&o));
        let pts = pit_points(&o);
        assert_eq!(pts.len(), 1600);
        let zmin = pts.iter().map(|p| p.z).fold(f64::INFINITY, f64::min) - o.origin[2];
        let zmax = pts.iter().map(|p| p.z).fold(f64::NEG_INFINITY, f64::max) - o.origin[2];
        assert!((zmin + 60.0).abs() < 0.1, "{zmin}");
        assert!(zmax.abs() < 0.1, "{zmax}");
        // The floor, half-way up a bench face, on a berm.
        assert_eq!(height(&o, 0.0, 0.0), -60.0);
        assert!((height(&o, -42.5, 0.0) + 55.0).abs() < 1e-9);
        assert_eq!(height(&o, -50.0, 0.0), -50.0);
    }
}
