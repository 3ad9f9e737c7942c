//! The built-in demo: a benched open pit with a ramp, as a point file.
//! The same generator makes the web app's demo, the committed test fixtures and the
//! benchmark inputs, so every figure can be reproduced from a seed.

use crate::geom::DVec3;
use std::fmt::Write as _;

mod room;
mod shapes;
pub use room::{RoomOptions, room};
pub use shapes::{ChannelOptions, RidgeOptions, channel, ridge};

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

/// splitmix64: small, fast and the same on every target.
fn next(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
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

/// Points as a LAS 1.2 file of point format 0 (millimetre scale, the offset at the
/// lowest corner), or LAZ when `laz` is set: the same points every LAS reader sees,
/// for tests, benchmarks and the page's demo. `class` gives each point's ASPRS class
/// (2 ground; missing ones are 1, unclassified).
///
/// # Errors
/// The LAZ compressor's, which does not fail on in-memory output in practice.
pub fn las(points: &[DVec3], class: &[u8], laz: bool) -> std::io::Result<Vec<u8>> {
    const HEADER: usize = 227;
    const RECORD: usize = 20;
    let lo = points.iter().fold(DVec3::splat(f64::INFINITY), |m, p| m.min(*p));
    let hi = points.iter().fold(DVec3::splat(f64::NEG_INFINITY), |m, p| m.max(*p));
    let (lo, hi) = if points.is_empty() { (DVec3::ZERO, DVec3::ZERO) } else { (lo, hi) };
    let offset = lo.floor();
    let scale = 0.001;
    let mut records = Vec::with_capacity(points.len() * RECORD);
    for (i, p) in points.iter().enumerate() {
        for v in ((*p - offset) / scale).round().to_array() {
            records.extend_from_slice(&(v as i32).to_le_bytes());
        }
        records.extend_from_slice(&[0, 0, 0x09, class.get(i).copied().unwrap_or(1), 0, 0, 0, 0]);
    }
    let mut vlr = Vec::new();
    if laz {
        let items =
            ::laz::LazItemRecordBuilder::default_for_point_format_id(0, 0).map_err(std::io::Error::other)?;
        let v = ::laz::LazVlr::from_laz_items(items);
        let mut data = Vec::new();
        v.write_to(&mut data)?;
        vlr.extend_from_slice(&0u16.to_le_bytes());
        let mut user = [0u8; 16];
        user[..14].copy_from_slice(b"laszip encoded");
        vlr.extend_from_slice(&user);
        vlr.extend_from_slice(&22204u16.to_le_bytes());
        vlr.extend_from_slice(&(data.len() as u16).to_le_bytes());
        let mut desc = [0u8; 32];
        desc[..18].copy_from_slice(b"https://laszip.org");
        vlr.extend_from_slice(&desc);
        vlr.extend_from_slice(&data);
    }
    let start = HEADER + vlr.len();
    let mut out = vec![0u8; start];
    if laz {
        let items =
            ::laz::LazItemRecordBuilder::default_for_point_format_id(0, 0).map_err(std::io::Error::other)?;
        let mut cursor = std::io::Cursor::new(std::mem::take(&mut out));
        cursor.set_position(start as u64);
        let mut c = ::laz::LasZipCompressor::new(&mut cursor, ::laz::LazVlr::from_laz_items(items))
            .map_err(std::io::Error::other)?;
        c.compress_many(&records)?;
        c.done()?;
        drop(c);
        out = cursor.into_inner();
    } else {
        out.extend_from_slice(&records);
    }
    let h = &mut out[..HEADER];
    h[..4].copy_from_slice(b"LASF");
    h[24] = 1;
    h[25] = 2;
    h[26..58].copy_from_slice(b"quarry demo\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0");
    h[94..96].copy_from_slice(&(HEADER as u16).to_le_bytes());
    h[96..100].copy_from_slice(&(start as u32).to_le_bytes());
    h[100..104].copy_from_slice(&u32::from(laz).to_le_bytes());
    h[104] = if laz { 0x80 } else { 0 };
    h[105..107].copy_from_slice(&(RECORD as u16).to_le_bytes());
    h[107..111].copy_from_slice(&(points.len() as u32).to_le_bytes());
    h[111..115].copy_from_slice(&(points.len() as u32).to_le_bytes());
    let doubles = [scale, scale, scale, offset.x, offset.y, offset.z, hi.x, lo.x, hi.y, lo.y, hi.z, lo.z];
    for (k, v) in doubles.iter().enumerate() {
        h[131 + 8 * k..139 + 8 * k].copy_from_slice(&v.to_le_bytes());
    }
    out[HEADER..start].copy_from_slice(&vlr);
    Ok(out)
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

    #[test]
    fn las_and_laz_of_the_pit_read_back_to_the_millimetre() {
        let o = PitOptions { grid: 30, ..Default::default() };
        let pts = pit_points(&o);
        let class: Vec<u8> = (0..pts.len()).map(|i| if i % 3 == 0 { 2 } else { 1 }).collect();
        for laz in [false, true] {
            let bytes = las(&pts, &class, laz).unwrap_or_else(|e| panic!("{e}"));
            let name = if laz { "pit.laz" } else { "pit.las" };
            let s = crate::read::read(name, &bytes, &Default::default()).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(s.vertices.len(), pts.len());
            for (a, b) in s.vertices.iter().zip(&pts) {
                assert!((*a - *b).abs().max_element() <= 0.0005 + 1e-9, "{a} vs {b}");
            }
            let g = crate::read::ReadOptions { classes: crate::read::Classes::Ground, ..Default::default() };
            let s = crate::read::read(name, &bytes, &g).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(s.vertices.len(), pts.len().div_ceil(3));
        }
    }
}
