//! Tetrahedra of a closed surface (`quarry tss2tets`, thesis 3.2 and 4.5): a
//! tetrahedral mesh of the solid the surface encloses, whose volume is the surface's.
//!
//! Method: a boundary-conforming Delaunay tetrahedralization, refined for quality.
//! 1. The 3D Delaunay tetrahedralization of the surface's vertices
//!    ([`crate::reconstruct::delaunay3`]), then opened to more points
//!    ([`crate::reconstruct::delaunay3::Incremental`]).
//!    Without a quality bound, when every surface triangle is a Delaunay face already
//!    (a closed reconstruction's surface always is), the Delaunay tetrahedra labelled
//!    inside are the answer: steps 2 and 3 are skipped.
//! 2. A surface triangle that is not a Delaunay face has its longest edge split at
//!    the midpoint (the triangle on the other side of the edge with it), until every
//!    surface triangle is a face: the surface stays closed and keeps its shape exactly.
//! 3. With a quality bound ([`TetOptions::quality`], TetGen's `-q`): Delaunay
//!    refinement (Shewchuk). Inside tetrahedra whose circumradius is over the bound
//!    times their shortest edge (or, optionally, with a dihedral angle under a bound)
//!    get their circumcentre inserted, unless it would destroy or encroach a surface
//!    triangle (lie in its diametral sphere): then that triangle is split instead,
//!    each split checked before it is made to keep every surface triangle a face,
//!    so the surface stays a union of Delaunay faces (see [`refine`] for why this is
//!    exact). Splits stop at a quarter of the input triangle's shortest edge; a
//!    tetrahedron whose centre then still encroaches is left ([`TetMesh::unrefined`]).
//!    The points added for quality are bounded ([`TetOptions::max_added`]).
//! 4. The tetrahedra are labelled by a walk across faces from the hull's outside:
//!    crossing a surface triangle changes inside to outside and back. A tetrahedron
//!    reached with both labels means the surface does not close (or crosses itself).
//!
//! Because the refined surface is a union of Delaunay faces, the inside tetrahedra
//! fill exactly the solid it bounds: their volume is the surface's enclosed volume up
//! to rounding. [`Quality`] says how good they are (dihedral angles, radius-edge
//! ratios); radius-edge refinement removes needles and caps, not every sliver.

mod improve;
mod presplit;
mod refine;
mod surface;

pub use improve::Flips;

use crate::geom::DVec3;
use crate::mesh::{Adjacency, Mesh};
use crate::reconstruct::delaunay3::{Delaunay3Error, Delaunay3Options, Tetrahedralization, delaunay3};

/// A quality bound of the refinement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QualityBound {
    /// Largest circumradius / shortest edge ratio left (TetGen's `-q`; > 2 is
    /// guaranteed to end, smaller values may stop at [`TetOptions::max_added`]).
    pub radius_edge: f64,
    /// Smallest dihedral angle left, degrees (0: not checked; TetGen's `-q R/D`).
    /// Not guaranteed to be reached: slivers' circumcentres may make new slivers.
    pub min_dihedral: f64,
}

impl QualityBound {
    /// TetGen's default `-q` ratio.
    pub const DEFAULT_RADIUS_EDGE: f64 = 2.0;
}

impl Default for QualityBound {
    fn default() -> Self {
        QualityBound { radius_edge: Self::DEFAULT_RADIUS_EDGE, min_dihedral: 0.0 }
    }
}

/// Options of [`tetrahedralize`].
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct TetOptions {
    /// Refine to this bound (`None`: the conforming Delaunay tetrahedra only).
    pub quality: Option<QualityBound>,
    /// Most points the quality refinement adds (`None`:
    /// [`TetOptions::DEFAULT_ADDED_PER_VERTEX`] per surface vertex, plus 10,000).
    pub max_added: Option<usize>,
    /// Options of the 3D Delaunay tetrahedralization (threads, seed).
    pub delaunay: Delaunay3Options,
    /// When every surface triangle is a Delaunay face of the surface's vertices (a
    /// closed reconstruction's always are), take the Delaunay tetrahedra inside as
    /// they are, with no quality refinement even when [`TetOptions::quality`] is set
    /// (the skeleton's fast path; a surface that is not costs one Delaunay more).
    pub delaunay_first: bool,
}

impl TetOptions {
    /// Default bound of the points refinement adds, per surface vertex.
    pub const DEFAULT_ADDED_PER_VERTEX: usize = 8;

    /// No quality refinement.
    pub fn conforming() -> TetOptions {
        TetOptions { quality: None, ..TetOptions::default() }
    }
}

impl Default for TetOptions {
    fn default() -> Self {
        TetOptions {
            quality: Some(QualityBound::default()),
            max_added: None,
            delaunay: Delaunay3Options::default(),
            delaunay_first: false,
        }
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
        "{missing} surface triangles are still not faces of the tetrahedralization after {added} points were \
         added on the surface (near {near}): the surface has very sharp angles or crosses itself there"
    )]
    NotRecovered {
        /// Triangles still missing.
        missing: usize,
        /// Points added on the surface.
        added: usize,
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
    /// Pairs of tetrahedra (indices into `tets`) sharing a face, ascending.
    pub adjacent: Vec<(u32, u32)>,
    /// The refined surface: the input's triangles split at the added points.
    pub surface: Vec<[u32; 3]>,
    /// The input triangle each of `surface`'s lies in (index in the input mesh).
    pub origin: Vec<u32>,
    /// Points added at surface edge midpoints (to make every triangle a Delaunay
    /// face, and for quality).
    pub steiner: usize,
    /// Circumcentres added inside for quality.
    pub inside: usize,
    /// Circumcentres left out because they would encroach the surface (the surface
    /// triangles were split instead).
    pub rejected: usize,
    /// Tetrahedra over the bound left as they are: their circumcentre encroaches
    /// surface triangles that may not be split further (at the floor, or a split
    /// there would lose a surface triangle).
    pub unrefined: usize,
    /// The refinement stopped at [`TetOptions::max_added`] points: some tetrahedra
    /// may still be over the bound.
    pub bound_reached: bool,
    /// The quality refinement lost surface triangles (it checks every split so that
    /// it cannot: this is a safety net), so these are the unrefined conforming
    /// tetrahedra.
    pub abandoned: bool,
    /// The sliver flips made after the refinement (with a quality bound).
    pub flips: Flips,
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

    /// Tetrahedra whose radius-edge ratio is over `bound`.
    pub fn over_ratio(&self, bound: f64) -> usize {
        self.tets.iter().filter(|t| radius_edge(t.map(|i| self.points[i as usize])) > bound).count()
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
///
/// # Examples
/// ```
/// use quarry_core::{DVec3, Mesh};
/// use quarry_core::analyse::tets::{tetrahedralize, TetOptions};
/// // A tetrahedron's four faces, counter-clockwise seen from outside.
/// let p = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
/// let m = Mesh::new(p, vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]]);
/// let t = tetrahedralize(&m, &TetOptions::default()).unwrap();
/// assert!((t.volume() - 1.0 / 6.0).abs() < 1e-15);
/// ```
pub fn tetrahedralize(mesh: &Mesh, opts: &TetOptions) -> Result<TetMesh, TetError> {
    let welded = Mesh::new(mesh.vertices.clone(), weld(&mesh.vertices, &mesh.triangles)?);
    let adj = Adjacency::new(&welded);
    if adj.border_edges > 0 || adj.non_manifold_edges > 0 || welded.triangles.is_empty() {
        return Err(TetError::NotClosed { border: adj.border_edges, overused: adj.non_manifold_edges });
    }
    let used = {
        let mut u = vec![false; welded.vertices.len()];
        welded.triangles.iter().flatten().for_each(|&v| u[v as usize] = true);
        u.iter().filter(|&&x| x).count()
    };
    let Mesh { vertices: points, triangles: surface } = welded;
    if opts.quality.is_none() || opts.delaunay_first {
        let dt = delaunay3(&points, &opts.delaunay)?;
        if let Some(walls) = delaunay_walls(&dt, &surface) {
            // Every surface triangle is a Delaunay face already (a closed
            // reconstruction's surface always is): the solid's tetrahedra are the
            // Delaunay tetrahedra inside.
            return delaunay_inside(&dt, &walls, points, surface);
        }
        if opts.quality.is_none() {
            let origin = (0..surface.len() as u32).collect();
            return refined(mesh, opts, dt, points, surface, origin, used);
        }
    }
    // With a quality bound, thin triangles are cut first (see [`presplit`]).
    let (points, surface, cut_origin) = presplit::presplit(&points, &surface);
    let dt = delaunay3(&points, &opts.delaunay)?;
    refined(mesh, opts, dt, points, surface, cut_origin, used)
}

/// The Delaunay tetrahedra inside `walls`, with their adjacency from the Delaunay
/// neighbours.
fn delaunay_inside(
    dt: &Tetrahedralization,
    walls: &[u8],
    points: Vec<DVec3>,
    surface: Vec<[u32; 3]>,
) -> Result<TetMesh, TetError> {
    let inside = label_walls(dt, walls)?;
    // Inside tetrahedra sharing a face, from the Delaunay neighbours.
    let mut index = vec![u32::MAX; dt.tets().len()];
    for (k, &t) in inside.iter().enumerate() {
        index[t] = k as u32;
    }
    let mut adjacent = Vec::with_capacity(inside.len() * 2);
    for (k, &t) in inside.iter().enumerate() {
        // The later inside neighbours, ascending (no list allocated per tetrahedron).
        let mut across = dt.neighbours()[t].map(|u| index[u as usize]);
        across.sort_unstable();
        adjacent.extend(across.into_iter().filter(|&j| j != u32::MAX && j > k as u32).map(|j| (k as u32, j)));
    }
    Ok(TetMesh {
        points,
        tets: inside.into_iter().map(|t| dt.tets()[t]).collect(),
        adjacent,
        origin: (0..surface.len() as u32).collect(),
        surface,
        unrefined: 0,
        steiner: 0,
        inside: 0,
        rejected: 0,
        bound_reached: false,
        abandoned: false,
        flips: Flips::default(),
    })
}

/// Surface recovery and (with a bound) quality refinement of `dt`.
fn refined(
    mesh: &Mesh,
    opts: &TetOptions,
    dt: Tetrahedralization,
    points: Vec<DVec3>,
    surface: Vec<[u32; 3]>,
    cut_origin: Vec<u32>,
    used: usize,
) -> Result<TetMesh, TetError> {
    let cut = points.len() - mesh.vertices.len();
    let budget = opts.max_added.unwrap_or(TetOptions::DEFAULT_ADDED_PER_VERTEX * used + 10_000);
    let mut r = refine::refine(dt.clone(), surface.clone(), opts.quality, budget);
    let abandoned = opts.quality.is_some() && !r.missing.is_empty();
    if abandoned {
        // The quality refinement could not keep every surface triangle a face (sharp
        // creases, near-flat strips): the conforming tetrahedra, unrefined, instead.
        r = refine::refine(dt, surface, None, 0);
    }
    if let Some(f) = r.missing.first() {
        let near = f.map(|i| r.dt.points()[i as usize]);
        return Err(TetError::NotRecovered {
            missing: r.missing.len(),
            added: r.on_surface,
            near: (near[0] + near[1] + near[2]) / 3.0,
        });
    }
    let inside = label(&r.dt, &r.surface)?;
    let mut tets: Vec<[u32; 4]> = inside.into_iter().map(|t| r.dt.tets()[t]).collect();
    let mut flips = Flips::default();
    let mut unrefined = r.unrefined;
    if let Some(b) = opts.quality
        && !abandoned
    {
        (tets, flips) = improve::improve(r.dt.points(), tets, &mut r.surface, b.radius_edge);
        // Those over the bound after the flips (the same test as the refinement's).
        unrefined = tets
            .iter()
            .filter(|t| {
                let p = t.map(|i| r.dt.points()[i as usize]);
                radius_edge(p) > b.radius_edge
                    || (b.min_dihedral > 0.0 && dihedral_range(p).0 < b.min_dihedral)
            })
            .count();
    }
    Ok(TetMesh {
        points: r.dt.points().to_vec(),
        adjacent: adjacency(&tets),
        tets,
        surface: r.surface,
        origin: r.origin.into_iter().map(|o| cut_origin[o as usize]).collect(),
        unrefined,
        steiner: r.on_surface + cut,
        inside: r.inside,
        rejected: r.rejected,
        bound_reached: r.bound_reached,
        abandoned,
        flips,
    })
}

/// Pairs of tetrahedra sharing a face, ascending (by sorting their faces).
fn adjacency(tets: &[[u32; 4]]) -> Vec<(u32, u32)> {
    use rayon::prelude::*;
    let mut faces: Vec<([u32; 3], u32)> = Vec::with_capacity(tets.len() * 4);
    for (i, t) in tets.iter().enumerate() {
        for skip in 0..4 {
            let mut f = [0u32; 3];
            let mut k = 0;
            for (j, &v) in t.iter().enumerate() {
                if j != skip {
                    f[k] = v;
                    k += 1;
                }
            }
            f.sort_unstable();
            faces.push((f, i as u32));
        }
    }
    faces.par_sort_unstable();
    let mut adjacent = Vec::with_capacity(faces.len() / 2);
    for w in faces.windows(2) {
        if w[0].0 == w[1].0 {
            adjacent.push((w[0].1.min(w[1].1), w[0].1.max(w[1].1)));
        }
    }
    adjacent.par_sort_unstable();
    adjacent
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
    // The keys beside the indices, so the sort reads them in sequence.
    let mut order: Vec<([u64; 3], u32)> = (0..points.len() as u32).map(|i| (key(i), i)).collect();
    order.sort_unstable();
    let mut to: Vec<u32> = (0..points.len() as u32).collect();
    for w in order.windows(2) {
        if w[0].0 == w[1].0 {
            to[w[1].1 as usize] = to[w[0].1 as usize];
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

pub(super) const EDGES: [(usize, usize); 6] = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];

/// Inside tetrahedra, ascending: a breadth-first walk from the hull tetrahedra
/// (outside), changing side at each surface triangle.
fn label(dt: &Tetrahedralization, surface: &[[u32; 3]]) -> Result<Vec<usize>, TetError> {
    label_walls(dt, &walls(dt, surface).0)
}

/// [`walls`] when every triangle of `surface` is a face of `dt`; `None` when some are
/// not (they need recovery).
fn delaunay_walls(dt: &Tetrahedralization, surface: &[[u32; 3]]) -> Option<Vec<u8>> {
    let (w, all) = walls(dt, surface);
    all.then_some(w)
}

/// Per tetrahedron of `dt`, a bit per face (`1 << f`) that is a triangle of `surface`,
/// and whether every triangle was found.
fn walls(dt: &Tetrahedralization, surface: &[[u32; 3]]) -> (Vec<u8>, bool) {
    // The surface's triangles by their smallest corner (CSR), the other two ascending.
    let n = dt.points().len();
    let mut offsets = vec![0u32; n + 1];
    for f in surface {
        offsets[key3(*f)[0] as usize + 1] += 1;
    }
    for i in 0..n {
        offsets[i + 1] += offsets[i];
    }
    let mut fill = offsets.clone();
    let mut rest = vec![[0u32; 2]; surface.len()];
    for f in surface {
        let [a, b, c] = key3(*f);
        rest[fill[a as usize] as usize] = [b, c];
        fill[a as usize] += 1;
    }
    let mut found = vec![false; surface.len()];
    let mut walls = vec![0u8; dt.tets().len()];
    for (t, w) in walls.iter_mut().enumerate() {
        // A hull tetrahedron's finite face may be a surface triangle too.
        for f in 0..4 {
            let [a, b, c] = key3(dt.face(t, f));
            let (lo, hi) = (offsets[a as usize] as usize, offsets[a as usize + 1] as usize);
            if let Some(k) = rest[lo..hi].iter().position(|&r| r == [b, c]) {
                *w |= 1 << f;
                found[lo + k] = true;
            }
        }
    }
    let all = found.iter().all(|&x| x);
    (walls, all)
}

/// [`label`] with the surface's faces given per tetrahedron ([`walls`]).
fn label_walls(dt: &Tetrahedralization, walls: &[u8]) -> Result<Vec<usize>, TetError> {
    const UNSEEN: u8 = 2;
    let n = dt.tets().len();
    let mut side = vec![UNSEEN; n]; // 0 outside, 1 inside
    let mut queue: Vec<u32> = Vec::with_capacity(n);
    for (t, s) in side.iter_mut().enumerate() {
        if !dt.is_finite(t) {
            *s = 0;
            queue.push(t as u32);
        }
    }
    let mut head = 0;
    while head < queue.len() {
        let t = queue[head] as usize;
        head += 1;
        for f in 0..4 {
            let u = dt.neighbours()[t][f] as usize;
            let s = if walls[t] & (1 << f) != 0 { 1 - side[t] } else { side[t] };
            if side[u] == UNSEEN {
                side[u] = s;
                queue.push(u as u32);
            } else if side[u] != s {
                let near = if dt.is_finite(u) {
                    dt.tets()[u].iter().map(|&i| dt.points()[i as usize]).sum::<DVec3>() / 4.0
                } else {
                    dt.points()[dt.face(t, f)[0] as usize]
                };
                return Err(TetError::Inconsistent { near });
            }
        }
    }
    Ok((0..n).filter(|&t| side[t] == 1).collect())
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
