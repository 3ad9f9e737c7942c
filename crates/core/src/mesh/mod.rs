//! Indexed triangle meshes: adjacency, cleaning and orientation (thesis 3.3.1), the
//! repairs of thesis 2.5 and 2.6.2 (the umbrella test, hole filling, interpolation) and
//! simplification to a tolerance (issue 6).

mod adjacency;
mod border;
pub mod holes;
pub mod interpolate;
mod orient;
mod repair;
mod simplify;
pub mod umbrella;

pub use adjacency::{Adjacency, NO_NEIGHBOUR};
pub use border::{BorderEdge, border_loops, is_rim, plan_area};
pub use holes::{Fill, HoleOptions, HoleReport};
pub use interpolate::InterpolateReport;
pub use orient::{Orientation, orient};
pub use repair::{RepairOptions, RepairReport, repair};
pub use simplify::{Refusals, SimplifyOptions, SimplifyReport, simplify, triangle_quality};
pub use umbrella::UmbrellaReport;

use crate::geom::{Aabb, DVec3, triangle_area, triangle_normal};

/// Remove every triangle that uses the same three corners as an earlier one (in any
/// order or winding), keeping the first. Returns how many were removed.
pub fn remove_repeated_triangles(triangles: &mut Vec<[u32; 3]>) -> usize {
    let mut keys: Vec<([u32; 3], u32)> = triangles
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let mut k = *t;
            k.sort_unstable();
            (k, i as u32)
        })
        .collect();
    keys.sort_unstable();
    let mut keep = vec![true; triangles.len()];
    for w in keys.windows(2) {
        if w[0].0 == w[1].0 {
            keep[w[1].1 as usize] = false;
        }
    }
    let before = triangles.len();
    let mut i = 0;
    triangles.retain(|_| {
        i += 1;
        keep[i - 1]
    });
    before - triangles.len()
}

/// An indexed triangle mesh, counter-clockwise triangles seen from the front.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub vertices: Vec<DVec3>,
    /// Triangles indexing `vertices`.
    pub triangles: Vec<[u32; 3]>,
}

impl Mesh {
    /// A mesh from its parts.
    pub fn new(vertices: Vec<DVec3>, triangles: Vec<[u32; 3]>) -> Mesh {
        Mesh { vertices, triangles }
    }

    /// Corner positions of triangle `t`.
    pub fn corners(&self, t: usize) -> [DVec3; 3] {
        self.triangles[t].map(|i| self.vertices[i as usize])
    }

    /// Unit normal of triangle `t` (zero for a degenerate one).
    pub fn normal(&self, t: usize) -> DVec3 {
        let [a, b, c] = self.corners(t);
        triangle_normal(a, b, c).normalize_or_zero()
    }

    /// Total area.
    pub fn area(&self) -> f64 {
        // Fixed-order sum: the same bits on every target and thread count.
        (0..self.triangles.len())
            .map(|t| {
                let [a, b, c] = self.corners(t);
                triangle_area(a, b, c)
            })
            .sum()
    }

    /// Signed volume enclosed (positive for a closed mesh with outward normals).
    pub fn signed_volume(&self) -> f64 {
        (0..self.triangles.len())
            .map(|t| {
                let [a, b, c] = self.corners(t);
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    /// Mean edge length over all triangle edges (shared edges count twice).
    pub fn mean_edge_length(&self) -> f64 {
        if self.triangles.is_empty() {
            return 0.0;
        }
        let sum: f64 = (0..self.triangles.len())
            .map(|t| {
                let [a, b, c] = self.corners(t);
                a.distance(b) + b.distance(c) + c.distance(a)
            })
            .sum();
        sum / (3 * self.triangles.len()) as f64
    }

    /// Median triangle edge length (each edge once per triangle side; 0 for no
    /// triangles).
    pub fn median_edge_length(&self) -> f64 {
        let mut lens: Vec<f64> = Vec::with_capacity(self.triangles.len() * 3);
        for t in 0..self.triangles.len() {
            let [a, b, c] = self.corners(t);
            lens.extend([a.distance(b), b.distance(c), c.distance(a)]);
        }
        if lens.is_empty() {
            return 0.0;
        }
        let mid = lens.len() / 2;
        let (_, m, _) = lens.select_nth_unstable_by(mid, f64::total_cmp);
        *m
    }

    /// Bounding box of the vertices used by triangles.
    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for t in &self.triangles {
            for &i in t {
                b.extend(self.vertices[i as usize]);
            }
        }
        b
    }

    /// Check the mesh's invariants: indices in range, no repeated corner, finite
    /// coordinates. Returns every problem found.
    pub fn sanity_check(&self) -> Vec<String> {
        let mut problems = Vec::new();
        for (i, p) in self.vertices.iter().enumerate() {
            if !p.is_finite() {
                problems.push(format!("vertex {i} is not finite: {p}"));
            }
        }
        for (t, tri) in self.triangles.iter().enumerate() {
            if tri.iter().any(|&v| v as usize >= self.vertices.len()) {
                problems.push(format!("triangle {t} indexes a missing vertex: {tri:?}"));
            } else if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
                problems.push(format!("triangle {t} repeats a corner: {tri:?}"));
            }
        }
        problems
    }
}
