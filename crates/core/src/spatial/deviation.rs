//! How far apart two surfaces are: the largest closest-point distance from samples of
//! each to the other, by [`TriangleBvh`] queries (a sampled Hausdorff distance).

use super::TriangleBvh;
use crate::geom::DVec3;
use crate::mesh::Mesh;
use rayon::prelude::*;

/// The two one-sided distances [`deviation`] measured (file units).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Deviation {
    /// The largest distance from the first surface's vertices and triangle centroids to
    /// the second surface.
    pub forward: f64,
    /// The largest distance from the second surface's vertices, edge midpoints and
    /// triangle centroids to the first surface.
    pub back: f64,
}

impl Deviation {
    /// The larger of the two.
    pub fn max(&self) -> f64 {
        self.forward.max(self.back)
    }
}

/// Samples of a surface: used vertices and centroids, and with `midpoints` each
/// triangle's edge midpoints.
fn samples(m: &Mesh, midpoints: bool) -> Vec<DVec3> {
    let mut used = vec![false; m.vertices.len()];
    m.triangles.iter().flatten().for_each(|&v| used[v as usize] = true);
    let mut out: Vec<DVec3> = m.vertices.iter().zip(&used).filter(|(_, u)| **u).map(|(p, _)| *p).collect();
    for t in 0..m.triangles.len() {
        let [a, b, c] = m.corners(t);
        out.push((a + b + c) / 3.0);
        if midpoints {
            out.extend([(a + b) * 0.5, (b + c) * 0.5, (c + a) * 0.5]);
        }
    }
    out
}

fn farthest(points: &[DVec3], tree: &TriangleBvh) -> f64 {
    // The maximum is exact, so the parallel split cannot change it.
    points
        .par_chunks(4096)
        .map(|c| {
            c.iter()
                .map(|&p| tree.closest(p, f64::INFINITY, |_| false).map_or(f64::INFINITY, |h| h.distance))
                .fold(0.0f64, f64::max)
        })
        .reduce(|| 0.0, f64::max)
}

/// The sampled distance between `a` (e.g. a survey surface) and `b` (its
/// simplification), both ways.
///
/// # Examples
/// ```
/// use quarry_core::{DVec3, Mesh};
/// use quarry_core::spatial::deviation;
/// let a = Mesh::new(vec![DVec3::ZERO, DVec3::X, DVec3::Y], vec![[0, 1, 2]]);
/// let mut b = a.clone();
/// b.vertices.iter_mut().for_each(|p| p.z += 0.5);
/// assert_eq!(deviation(&a, &b).max(), 0.5);
/// ```
pub fn deviation(a: &Mesh, b: &Mesh) -> Deviation {
    if a.triangles.is_empty() || b.triangles.is_empty() {
        return Deviation::default();
    }
    let (ta, tb) = (TriangleBvh::new(a), TriangleBvh::new(b));
    Deviation { forward: farthest(&samples(a, false), &tb), back: farthest(&samples(b, true), &ta) }
}
