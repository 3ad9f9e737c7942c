//! Core geometry (f64, origin-shifted) to GPU-ready f32 arrays.
//!
//! The core hands out positions relative to `stats.origin`, so the values are small
//! (metres from the survey centre) and f32 keeps millimetres.

use quarry_core::DVec3;

/// `xyz xyz ...` as f32.
pub fn positions_f32(points: &[DVec3]) -> Vec<f32> {
    let mut out = Vec::with_capacity(points.len() * 3);
    for p in points {
        out.extend_from_slice(&[p.x as f32, p.y as f32, p.z as f32]);
    }
    out
}

/// Triangles flattened into an index list.
pub fn indices_u32(triangles: &[[u32; 3]]) -> Vec<u32> {
    triangles.iter().flatten().copied().collect()
}

/// Lower and upper corner of `xyz` f32 triples; `None` for no points or non-finite values.
pub fn bounds_f32(positions: &[f32]) -> Option<([f32; 3], [f32; 3])> {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    let mut any = false;
    for p in positions.as_chunks::<3>().0 {
        if !p.iter().all(|v| v.is_finite()) {
            continue;
        }
        any = true;
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    any.then_some((lo, hi))
}

/// Whether every index of `indices` points into `vertex_count` vertices and the list
/// is made of whole triangles.
pub fn indices_valid(indices: &[u32], vertex_count: usize) -> bool {
    indices.len().is_multiple_of(3) && indices.iter().all(|&i| (i as usize) < vertex_count)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg_attr(not(target_arch = "wasm32"), test)]
    #[cfg_attr(target_arch = "wasm32", wasm_bindgen_test::wasm_bindgen_test)]
    fn flatten() {
        let p = [DVec3::new(1.0, 2.0, 3.0), DVec3::new(-1.5, 0.25, 1e3)];
        assert_eq!(positions_f32(&p), vec![1.0, 2.0, 3.0, -1.5, 0.25, 1000.0]);
        assert_eq!(indices_u32(&[[0, 1, 2], [2, 1, 3]]), vec![0, 1, 2, 2, 1, 3]);
    }

    #[cfg_attr(not(target_arch = "wasm32"), test)]
    #[cfg_attr(target_arch = "wasm32", wasm_bindgen_test::wasm_bindgen_test)]
    fn bounds_skip_nan() {
        let b = bounds_f32(&[0.0, 1.0, 2.0, f32::NAN, 0.0, 0.0, -1.0, 5.0, 3.0]);
        assert_eq!(b, Some(([-1.0, 1.0, 2.0], [0.0, 5.0, 3.0])));
        assert_eq!(bounds_f32(&[]), None);
    }

    #[cfg_attr(not(target_arch = "wasm32"), test)]
    #[cfg_attr(target_arch = "wasm32", wasm_bindgen_test::wasm_bindgen_test)]
    fn index_check() {
        assert!(indices_valid(&[0, 1, 2], 3));
        assert!(!indices_valid(&[0, 1, 3], 3));
        assert!(!indices_valid(&[0, 1], 3));
    }
}
