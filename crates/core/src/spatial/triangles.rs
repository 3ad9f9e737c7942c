//! A BVH over the triangles of a mesh: overlap, ray and closest-point queries.

use super::Bvh;
use crate::geom::distance::closest_point_on_triangle;
use crate::geom::{Aabb, DVec3};
use crate::mesh::Mesh;
use std::ops::ControlFlow;

/// Where a ray meets a triangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayHit {
    /// The triangle.
    pub triangle: u32,
    /// Ray parameter: the hit is at `origin + t * dir`.
    pub t: f64,
}

/// The point of a mesh nearest to a query point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Closest {
    /// The triangle it lies on.
    pub triangle: u32,
    /// The point.
    pub point: DVec3,
    /// Its distance from the query point.
    pub distance: f64,
}

/// A [`Bvh`] over a mesh's triangles, with their corners kept beside it.
///
/// # Examples
/// ```
/// use quarry_core::{DVec3, Mesh};
/// use quarry_core::spatial::TriangleBvh;
/// let m = Mesh::new(vec![DVec3::ZERO, DVec3::X, DVec3::Y], vec![[0, 1, 2]]);
/// let tree = TriangleBvh::new(&m);
/// let hit = tree.ray(DVec3::new(0.2, 0.2, 5.0), -DVec3::Z, f64::INFINITY, |_| false).unwrap();
/// assert_eq!((hit.triangle, hit.t), (0, 5.0));
/// let near = tree.closest(DVec3::new(2.0, 0.0, 0.0), f64::INFINITY, |_| false).unwrap();
/// assert_eq!(near.distance, 1.0);
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriangleBvh {
    bvh: Bvh,
    /// Each triangle's position in the tree's leaf order.
    slot: Vec<u32>,
    /// Corners and vertex numbers in the tree's leaf order (read in sequence by queries).
    leaves: Vec<([DVec3; 3], [u32; 3])>,
}

/// Möller-Trumbore, two-sided: the `t` where `origin + t * dir` crosses the triangle.
pub fn ray_triangle(origin: DVec3, dir: DVec3, [a, b, c]: [DVec3; 3]) -> Option<f64> {
    let (e1, e2) = (b - a, c - a);
    let p = dir.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-300 {
        return None;
    }
    let inv = 1.0 / det;
    let s = origin - a;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = dir.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    (t >= 0.0).then_some(t)
}

impl TriangleBvh {
    /// Build over every triangle of `mesh` (triangle `t` is item `t`).
    pub fn new(mesh: &Mesh) -> TriangleBvh {
        TriangleBvh::from_parts(&mesh.vertices, &mesh.triangles)
    }

    /// [`TriangleBvh::new`] on a mesh's vertices and triangles as they are (no mesh
    /// copied to hold them).
    pub fn from_parts(vertices: &[DVec3], triangles: &[[u32; 3]]) -> TriangleBvh {
        let corners = |t: [u32; 3]| t.map(|i| vertices[i as usize]);
        let boxes: Vec<Aabb> = triangles.iter().map(|&t| Aabb::from_points(&corners(t))).collect();
        let bvh = Bvh::new(&boxes);
        drop(boxes);
        let mut slot = vec![0u32; triangles.len()];
        let mut leaves = Vec::with_capacity(triangles.len());
        for (k, &t) in bvh.order().iter().enumerate() {
            slot[t as usize] = k as u32;
            let f = triangles[t as usize];
            leaves.push((corners(f), f));
        }
        TriangleBvh { bvh, slot, leaves }
    }

    /// The tree itself, for queries of its own kind.
    pub fn bvh(&self) -> &Bvh {
        &self.bvh
    }

    /// Number of triangles.
    pub fn len(&self) -> usize {
        self.leaves.len()
    }

    /// True for an empty mesh.
    pub fn is_empty(&self) -> bool {
        self.leaves.is_empty()
    }

    /// Corners of triangle `t`.
    pub fn corners(&self, t: u32) -> [DVec3; 3] {
        self.leaves[self.slot[t as usize] as usize].0
    }

    /// Call `visit` with every triangle whose box overlaps `b`, until it returns `Break`.
    pub fn overlapping<F>(&self, b: &Aabb, visit: F) -> ControlFlow<()>
    where
        F: FnMut(u32) -> ControlFlow<()>,
    {
        self.bvh.query_box(b, visit)
    }

    /// [`TriangleBvh::overlapping`] handing over each triangle's corners and vertex
    /// numbers too (stored beside the tree, so they come without a lookup).
    pub fn overlapping_with<F>(&self, b: &Aabb, mut visit: F) -> ControlFlow<()>
    where
        F: FnMut(u32, &[DVec3; 3], [u32; 3]) -> ControlFlow<()>,
    {
        let order = self.bvh.order();
        self.bvh.query_box_slots(b, |slot| {
            let (corners, indices) = &self.leaves[slot as usize];
            visit(order[slot as usize], corners, *indices)
        })
    }

    /// The first triangle (not `skip`ped) that the ray `origin + t * dir` meets with
    /// `0 <= t <= t_max` (either side of the triangle).
    pub fn ray<S>(&self, origin: DVec3, dir: DVec3, t_max: f64, skip: S) -> Option<RayHit>
    where
        S: Fn(u32) -> bool,
    {
        self.bvh
            .ray(origin, dir, t_max, |t, best| {
                if skip(t) {
                    return None;
                }
                ray_triangle(origin, dir, self.corners(t)).filter(|&x| x <= best)
            })
            .map(|(triangle, t)| RayHit { triangle, t })
    }

    /// Whether a triangle is nearer to `p` than `dist`, its distance taken as
    /// [`TriangleBvh::closest`] gives it (so `closest(p, ..).distance < dist` exactly
    /// when this is true); the search stops at the first such triangle.
    pub fn within(&self, p: DVec3, dist: f64) -> bool {
        // The boxes are searched a little wider, so rounding in a box's distance
        // cannot skip a triangle just nearer than `dist`; the triangles are read in
        // leaf order, beside the tree.
        self.bvh.any_within_slots(p, dist * (1.0 + 1e-9), |slot| {
            let [a, b, c] = self.leaves[slot as usize].0;
            closest_point_on_triangle(p, a, b, c).distance_squared(p).sqrt() < dist
        })
    }

    /// The nearest point of the mesh (on triangles not `skip`ped) within `max_dist` of `p`.
    pub fn closest<S>(&self, p: DVec3, max_dist: f64, skip: S) -> Option<Closest>
    where
        S: Fn(u32) -> bool,
    {
        let mut point = DVec3::ZERO;
        let found = self.bvh.nearest(p, max_dist, |t, best| {
            if skip(t) {
                return None;
            }
            let [a, b, c] = self.corners(t);
            let q = closest_point_on_triangle(p, a, b, c);
            let d = q.distance_squared(p);
            if d <= best {
                point = q;
                Some(d)
            } else {
                None
            }
        });
        found.map(|(triangle, distance)| Closest { triangle, point, distance })
    }
}
