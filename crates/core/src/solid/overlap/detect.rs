//! Which faces do the prisms cross? Every prism is tested against the triangles its
//! box overlaps (a [`TriangleBvh`] query, no all-pairs loop), leaving out the faces
//! that share a corner with its own (their prisms meet it by construction).

use crate::geom::distance::triangle_distance;
use crate::geom::{Aabb, DVec3, Plane, Polygon};
use crate::mesh::Mesh;
use crate::solid::{Brush, BrushSource, Extrusion};
use crate::spatial::TriangleBvh;
use rayon::prelude::*;
use std::ops::ControlFlow;

/// A pair of offset-overlap faces: the prism of `owner` touches or crosses `other`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pair {
    /// The face whose prism reaches too far.
    pub owner: u32,
    /// The face it reaches.
    pub other: u32,
    /// Depth behind `owner`'s face where `other` first enters the space between
    /// `owner`'s border planes: the deepest containing plane that stays clear of it.
    pub first_contact: f64,
    /// Distance between the two faces.
    pub separation: f64,
}

/// Brushes per parallel task (fixed, so the result never depends on the pool).
const CHUNK: usize = 2048;

/// The planes of a brush into `out` (front first, as the extrusion writes them);
/// false when a side is degenerate.
pub(crate) fn brush_planes(brush: &Brush, out: &mut Vec<Plane>) -> bool {
    out.clear();
    for s in &brush.sides {
        match Plane::from_map_points(&s.points) {
            Some(p) => out.push(p),
            None => return false,
        }
    }
    out.len() >= 4
}

/// Box around the corners of the convex polytope bounded by `planes` (at most 16).
pub(crate) fn polytope_box(planes: &[Plane]) -> Aabb {
    let n = planes.len().min(16);
    let mut b = Aabb::EMPTY;
    for i in 0..n {
        for j in i + 1..n {
            for k in j + 1..n {
                let Some(p) = Plane::intersect3(&planes[i], &planes[j], &planes[k]) else { continue };
                let tol = 1e-7 * (1.0 + p.abs().max_element());
                if planes[..n].iter().all(|q| q.distance(p) <= tol) {
                    b.extend(p);
                }
            }
        }
    }
    b
}

fn shares_corner(a: [u32; 3], b: [u32; 3]) -> bool {
    a.iter().any(|x| b.contains(x))
}

/// Every pair of offset-overlap faces of an extrusion of `mesh`: the prism of one face
/// reaches more than `touch` into another face that shares no corner with it. Sorted
/// by (owner, other).
pub fn detect(mesh: &Mesh, ex: &Extrusion, touch: f64) -> Vec<Pair> {
    detect_owners(mesh, &TriangleBvh::new(mesh), ex, touch, None)
}

/// [`detect`] for the prisms of `owners` only (all when `None`), with the mesh's
/// triangle tree already built.
pub(crate) fn detect_owners(
    mesh: &Mesh,
    tris: &TriangleBvh,
    ex: &Extrusion,
    touch: f64,
    owners: Option<&[u32]>,
) -> Vec<Pair> {
    // Brushes in the tree's order of their triangles: consecutive queries then walk
    // the same nodes.
    let mut brush_of = vec![u32::MAX; mesh.triangles.len()];
    for (i, b) in ex.brushes.iter().enumerate() {
        if let BrushSource::Triangle(t) = b.source
            && (t as usize) < brush_of.len()
        {
            brush_of[t as usize] = i as u32;
        }
    }
    let order: &[u32] = owners.unwrap_or(tris.bvh().order());
    let ids: Vec<usize> =
        order.iter().map(|&t| brush_of[t as usize]).filter(|&b| b != u32::MAX).map(|b| b as usize).collect();
    let parts: Vec<Vec<Pair>> = ids
        .par_chunks(CHUNK)
        .map(|chunk| {
            let mut found = Vec::new();
            let mut hits: Vec<(u32, [DVec3; 3])> = Vec::new();
            let mut planes = Vec::with_capacity(8);
            for &i in chunk {
                let brush = &ex.brushes[i];
                let BrushSource::Triangle(t) = brush.source else { continue };
                if !brush_planes(brush, &mut planes) {
                    continue;
                }
                let has_back = ex.converged_at.get(i).is_none_or(|c| c.is_none()) && planes.len() >= 5;
                let own = mesh.triangles[t as usize];
                hits.clear();
                let _ = tris.overlapping_with(&polytope_box(&planes), |u, corners, indices| {
                    if u != t && !shares_corner(own, indices) {
                        hits.push((u, *corners));
                    }
                    ControlFlow::Continue(())
                });
                hits.sort_unstable_by_key(|h| h.0);
                for &(u, corners) in &hits {
                    if let Some(first_contact) = crossing(&planes, has_back, corners, touch) {
                        let separation = triangle_distance(&tris.corners(t), &corners);
                        found.push(Pair { owner: t, other: u, first_contact, separation });
                    }
                }
            }
            found
        })
        .collect();
    let mut pairs: Vec<Pair> = parts.into_iter().flatten().collect();
    pairs.sort_by(|a, b| a.owner.cmp(&b.owner).then(a.other.cmp(&b.other)));
    pairs
}

/// Whether the triangle enters the prism bounded by `planes` (front, borders, and the
/// containing plane last when `has_back`) by more than `touch`; if so, the depth
/// behind the front where it first enters the border planes' space that far.
/// Contact closer than that to the prism's surface (a corner or an edge of it resting
/// on another face, as at every convex edge of a finely meshed wall) is within
/// q3map2's weld and reaches through nothing.
fn crossing(planes: &[Plane], has_back: bool, tri: [DVec3; 3], touch: f64) -> Option<f64> {
    // Cheap rejection: all three corners beyond one plane.
    if planes.iter().any(|p| tri.iter().all(|&x| p.distance(x) > -touch)) {
        return None;
    }
    let sides = if has_back { planes.len() - 1 } else { planes.len() };
    let mut poly = Polygon::triangle(tri);
    for p in &planes[..sides] {
        poly.clip(p, -touch);
    }
    if poly.points().is_empty() {
        return None;
    }
    let front = &planes[0];
    let first = poly.points().iter().map(|&x| -front.distance(x)).fold(f64::INFINITY, f64::min);
    if has_back {
        poly.clip(&planes[sides], -touch);
        if poly.points().is_empty() {
            return None;
        }
    }
    Some(first.max(0.0))
}

/// Faces taking part in `pairs` (owners and others), sorted, each once.
pub fn overlap_faces(pairs: &[Pair]) -> Vec<u32> {
    let mut f: Vec<u32> = pairs.iter().flat_map(|p| [p.owner, p.other]).collect();
    f.sort_unstable();
    f.dedup();
    f
}

/// The smallest separation of `pairs` (infinity for none).
pub fn min_separation(pairs: &[Pair]) -> f64 {
    pairs.iter().map(|p| p.separation).fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
pub(crate) fn crossing_for_tests(planes: &[Plane], has_back: bool, tri: [DVec3; 3], touch: f64) -> bool {
    crossing(planes, has_back, tri, touch).is_some()
}
