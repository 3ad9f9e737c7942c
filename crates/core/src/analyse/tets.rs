//! Tetrahedra of a closed surface (`quarry tss2tets`, thesis 3.2 and 4.5): a
//! tetrahedral mesh of the solid the surface encloses, whose volume is the surface's.
//!
//! Method: a boundary-conforming Delaunay tetrahedralization.
//! 1. The 3D Delaunay tetrahedralization of the surface's vertices
//!    ([`crate::reconstruct::delaunay3`]).
//! 2. Every surface edge that is not an edge of it is split at its midpoint, and
//!    every surface triangle that is not a face of it has its three edges split; the
//!    triangles around a split edge are split with it, so the surface stays closed
//!    and keeps its shape exactly (midpoints lie on the triangles). Repeat from 1
//!    until every surface triangle is a Delaunay face (or [`TetOptions::max_rounds`]).
//! 3. The tetrahedra are labelled by a walk across faces from the hull's outside:
//!    crossing a surface triangle changes inside to outside and back. A tetrahedron
//!    reached with both labels means the surface does not close (or crosses itself).
//!
//! Because the refined surface is a union of Delaunay faces, the inside tetrahedra
//! fill exactly the solid it bounds: their volume is the surface's enclosed volume up
//! to rounding. The tetrahedra are those of a Delaunay tetrahedralization restricted
//! to the solid; no quality refinement is done, and [`Quality`] says how good they
//! are (dihedral angles, radius-edge ratios).

use crate::geom::DVec3;
use crate::mesh::{Adjacency, Mesh};
use crate::reconstruct::delaunay3::{Delaunay3Error, Delaunay3Options, Tetrahedralization, delaunay3};
use std::collections::BTreeMap;

/// Options of [`tetrahedralize`].
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct TetOptions {
    /// Rounds of edge splitting before giving up on triangles that are still not
    /// Delaunay faces.
    pub max_rounds: usize,
    /// Options of the 3D Delaunay tetrahedralization (threads, seed).
    pub delaunay: Delaunay3Options,
}

impl TetOptions {
    /// Default of [`TetOptions::max_rounds`].
    pub const DEFAULT_MAX_ROUNDS: usize = 16;
}

impl Default for TetOptions {
    fn default() -> Self {
        TetOptions { max_rounds: Self::DEFAULT_MAX_ROUNDS, delaunay: Delaunay3Options::default() }
    }
}

/// Why a surface has no tetrahedral mesh.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TetError {
    /// The surface has border edges (or edges of more than two triangles).
    #[error(
        "the surface is not closed: {border} edges belong to one triangle only and {overused} to more than two; \
         tetrahedra need a closed surface (repair it first: fill its holes)"
    )]
    NotClosed {
        /// Edges of exactly one triangle.
        border: usize,
        /// Edges of three or more triangles.
        overused: usize,
    },
    /// A triangle's corners repeat one point (after merging repeated vertices).
    #[error(
        "triangle {triangle} has two corners at the same point {point}: the surface has a zero-area triangle"
    )]
    Degenerate {
        /// Index of the triangle in the input.
        triangle: usize,
        /// The repeated point.
        point: DVec3,
    },
    /// The vertices enclose no volume, or a coordinate is not finite.
    #[error("{0}")]
    Delaunay(#[from] Delaunay3Error),
    /// Some triangles never became Delaunay faces.
    #[error(
        "{missing} surface triangles are still not faces of the tetrahedralization after {rounds} rounds of \
         splitting (near {near}): the surface has very sharp angles or crosses itself there"
    )]
    NotRecovered {
        /// Triangles still missing.
        missing: usize,
        /// Rounds run.
        rounds: usize,
        /// A point on the first of them.
        near: DVec3,
    },
    /// The walk from outside reached a tetrahedron as both inside and outside.
    #[error(
        "the surface does not separate inside from outside near {near}: it crosses itself or is not closed"
    )]
    Inconsistent {
        /// The centroid of a tetrahedron reached with both labels.
        near: DVec3,
    },
}

/// Shape figures of a set of tetrahedra.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Quality {
    /// The smallest dihedral angle, degrees.
    pub min_dihedral: f64,
    /// The largest dihedral angle, degrees.
    pub max_dihedral: f64,
    /// The largest ratio of circumradius to shortest edge (a regular tetrahedron has
    /// 0.612; TetGen's `-q` default bound is 2.0).
    pub max_radius_edge: f64,
    /// Tetrahedra with a dihedral angle under 5 degrees (slivers and needles).
    pub under_5_degrees: usize,
}

/// A tetrahedral mesh of a closed surface's solid.
#[derive(Clone, Debug, PartialEq)]
pub struct TetMesh {
    /// Vertices: the surface's (repeated ones included, unused) and then the points
    /// added on it.
    pub points: Vec<DVec3>,
    /// Tetrahedra inside the surface, positively oriented:
    /// `(b - a) x (c - a) . (d - a) > 0`.
    pub tets: Vec<[u32; 4]>,
    /// The refined surface: the input's triangles split at the added points.
    pub surface: Vec<[u32; 3]>,
    /// Points added on surface edges to make every triangle a Delaunay face.
    pub steiner: usize,
    /// Delaunay rounds run.
    pub rounds: usize,
}

impl TetMesh {
    /// The total volume of the tetrahedra (compensated sum, in a fixed order).
    pub fn volume(&self) -> f64 {
        let mut sum = Neumaier::default();
        for t in &self.tets {
            let [a, b, c, d] = t.map(|i| self.points[i as usize]);
            sum.add(signed_volume(a, b, c, d));
        }
        sum.value()
    }

    /// The volume the refined surface encloses (divergence theorem, compensated sum).
    pub fn surface_volume(&self) -> f64 {
        let o = self.points.first().copied().unwrap_or(DVec3::ZERO);
        let mut sum = Neumaier::default();
        for f in &self.surface {
            let [a, b, c] = f.map(|i| self.points[i as usize] - o);
            sum.add(a.dot(b.cross(c)) / 6.0);
        }
        sum.value()
    }

    /// Dihedral angles and radius-edge ratios of the tetrahedra.
    pub fn quality(&self) -> Quality {
        let mut q =
            Quality { min_dihedral: 180.0, max_dihedral: 0.0, max_radius_edge: 0.0, under_5_degrees: 0 };
        if self.tets.is_empty() {
            return Quality::default();
        }
        for t in &self.tets {
            let p = t.map(|i| self.points[i as usize]);
            let (lo, hi) = dihedral_range(p);
            q.min_dihedral = q.min_dihedral.min(lo);
            q.max_dihedral = q.max_dihedral.max(hi);
            if lo < 5.0 {
                q.under_5_degrees += 1;
            }
            q.max_radius_edge = q.max_radius_edge.max(radius_edge(p));
        }
        q
    }
}

/// The tetrahedra of the solid `mesh` bounds (a closed surface, any orientation of
/// its shells).
///
/// # Errors
/// See [`TetError`]: an open surface, a zero-area triangle, vertices without
/// volume, triangles that cannot be made Delaunay faces, a self-crossing surface.
pub fn tetrahedralize(mesh: &Mesh, opts: &TetOptions) -> Result<TetMesh, TetError> {
    let welded = Mesh::new(mesh.vertices.clone(), weld(&mesh.vertices, &mesh.triangles)?);
    let adj = Adjacency::new(&welded);
    if adj.border_edges > 0 || adj.non_manifold_edges > 0 || welded.triangles.is_empty() {
        return Err(TetError::NotClosed { border: adj.border_edges, overused: adj.non_manifold_edges });
    }
    let Mesh { vertices: mut points, triangles: mut surface } = welded;
    let mut rounds = 0;
    loop {
        rounds += 1;
        let dt = delaunay3(&points, &opts.delaunay)?;
        let edges = dt_edges(&dt);
        let faces = dt_faces(&dt);
        let mut split: Vec<(u32, u32)> = Vec::new();
        for f in &surface {
            for k in 0..3 {
                let e = key2(f[k], f[(k + 1) % 3]);
                if edges.binary_search(&e).is_err() {
                    split.push(e);
                }
            }
        }
        let mut missing = 0;
        let mut first_missing = None;
        if split.is_empty() {
            for f in &surface {
                if faces.binary_search(&key3(*f)).is_err() {
                    missing += 1;
                    first_missing.get_or_insert(*f);
                    for k in 0..3 {
                        split.push(key2(f[k], f[(k + 1) % 3]));
                    }
                }
            }
        }
        if split.is_empty() {
            let inside = label(&dt, &surface)?;
            let tets = inside.into_iter().map(|t| dt.tets()[t]).collect();
            let steiner = points.len() - mesh.vertices.len();
            return Ok(TetMesh { points, tets, surface, steiner, rounds });
        }
        if rounds >= opts.max_rounds {
            let f = first_missing.unwrap_or(surface[0]);
            let near = f.map(|i| points[i as usize]);
            return Err(TetError::NotRecovered {
                missing: missing.max(1),
                rounds,
                near: (near[0] + near[1] + near[2]) / 3.0,
            });
        }
        split.sort_unstable();
        split.dedup();
        surface = subdivide(&mut points, &surface, &split);
    }
}

fn key2(a: u32, b: u32) -> (u32, u32) {
    if a < b { (a, b) } else { (b, a) }
}

fn key3(mut f: [u32; 3]) -> [u32; 3] {
    f.sort_unstable();
    f
}

/// Point triangles at repeated vertices (equal coordinates) to the first of them.
fn weld(points: &[DVec3], surface: &[[u32; 3]]) -> Result<Vec<[u32; 3]>, TetError> {
    let key = |i: u32| {
        let p = points[i as usize];
        // -0.0 and 0.0 are one point.
        [p.x + 0.0, p.y + 0.0, p.z + 0.0].map(f64::to_bits)
    };
    let mut order: Vec<u32> = (0..points.len() as u32).collect();
    order.sort_unstable_by_key(|&i| (key(i), i));
    let mut to: Vec<u32> = (0..points.len() as u32).collect();
    for w in order.windows(2) {
        if key(w[0]) == key(w[1]) {
            to[w[1] as usize] = to[w[0] as usize];
        }
    }
    let mut out = Vec::with_capacity(surface.len());
    for (t, f) in surface.iter().enumerate() {
        if f.iter().any(|&i| i as usize >= points.len()) {
            return Err(TetError::Degenerate { triangle: t, point: DVec3::splat(f64::NAN) });
        }
        let g = f.map(|i| to[i as usize]);
        if g[0] == g[1] || g[1] == g[2] || g[2] == g[0] {
            let v = if g[0] == g[1] || g[0] == g[2] { g[0] } else { g[1] };
            return Err(TetError::Degenerate { triangle: t, point: points[v as usize] });
        }
        out.push(g);
    }
    Ok(out)
}

const EDGES: [(usize, usize); 6] = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];

fn dt_edges(dt: &Tetrahedralization) -> Vec<(u32, u32)> {
    let mut out: Vec<(u32, u32)> = Vec::with_capacity(dt.finite_count() * 6);
    for t in dt.finite_tets() {
        let v = dt.tets()[t];
        out.extend(EDGES.iter().map(|&(i, j)| key2(v[i], v[j])));
    }
    out.sort_unstable();
    out.dedup();
    out
}

fn dt_faces(dt: &Tetrahedralization) -> Vec<[u32; 3]> {
    let mut out: Vec<[u32; 3]> = Vec::with_capacity(dt.finite_count() * 4);
    for t in dt.finite_tets() {
        out.extend((0..4).map(|f| key3(dt.face(t, f))));
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// Inside tetrahedra, ascending: a breadth-first walk from the hull tetrahedra
/// (outside), changing side at each surface triangle.
fn label(dt: &Tetrahedralization, surface: &[[u32; 3]]) -> Result<Vec<usize>, TetError> {
    let mut walls: Vec<[u32; 3]> = surface.iter().map(|&f| key3(f)).collect();
    walls.sort_unstable();
    const UNSEEN: u8 = 2;
    let n = dt.tets().len();
    let mut side = vec![UNSEEN; n]; // 0 outside, 1 inside
    let mut queue = std::collections::VecDeque::new();
    for (t, s) in side.iter_mut().enumerate() {
        if !dt.is_finite(t) {
            *s = 0;
            queue.push_back(t);
        }
    }
    while let Some(t) = queue.pop_front() {
        for f in 0..4 {
            let u = dt.neighbours()[t][f] as usize;
            let face = dt.face(t, f);
            let wall =
                !face.contains(&Tetrahedralization::INFINITE) && walls.binary_search(&key3(face)).is_ok();
            let s = if wall { 1 - side[t] } else { side[t] };
            if side[u] == UNSEEN {
                side[u] = s;
                queue.push_back(u);
            } else if side[u] != s {
                let c = dt.tets()[u];
                let near = if dt.is_finite(u) {
                    c.iter().map(|&i| dt.points()[i as usize]).sum::<DVec3>() / 4.0
                } else {
                    dt.points()[face[0] as usize]
                };
                return Err(TetError::Inconsistent { near });
            }
        }
    }
    Ok((0..n).filter(|&t| side[t] == 1).collect())
}

/// Split `edges` (sorted) at their midpoints and the triangles around them, keeping
/// each triangle's orientation.
fn subdivide(points: &mut Vec<DVec3>, surface: &[[u32; 3]], edges: &[(u32, u32)]) -> Vec<[u32; 3]> {
    let mut mid = BTreeMap::new();
    for &(a, b) in edges {
        let m = points.len() as u32;
        points.push((points[a as usize] + points[b as usize]) * 0.5);
        mid.insert((a, b), m);
    }
    let mut out = Vec::with_capacity(surface.len() + 2 * edges.len());
    for &f in surface {
        let m = [0, 1, 2].map(|k| mid.get(&key2(f[k], f[(k + 1) % 3])).copied());
        match m.iter().filter(|x| x.is_some()).count() {
            0 => out.push(f),
            1 => {
                let k = m.iter().position(Option::is_some).unwrap_or(0);
                let (a, b, c) = (f[k], f[(k + 1) % 3], f[(k + 2) % 3]);
                let ab = m[k].unwrap_or(a);
                out.push([a, ab, c]);
                out.push([ab, b, c]);
            }
            2 => {
                // Rotate so that edges a-b and b-c are split and c-a is not.
                let k = m.iter().position(Option::is_none).unwrap_or(0);
                let (a, b, c) = (f[(k + 1) % 3], f[(k + 2) % 3], f[k]);
                let ab = m[(k + 1) % 3].unwrap_or(a);
                let bc = m[(k + 2) % 3].unwrap_or(b);
                out.push([ab, b, bc]);
                // The quadrilateral a, ab, bc, c: cut along its shorter diagonal.
                let p = |i: u32| points[i as usize];
                if p(a).distance_squared(p(bc)) <= p(ab).distance_squared(p(c)) {
                    out.push([a, ab, bc]);
                    out.push([a, bc, c]);
                } else {
                    out.push([a, ab, c]);
                    out.push([ab, bc, c]);
                }
            }
            _ => {
                let (a, b, c) = (f[0], f[1], f[2]);
                let (ab, bc, ca) = (m[0].unwrap_or(a), m[1].unwrap_or(b), m[2].unwrap_or(c));
                out.push([a, ab, ca]);
                out.push([ab, b, bc]);
                out.push([ca, bc, c]);
                out.push([ab, bc, ca]);
            }
        }
    }
    out
}

fn signed_volume(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> f64 {
    (b - a).cross(c - a).dot(d - a) / 6.0
}

/// The smallest and largest dihedral angle of a tetrahedron, degrees.
fn dihedral_range(p: [DVec3; 4]) -> (f64, f64) {
    // Outward normals of the faces opposite each corner.
    let normal = |i: usize| {
        let [a, b, c] = [(i + 1) % 4, (i + 2) % 4, (i + 3) % 4].map(|k| p[k]);
        let n = (b - a).cross(c - a);
        // Point it away from the opposite corner.
        if n.dot(p[i] - a) > 0.0 { -n } else { n }
    };
    let n = [0, 1, 2, 3].map(|i| normal(i).normalize_or_zero());
    let (mut lo, mut hi) = (180.0f64, 0.0f64);
    for i in 0..4 {
        for j in i + 1..4 {
            // The dihedral angle along the edge shared by faces i and j.
            let angle = 180.0 - n[i].dot(n[j]).clamp(-1.0, 1.0).acos().to_degrees();
            lo = lo.min(angle);
            hi = hi.max(angle);
        }
    }
    (lo, hi)
}

fn radius_edge(p: [DVec3; 4]) -> f64 {
    let r = crate::reconstruct::delaunay3::circumcenter(p[0], p[1], p[2], p[3]).distance(p[0]);
    let shortest = EDGES.iter().map(|&(i, j)| p[i].distance(p[j])).fold(f64::INFINITY, f64::min);
    if shortest > 0.0 { r / shortest } else { f64::INFINITY }
}

/// Neumaier's compensated sum.
#[derive(Default)]
struct Neumaier {
    sum: f64,
    c: f64,
}

impl Neumaier {
    fn add(&mut self, x: f64) {
        let t = self.sum + x;
        if self.sum.abs() >= x.abs() {
            self.c += (self.sum - t) + x;
        } else {
            self.c += (x - t) + self.sum;
        }
        self.sum = t;
    }

    fn value(&self) -> f64 {
        self.sum + self.c
    }
}

#[cfg(test)]
mod tests;
