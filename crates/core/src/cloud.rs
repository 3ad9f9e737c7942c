//! Combine surveys into one cloud: shift the origin, remove repeated points,
//! order by distance from the origin (thesis 4.2).

use crate::geom::{Aabb, DVec3};
use crate::survey::Survey;
use rayon::prelude::*;

/// Options for [`combine`].
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct CombineOptions {
    /// Points closer than this on every axis (file units) are one point.
    pub merge_distance: f64,
}

impl CombineOptions {
    /// One micrometre for survey data in metres.
    pub const DEFAULT_MERGE_DISTANCE: f64 = 1e-6;
}

impl Default for CombineOptions {
    fn default() -> Self {
        CombineOptions { merge_distance: Self::DEFAULT_MERGE_DISTANCE }
    }
}

/// The combined point cloud (and the faces that came with it).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Cloud {
    /// Points relative to `origin`, ordered by distance from it.
    pub points: Vec<DVec3>,
    /// Input faces re-indexed to `points` (degenerate ones dropped).
    pub triangles: Vec<[u32; 3]>,
    /// The file point subtracted from every point (the bounding box centre,
    /// rounded to whole units), so UTM-sized coordinates keep their precision.
    pub origin: DVec3,
    /// Points removed as repeats.
    pub duplicates_removed: usize,
}

/// Pick the origin shift for a set of surveys: the centre of their bounding box,
/// rounded to whole file units.
pub fn origin_of(surveys: &[Survey]) -> DVec3 {
    let b = Aabb::from_points(surveys.iter().flat_map(|s| s.vertices.iter()));
    if b.is_empty() { DVec3::ZERO } else { b.center().round() }
}

/// Combine surveys (already registered into one frame).
pub fn combine(surveys: &[Survey], opts: &CombineOptions) -> Cloud {
    let origin = origin_of(surveys);
    let total: usize = surveys.iter().map(|s| s.vertices.len()).sum();
    let mut pts: Vec<DVec3> = Vec::with_capacity(total);
    let mut tris: Vec<[u32; 3]> = Vec::new();
    for s in surveys {
        let base = pts.len() as u32;
        pts.extend(s.vertices.iter().map(|p| *p - origin));
        tris.extend(s.triangles.iter().map(|t| [t[0] + base, t[1] + base, t[2] + base]));
    }
    let cell = if opts.merge_distance > 0.0 { opts.merge_distance } else { f64::MIN_POSITIVE };
    let key = |p: DVec3| -> [i64; 3] {
        [(p.x / cell).round() as i64, (p.y / cell).round() as i64, (p.z / cell).round() as i64]
    };
    // Group repeated points: sort (quantised position, index); keys with the index
    // are unique, so the parallel sort is deterministic.
    let mut by_key: Vec<([i64; 3], u32)> =
        pts.par_iter().enumerate().map(|(i, p)| (key(*p), i as u32)).collect();
    by_key.par_sort_unstable();
    let mut remap = vec![0u32; pts.len()];
    let mut reps: Vec<u32> = Vec::with_capacity(pts.len());
    let mut i = 0;
    while i < by_key.len() {
        let (k, rep) = by_key[i];
        let mut j = i;
        while j < by_key.len() && by_key[j].0 == k {
            remap[by_key[j].1 as usize] = reps.len() as u32;
            j += 1;
        }
        reps.push(rep);
        i = j;
    }
    let duplicates_removed = pts.len() - reps.len();
    // Order survivors by distance from the origin (ties by position).
    let mut order: Vec<u32> = (0..reps.len() as u32).collect();
    order.par_sort_unstable_by(|&a, &b| {
        let pa = pts[reps[a as usize] as usize];
        let pb = pts[reps[b as usize] as usize];
        pa.length_squared()
            .total_cmp(&pb.length_squared())
            .then(pa.x.total_cmp(&pb.x))
            .then(pa.y.total_cmp(&pb.y))
            .then(pa.z.total_cmp(&pb.z))
            .then(a.cmp(&b))
    });
    let mut rank = vec![0u32; reps.len()];
    for (r, &o) in order.iter().enumerate() {
        rank[o as usize] = r as u32;
    }
    let points: Vec<DVec3> = order.iter().map(|&o| pts[reps[o as usize] as usize]).collect();
    let mut triangles = Vec::with_capacity(tris.len());
    for t in tris {
        let m = t.map(|v| rank[remap[v as usize] as usize]);
        if m[0] != m[1] && m[1] != m[2] && m[0] != m[2] {
            triangles.push(m);
        }
    }
    Cloud { points, triangles, origin, duplicates_removed }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn survey(v: &[[f64; 3]], t: &[[u32; 3]]) -> Survey {
        Survey {
            name: "t".into(),
            vertices: v.iter().map(|p| DVec3::from_array(*p)).collect(),
            triangles: t.to_vec(),
            ..Survey::default()
        }
    }

    #[test]
    fn repeated_points_are_removed_and_faces_reindexed() {
        let a = survey(&[[1e6, 0.0, 0.0], [1e6 + 1.0, 0.0, 0.0], [1e6, 1.0, 0.0]], &[[0, 1, 2]]);
        let b = survey(&[[1e6, 0.0, 0.0], [1e6 + 1.0, 1.0, 0.0]], &[]);
        let c = combine(&[a, b], &CombineOptions::default());
        assert_eq!(c.points.len(), 4);
        assert_eq!(c.duplicates_removed, 1);
        assert_eq!(c.origin, DVec3::new(1e6 + 1.0, 1.0, 0.0));
        assert_eq!(c.triangles.len(), 1);
        // Ordered by distance from the origin.
        for w in c.points.windows(2) {
            assert!(w[0].length() <= w[1].length());
        }
        let t = c.triangles[0].map(|i| c.points[i as usize] + c.origin);
        assert_eq!(t[0], DVec3::new(1e6, 0.0, 0.0));
        assert_eq!(t[1], DVec3::new(1e6 + 1.0, 0.0, 0.0));
        assert_eq!(t[2], DVec3::new(1e6, 1.0, 0.0));
    }
}
