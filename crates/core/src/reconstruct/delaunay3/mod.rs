//! 3D Delaunay tetrahedralization in pure Rust.
//!
//! - Exact predicates (`robust`, Shewchuk's adaptive arithmetic) behind a
//!   semi-static floating-point filter ([`predicates`]).
//! - Symbolic perturbation keyed on each point's index in the input (Devillers and
//!   Teillaud 2011): cospherical and coplanar inputs (cubic grids, points on a
//!   sphere, flat faces of the hull) always decide, and the tetrahedralization is
//!   unique: the same whatever the insertion order or the number of threads.
//! - Insertion in BRIO order with Hilbert-sorted rounds, walking point location from
//!   the last new tetrahedron, Bowyer-Watson cavities, an infinite vertex joined to
//!   every hull facet.
//! - On two threads: the points split at a plane across the longest axis, each half
//!   tetrahedralized alone (serially, no locks), the tetrahedra whose balls cross the
//!   plane redone from their corners (a thin slab) and merged (see [`split`]).
//! - On more threads, or when the split does not pay: threads insert spatially
//!   separate runs of each round at once, each tetrahedron locked by the thread that
//!   works on it (for its next few thousand locks); an insertion that meets another
//!   thread's lock changes nothing and is retried later (see [`parallel`]).
//! - With the perturbation the result is the serial one whatever the threads.
//! - Output in a canonical order (see [`Tetrahedralization`]): identical bytes for
//!   any thread count, on any target.
//!
//! Repeated points are found and reported ([`Tetrahedralization::duplicates`]), not
//! inserted. Inputs with no volume (fewer than four distinct points, all on a line,
//! all in a plane) are an error that says which.

mod check;
pub mod hash;
pub mod incremental;
mod insert;
mod parallel;
pub mod predicates;
mod sort;
mod split;

use crate::geom::DVec3;
pub use incremental::{Incremental, Refused};
use insert::{FACES, Geometry, INF, NONE, Scratch, VecStore};
use predicates::P;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU32, Ordering};

/// Options of [`delaunay3`].
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct Delaunay3Options {
    /// Threads to insert with: 0 uses the current rayon pool's threads, 1 is serial.
    /// The result does not depend on it.
    pub threads: usize,
    /// Seed of the randomized insertion order. The tetrahedra do not depend on it, the
    /// order they are listed in does.
    pub seed: u64,
}

impl Delaunay3Options {
    /// Below this many points one thread is as fast as several.
    pub const DEFAULT_PARALLEL_MIN_POINTS: usize = 20_000;
}

impl Default for Delaunay3Options {
    fn default() -> Self {
        Delaunay3Options { threads: 0, seed: 0x5155_4152_5259 }
    }
}

/// Why no tetrahedralization exists.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Delaunay3Error {
    /// A coordinate is NaN or infinite.
    #[error("point {index} has a coordinate that is not a finite number: {point}")]
    NotFinite {
        /// Index of the point in the input.
        index: usize,
        /// The point.
        point: DVec3,
    },
    /// Fewer than four distinct points.
    #[error("only {distinct} distinct points: a tetrahedralization needs at least 4 not in one plane")]
    TooFewPoints {
        /// Distinct points.
        distinct: usize,
    },
    /// All points on one line.
    #[error("all {points} points lie on one line: they enclose no volume")]
    Collinear {
        /// Points given.
        points: usize,
    },
    /// All points in one plane.
    #[error("all {points} points lie in one plane (normal {normal:.4}): they enclose no volume")]
    Coplanar {
        /// Points given.
        points: usize,
        /// Unit normal of the plane.
        normal: DVec3,
    },
    /// Tetrahedra handed to [`from_tets`] that do not fit together.
    #[error("the tetrahedra do not form a tetrahedralization: {0}")]
    NotATetrahedralization(String),
    /// More points than 32-bit indices can number.
    #[error("{0} points: at most 4,294,967,294 can be triangulated")]
    TooManyPoints(usize),
}

/// A point left out because it repeats an earlier one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Duplicate {
    /// Index of the repeated point in the input.
    pub point: u32,
    /// Index of the vertex it repeats.
    pub vertex: u32,
}

/// A Delaunay tetrahedralization of a point set, with the hull closed by tetrahedra
/// on a vertex at infinity ([`Tetrahedralization::INFINITE`]).
///
/// Conventions (every tetrahedron, finite or not):
/// - corners `[a, b, c, d]` are input point indices; a finite tetrahedron is
///   positively oriented: `(b - a) x (c - a) . (d - a) > 0`;
/// - face `i` is the one opposite corner `i`, and `neighbours()[t][i]` is the
///   tetrahedron across it; [`Tetrahedralization::face`] lists its corners
///   counter-clockwise seen from outside `t`;
/// - a hull tetrahedron has the infinite vertex as one corner; putting a point far
///   outside the hull facet in its place gives a positive tetrahedron;
/// - canonical form: each tetrahedron's corners are rotated (an even permutation,
///   so the orientation is kept) to start with the smallest index and then the
///   smallest of the other three. The tetrahedra (a set that depends on the points
///   alone) are listed in an order that depends only on the points and
///   [`Delaunay3Options::seed`]: never on the thread count or the target.
#[derive(Clone, Debug, PartialEq)]
pub struct Tetrahedralization {
    points: Vec<DVec3>,
    tets: Vec<[u32; 4]>,
    neighbours: Vec<[u32; 4]>,
    duplicates: Vec<Duplicate>,
    finite: usize,
}

impl Tetrahedralization {
    /// The vertex at infinity.
    pub const INFINITE: u32 = INF;

    /// The input points (all of them, repeated ones included).
    pub fn points(&self) -> &[DVec3] {
        &self.points
    }

    /// Every tetrahedron, finite and hull ones, in canonical order.
    pub fn tets(&self) -> &[[u32; 4]] {
        &self.tets
    }

    /// Neighbours: `neighbours()[t][i]` is across the face opposite corner `i`.
    pub fn neighbours(&self) -> &[[u32; 4]] {
        &self.neighbours
    }

    /// Whether `t` has four finite corners.
    pub fn is_finite(&self, t: usize) -> bool {
        !self.tets[t].contains(&INF)
    }

    /// Number of finite tetrahedra.
    pub fn finite_count(&self) -> usize {
        self.finite
    }

    /// Indices of the finite tetrahedra.
    pub fn finite_tets(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.tets.len()).filter(|&t| self.is_finite(t))
    }

    /// Points left out as repeats, by input index.
    pub fn duplicates(&self) -> &[Duplicate] {
        &self.duplicates
    }

    /// Corners of face `f` of `t`, counter-clockwise seen from outside `t`.
    pub fn face(&self, t: usize, f: usize) -> [u32; 3] {
        let v = self.tets[t];
        FACES[f].map(|k| v[k])
    }

    /// The hull: one triangle per hull facet, counter-clockwise seen from outside.
    pub fn hull(&self) -> Vec<[u32; 3]> {
        let mut out = Vec::new();
        for (t, v) in self.tets.iter().enumerate() {
            if let Some(i) = v.iter().position(|&x| x == INF) {
                // The face opposite the infinite corner faces away from it: into the hull.
                let [a, b, c] = self.face(t, i);
                out.push([a, c, b]);
            }
        }
        out
    }

    /// Circumcentre of finite tetrahedron `t` (floating point; far away for a flat one).
    pub fn circumcenter(&self, t: usize) -> DVec3 {
        let [a, b, c, d] = self.tets[t].map(|i| self.points[i as usize]);
        circumcenter(a, b, c, d)
    }

    /// For each vertex, the tetrahedra (finite and hull) that have it as a corner:
    /// `(offsets, tets)` with vertex `v`'s in `tets[offsets[v]..offsets[v + 1]]`,
    /// ascending. Repeated points have none.
    pub fn vertex_tets(&self) -> (Vec<u32>, Vec<u32>) {
        let n = self.points.len();
        let mut offsets = vec![0u32; n + 1];
        for v in &self.tets {
            for &x in v {
                if x != INF {
                    offsets[x as usize + 1] += 1;
                }
            }
        }
        for i in 0..n {
            offsets[i + 1] += offsets[i];
        }
        let mut fill = offsets.clone();
        let mut tets = vec![0u32; offsets[n] as usize];
        for (t, v) in self.tets.iter().enumerate() {
            for &x in v {
                if x != INF {
                    tets[fill[x as usize] as usize] = t as u32;
                    fill[x as usize] += 1;
                }
            }
        }
        (offsets, tets)
    }

    /// Check the invariants: corners and neighbours consistent, finite tetrahedra
    /// positively oriented (exactly), every face locally Delaunay under the
    /// perturbation (so the whole is Delaunay), the hull convex, every point a vertex
    /// or a reported repeat. Returns every problem found (empty when sound).
    pub fn sanity_check(&self) -> Vec<String> {
        check::check(self)
    }
}

/// Circumcentre of a tetrahedron.
pub fn circumcenter(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> DVec3 {
    let (ba, ca, da) = (b - a, c - a, d - a);
    let (lb, lc, ld) = (ba.length_squared(), ca.length_squared(), da.length_squared());
    let den = 2.0 * ba.dot(ca.cross(da));
    let num = ca.cross(da) * lb + da.cross(ba) * lc + ba.cross(ca) * ld;
    a + num / den
}

/// The Delaunay tetrahedralization of `points`.
///
/// # Errors
/// A coordinate that is not finite, or points that enclose no volume (fewer than
/// four distinct, all on a line, all in a plane).
///
/// # Examples
/// ```
/// use quarry_core::DVec3;
/// use quarry_core::reconstruct::delaunay3::{delaunay3, Delaunay3Options};
/// // The eight corners of a cube: cospherical, decided by the perturbation.
/// let pts: Vec<DVec3> = (0..8).map(|i| DVec3::new((i & 1) as f64, (i >> 1 & 1) as f64, (i >> 2) as f64)).collect();
/// let dt = delaunay3(&pts, &Delaunay3Options::default()).unwrap();
/// assert!(dt.sanity_check().is_empty());
/// let volume: f64 = dt.finite_tets().map(|t| {
///     let [a, b, c, d] = dt.tets()[t].map(|i| pts[i as usize]);
///     (b - a).cross(c - a).dot(d - a) / 6.0
/// }).sum();
/// assert!((volume - 1.0).abs() < 1e-12);
/// assert_eq!(dt.hull().len(), 12);
/// ```
pub fn delaunay3(points: &[DVec3], opts: &Delaunay3Options) -> Result<Tetrahedralization, Delaunay3Error> {
    if points.len() >= INF as usize {
        return Err(Delaunay3Error::TooManyPoints(points.len()));
    }
    if let Some(index) = points.iter().position(|p| !p.is_finite()) {
        return Err(Delaunay3Error::NotFinite { index, point: points[index] });
    }
    let (kept, mut duplicates) = unique(points);
    let raw: Vec<P> = kept.par_iter().with_min_len(1 << 14).map(|&i| points[i as usize].to_array()).collect();
    let (order, rounds) = sort::brio(&raw, opts.seed);
    let pts: Vec<P> = order.par_iter().with_min_len(1 << 14).map(|&i| raw[i as usize]).collect();
    let ids: Vec<u32> = order.par_iter().with_min_len(1 << 14).map(|&i| kept[i as usize]).collect();
    let g = Geometry { pts: &pts, ids: &ids };
    let quad = first_quad(&pts, points)?;
    let threads = if opts.threads == 0 { rayon::current_num_threads() } else { opts.threads };
    let global = |dups: Vec<(u32, u32)>| {
        dups.into_iter().map(|(p, w)| Duplicate { point: ids[p as usize], vertex: ids[w as usize] })
    };
    // Exact repeats were removed first; the walk's own check is a safety net.
    let parallel = threads > 1 && points.len() >= Delaunay3Options::DEFAULT_PARALLEL_MIN_POINTS;
    if parallel
        && threads == 2
        && let Some((merged, placed, dups)) = split::build(&g, &rounds, split::MAX_BORDER)
    {
        duplicates.extend(global(dups));
        return Ok(emit(points, &ids, &merged, placed, duplicates));
    }
    Ok(if parallel {
        let (store, dups) = parallel::build(&g, quad, threads, &rounds);
        duplicates.extend(global(dups));
        finish(points, &ids, &store, duplicates)
    } else {
        let (store, dups) = build_serial(&g, quad);
        duplicates.extend(global(dups));
        finish(points, &ids, store.tets.as_slice(), duplicates)
    })
}

/// The tetrahedralization of `points` rebuilt from its finite tetrahedra (input
/// indices, positively oriented, any order: the merge of a run in k-d regions). The
/// hull tetrahedra are the finite ones' faces without a twin; the order is the one
/// [`delaunay3`] gives with the same `seed`, so every array is the same as if the whole
/// cloud had been tetrahedralized in one piece.
///
/// # Errors
/// As [`delaunay3`], and [`Delaunay3Error::NotATetrahedralization`] when a corner is
/// out of range or a face is shared by more than two tetrahedra.
pub fn from_tets(
    points: &[DVec3],
    finite: &[[u32; 4]],
    seed: u64,
) -> Result<Tetrahedralization, Delaunay3Error> {
    if points.len() >= INF as usize {
        return Err(Delaunay3Error::TooManyPoints(points.len()));
    }
    if let Some(index) = points.iter().position(|p| !p.is_finite()) {
        return Err(Delaunay3Error::NotFinite { index, point: points[index] });
    }
    let (kept, duplicates) = unique(points);
    let raw: Vec<P> = kept.par_iter().with_min_len(1 << 14).map(|&i| points[i as usize].to_array()).collect();
    let (order, _) = sort::brio(&raw, seed);
    let ids: Vec<u32> = order.par_iter().with_min_len(1 << 14).map(|&i| kept[i as usize]).collect();
    let mut internal = vec![NONE; points.len()];
    for (k, &g) in ids.iter().enumerate() {
        internal[g as usize] = k as u32;
    }
    let bad = |why: String| Delaunay3Error::NotATetrahedralization(why);
    let mut slots: Vec<[u32; 8]> = Vec::with_capacity(finite.len() + finite.len() / 4 + 16);
    for t in finite {
        let mut r = [NONE; 8];
        for k in 0..4 {
            let g = t[k] as usize;
            let i = internal.get(g).copied().unwrap_or(NONE);
            if i == NONE {
                return Err(bad(format!(
                    "tetrahedron {t:?} names point {g}, which is past the cloud or a repeat"
                )));
            }
            r[k] = i;
        }
        slots.push(r);
    }
    // Twins among the finite tetrahedra; a face without one is a hull facet.
    link(&mut slots, ids.len())?;
    let hull: Vec<[u32; 8]> = slots
        .iter()
        .flat_map(|r| (0..4).filter(move |&f| r[4 + f] == NONE).map(move |f| (r, f)))
        .map(|(r, f)| {
            // The infinite corner in the face's opposite place, two others swapped:
            // a point far outside the facet in its place is then positive.
            let mut v = [r[0], r[1], r[2], r[3]];
            v[f] = INF;
            v.swap((f + 1) % 4, (f + 2) % 4);
            [v[0], v[1], v[2], v[3], NONE, NONE, NONE, NONE]
        })
        .collect();
    for r in &mut slots {
        for k in 4..8 {
            r[k] = NONE;
        }
    }
    slots.extend(hull);
    link(&mut slots, ids.len())?;
    if let Some(r) = slots.iter().find(|r| r[4..].contains(&NONE)) {
        return Err(bad(format!("a face of tetrahedron {:?} has no twin after closing the hull", &r[..4])));
    }
    Ok(finish(points, &ids, slots.as_slice(), duplicates))
}

/// Fill every slot's neighbours (`r[4 + f]`, across the face opposite corner `f`) by
/// matching faces through their lowest corner's tetrahedra; faces without a twin keep
/// `NONE`. `n`: vertices.
fn link(slots: &mut [[u32; 8]], n: usize) -> Result<(), Delaunay3Error> {
    let mut start = vec![0u32; n + 1];
    for r in slots.iter() {
        for &x in &r[..4] {
            if x != INF {
                start[x as usize + 1] += 1;
            }
        }
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut star = vec![0u32; start[n] as usize];
    for (t, r) in slots.iter().enumerate() {
        for &x in &r[..4] {
            if x != INF {
                star[fill[x as usize] as usize] = t as u32;
                fill[x as usize] += 1;
            }
        }
    }
    let found: Vec<Result<[u32; 4], String>> = slots
        .par_iter()
        .enumerate()
        .with_min_len(4096)
        .map(|(t, r)| {
            let mut nb = [NONE; 4];
            for (f, slot) in nb.iter_mut().enumerate() {
                let face = FACES[f].map(|k| r[k]);
                let low = face.iter().copied().filter(|&x| x != INF).min().unwrap_or(INF);
                if low == INF {
                    continue;
                }
                let around = &star[start[low as usize] as usize..start[low as usize + 1] as usize];
                for &o in around {
                    if o as usize == t {
                        continue;
                    }
                    let v = &slots[o as usize][..4];
                    if face.iter().all(|x| v.contains(x)) {
                        if *slot != NONE {
                            return Err(format!("face {face:?} is shared by more than two tetrahedra"));
                        }
                        *slot = o;
                    }
                }
            }
            Ok(nb)
        })
        .collect();
    for (r, nb) in slots.iter_mut().zip(found) {
        let nb = nb.map_err(Delaunay3Error::NotATetrahedralization)?;
        r[4..].copy_from_slice(&nb);
    }
    Ok(())
}

/// The first occurrence of every point (ascending input indices) and the repeats.
/// Points are equal when their coordinates are (`-0.0 == 0.0`).
///
/// In parallel: an open-addressing table of input indices where each point lands in
/// the slot of its coordinates and leaves there the smallest index seen (compare and
/// swap); then each point is its slot's first occurrence or a repeat of it. The same
/// result on any number of threads.
fn unique(points: &[DVec3]) -> (Vec<u32>, Vec<Duplicate>) {
    const CHUNK: usize = 1 << 14;
    let bits = |p: &DVec3| p.to_array().map(|x| if x == 0.0 { 0u64 } else { x.to_bits() });
    let cap = (points.len() * 2).next_power_of_two().max(16);
    let mask = cap - 1;
    let table: Vec<AtomicU32> =
        (0..cap).into_par_iter().with_min_len(CHUNK).map(|_| AtomicU32::new(NONE)).collect();
    let home: Vec<u32> = points
        .par_iter()
        .enumerate()
        .with_min_len(CHUNK)
        .map(|(i, p)| {
            let i = i as u32;
            let b = bits(p);
            let mut h = (b[0].wrapping_mul(0x9E37_79B9_7F4A_7C15)
                ^ b[1].wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
                ^ b[2].wrapping_mul(0x1656_67B1_9E37_79F9)) as usize;
            h = (h ^ (h >> 29)) & mask;
            loop {
                let slot = &table[h];
                let e = slot.load(Ordering::Relaxed);
                if e == NONE {
                    if slot.compare_exchange(NONE, i, Ordering::Relaxed, Ordering::Relaxed).is_ok() {
                        return h as u32;
                    }
                    // Taken meanwhile: look at it again.
                    continue;
                }
                if bits(&points[e as usize]) == b {
                    // The same point: keep the smaller index (slots only ever fall).
                    let mut e = e;
                    while i < e {
                        match slot.compare_exchange(e, i, Ordering::Relaxed, Ordering::Relaxed) {
                            Ok(_) => break,
                            Err(now) => e = now,
                        }
                    }
                    return h as u32;
                }
                h = (h + 1) & mask;
            }
        })
        .collect();
    let first = |i: usize| table[home[i] as usize].load(Ordering::Relaxed);
    let kept = (0..points.len() as u32)
        .into_par_iter()
        .with_min_len(CHUNK)
        .filter(|&i| first(i as usize) == i)
        .collect();
    let duplicates = (0..points.len())
        .into_par_iter()
        .with_min_len(CHUNK)
        .filter_map(|i| {
            let vertex = first(i);
            (vertex != i as u32).then_some(Duplicate { point: i as u32, vertex })
        })
        .collect();
    (kept, duplicates)
}

/// Four points in general position, by internal index, or why there are none.
/// `pts` are distinct.
fn first_quad(pts: &[P], input: &[DVec3]) -> Result<[u32; 4], Delaunay3Error> {
    quad_in(pts, pts.len(), |i| i as u32).map_err(|flat| match flat {
        Flat::Few => Delaunay3Error::TooFewPoints { distinct: pts.len() },
        Flat::Line => Delaunay3Error::Collinear { points: input.len() },
        Flat::Plane([a, b, c]) => {
            let [pa, pb, pc] = [a, b, c].map(|v| DVec3::from_array(pts[v as usize]));
            let normal = (pb - pa).cross(pc - pa).normalize_or_zero();
            Delaunay3Error::Coplanar { points: input.len(), normal }
        }
    })
}

/// Why [`quad_in`] found no four points in general position: fewer than four, all on
/// a line, all in the plane of these three.
enum Flat {
    Few,
    Line,
    Plane([u32; 3]),
}

/// Four of the points `at(0)`, .., `at(len - 1)` in general position: the first two,
/// the first after them off their line and the first after them off their plane.
fn quad_in(pts: &[P], len: usize, at: impl Fn(usize) -> u32) -> Result<[u32; 4], Flat> {
    if len < 4 {
        return Err(Flat::Few);
    }
    let p = |v: u32| &pts[v as usize];
    let (a, b) = (at(0), at(1));
    let c = (2..len).map(&at).find(|&c| !predicates::collinear(p(a), p(b), p(c))).ok_or(Flat::Line)?;
    let d = (2..len)
        .map(&at)
        .find(|&d| predicates::orient(p(a), p(b), p(c), p(d)) != 0)
        .ok_or(Flat::Plane([a, b, c]))?;
    Ok([a, b, c, d])
}

/// Insert every point but the first four, in order, on one thread.
fn build_serial(g: &Geometry, quad: [u32; 4]) -> (VecStore, Vec<(u32, u32)>) {
    let n = g.pts.len();
    let mut store = VecStore::default();
    store.tets.reserve(n * 7 + 16);
    let hint = insert::first_tet(&mut store, g, quad);
    let mut s = Scratch::new(0x2545_F491_4F6C_DD1D);
    let (mut dups, mut refused) = (Vec::new(), Vec::new());
    let rest: Vec<u32> = (0..n as u32).filter(|v| !quad.contains(v)).collect();
    insert::insert_all(&mut store, &mut s, g, &rest, hint, &mut dups, &mut refused);
    // The serial store never locks and always has room.
    debug_assert!(refused.is_empty(), "serial insertion refused");
    (store, dups)
}

/// The records of a built store, read by [`finish`]: plain ones or the parallel
/// build's shared ones (read where they are, not copied out first).
trait Records: Sync {
    /// Slots, free ones included.
    fn count(&self) -> usize;
    /// Corners then neighbours of slot `t`.
    fn record(&self, t: usize) -> [u32; 8];
}

impl Records for [[u32; 8]] {
    fn count(&self) -> usize {
        self.len()
    }
    #[inline]
    fn record(&self, t: usize) -> [u32; 8] {
        self[t]
    }
}

/// Even permutations taking position `m` to the front (index `m`).
const FRONT: [[u8; 4]; 4] = [[0, 1, 2, 3], [1, 0, 3, 2], [2, 3, 0, 1], [3, 2, 1, 0]];

/// Canonical rotation of a tetrahedron's corners `g` (global indices, the infinite
/// vertex largest): the even permutation that starts with the smallest index and then
/// the smallest of the rest. Returns, for each new position, the old one.
#[inline]
fn canonical(g: [u32; 4]) -> [u8; 4] {
    let m01 = if g[1] < g[0] { 1 } else { 0 };
    let m23 = if g[3] < g[2] { 3 } else { 2 };
    let m = if g[m23] < g[m01] { m23 } else { m01 };
    let f = FRONT[m];
    // Rotate the last three (a 3-cycle is even) to put their smallest second.
    let (a, b, c) = (g[f[1] as usize], g[f[2] as usize], g[f[3] as usize]);
    let r = if a < b {
        if a < c { 0 } else { 2 }
    } else if b < c {
        1
    } else {
        2
    };
    const ROT: [[usize; 3]; 3] = [[1, 2, 3], [2, 3, 1], [3, 1, 2]];
    let q = ROT[r];
    [f[0], f[q[0]], f[q[1]], f[q[2]]]
}

/// Sort key of a stored tetrahedron: its internal corners in descending order, the
/// infinite vertex (if any) last, packed so the numeric order is the lexicographic
/// one; `u128::MAX` for a free slot.
#[inline]
fn sort_key(r: &[u32; 8]) -> u128 {
    if insert::is_free(r) {
        return u128::MAX;
    }
    // The infinite vertex wraps to 0 and sorts last, then back.
    let mut k = [r[0].wrapping_add(1), r[1].wrapping_add(1), r[2].wrapping_add(1), r[3].wrapping_add(1)];
    for (i, j) in [(0, 1), (2, 3), (0, 2), (1, 3), (1, 2)] {
        if k[i] < k[j] {
            k.swap(i, j);
        }
    }
    let k = k.map(|x| u128::from(x.wrapping_sub(1)));
    (k[0] << 96) | (k[1] << 64) | (k[2] << 32) | k[3]
}

/// Live tetrahedra to input indices, canonical order, neighbours renumbered.
///
/// Each tetrahedron's corners are rotated by input index (see [`canonical`]). The
/// tetrahedra are ordered by their corners' internal numbers (the insertion order,
/// which depends only on the points and the seed): a counting sort on the last
/// inserted corner (histograms and scatter per part of the slots, in parallel), then
/// a sort of each vertex's few tetrahedra by the other corners.
/// Linear time, mostly sequential memory (a tetrahedron's neighbours were made at
/// about the same time), and the keys are unique, so the order is the same for any
/// thread count and any build.
fn finish<R: Records + ?Sized>(
    points: &[DVec3],
    ids: &[u32],
    slots: &R,
    duplicates: Vec<Duplicate>,
) -> Tetrahedralization {
    let count = slots.count();
    // The slots in a few contiguous parts (more than the threads, so a thread held up
    // on a busy machine leaves less undone).
    let threads = rayon::current_num_threads();
    let parts = if threads > 1 && count >= 4 * FINISH_CHUNK { 2 * threads } else { 1 };
    let mut keys = vec![0u128; count];
    let hists = key_parts(ids.len(), &mut keys, parts, |t| sort_key(&slots.record(t)));
    emit(points, ids, slots, place(ids.len(), Keyed { keys, hists }), duplicates)
}

/// Parts of [`finish`]'s slots in parallel.
const FINISH_CHUNK: usize = 1 << 15;

/// The first pass of [`finish`], made beforehand: every slot's [`sort_key`] (`u128::MAX`
/// for one left out) and, per contiguous part of the slots, a histogram of last corners.
pub(crate) struct Keyed {
    keys: Vec<u128>,
    /// Each part's first slot, its end and its histogram (one count per vertex).
    hists: Vec<(usize, usize, Vec<u32>)>,
}

/// The keys of the slots (`key(t)` for slot `t`) and the histograms of their last
/// corners, in `parts` contiguous parts in parallel. `n`: vertices.
fn key_parts(
    n: usize,
    keys: &mut [u128],
    parts: usize,
    key: impl Fn(usize) -> u128 + Sync,
) -> Vec<(usize, usize, Vec<u32>)> {
    let per = keys.len().div_ceil(parts.max(1)).max(1);
    keys.par_chunks_mut(per)
        .enumerate()
        .map(|(c, kc)| {
            let first = c * per;
            (first, first + kc.len(), hist_of(n, kc, |i| key(first + i)))
        })
        .collect()
}

/// Fill `keys` (`key(i)` for the `i`-th) and count their last corners (`n` vertices).
fn hist_of(n: usize, keys: &mut [u128], key: impl Fn(usize) -> u128) -> Vec<u32> {
    let mut h = vec![0u32; n];
    for (i, k) in keys.iter_mut().enumerate() {
        *k = key(i);
        let last = (*k >> 96) as u32;
        if last != NONE {
            h[last as usize] += 1;
        }
    }
    h
}

/// The canonical order of the live slots: `order[i]` is the slot put at `i`,
/// `remap[t]` the place of slot `t`.
pub(crate) struct Placed {
    order: Vec<u32>,
    remap: Vec<AtomicU32>,
}

/// The middle of [`finish`]: the canonical order from the keys alone (so it may run
/// while the neighbours are still being written). `n`: vertices.
fn place(n: usize, keyed: Keyed) -> Placed {
    const CHUNK: usize = FINISH_CHUNK;
    const BLOCK: usize = 1 << 12;
    let last = |k: u128| (k >> 96) as u32;
    let Keyed { keys, mut hists } = keyed;
    let count = keys.len();
    // Vertex v's run starts at `start[v]`; in it, part c's tetrahedra after the
    // earlier parts' (each histogram becomes its part's next free place per vertex).
    let mut start = vec![0u32; n + 1];
    let mut acc = 0u32;
    for v in 0..n {
        for (.., h) in &mut hists {
            let c = h[v];
            h[v] = acc;
            acc += c;
        }
        start[v + 1] = acc;
    }
    let m = acc as usize;
    let placed: Vec<AtomicU32> =
        (0..m).into_par_iter().with_min_len(CHUNK).map(|_| AtomicU32::new(0)).collect();
    hists.par_iter_mut().for_each(|(first, end, fill)| {
        for (t, &k) in keys[*first..*end].iter().enumerate() {
            if last(k) != NONE {
                let f = &mut fill[last(k) as usize];
                placed[*f as usize].store((*first + t) as u32, Ordering::Relaxed);
                *f += 1;
            }
        }
    });
    drop(hists);
    // Sort within each last corner's run (a handful of tetrahedra) and number the
    // tetrahedra (`remap`: slot to place), blocks of vertices in parallel.
    let mut order = vec![0u32; m];
    let remap: Vec<AtomicU32> =
        (0..count).into_par_iter().with_min_len(CHUNK).map(|_| AtomicU32::new(NONE)).collect();
    let mut blocks: Vec<(usize, &mut [u32])> = Vec::with_capacity(n / BLOCK + 1);
    let mut rest: &mut [u32] = &mut order;
    for b in (0..n).step_by(BLOCK) {
        let e = (b + BLOCK).min(n);
        let (blk, tail) = rest.split_at_mut((start[e] - start[b]) as usize);
        blocks.push((b, blk));
        rest = tail;
    }
    blocks.par_iter_mut().for_each(|(b, blk)| {
        let base = start[*b];
        for (i, o) in blk.iter_mut().enumerate() {
            *o = placed[base as usize + i].load(Ordering::Relaxed);
        }
        for v in *b..(*b + BLOCK).min(n) {
            let run = &mut blk[(start[v] - base) as usize..(start[v + 1] - base) as usize];
            if run.len() > 1 {
                run.sort_unstable_by_key(|&t| keys[t as usize]);
            }
        }
        for (i, &t) in blk.iter().enumerate() {
            remap[t as usize].store(base + i as u32, Ordering::Relaxed);
        }
    });
    drop(blocks);
    drop(placed);
    Placed { order, remap }
}

/// The end of [`finish`]: every live slot's corners (canonical rotation, input indices)
/// and neighbours (places) at its place.
fn emit<R: Records + ?Sized>(
    points: &[DVec3],
    ids: &[u32],
    slots: &R,
    placed: Placed,
    mut duplicates: Vec<Duplicate>,
) -> Tetrahedralization {
    const CHUNK: usize = FINISH_CHUNK;
    let Placed { order, remap } = placed;
    debug_assert_eq!(remap.len(), slots.count(), "a place per slot");
    let m = order.len();
    let mut tets = vec![[0u32; 4]; m];
    let mut neighbours = vec![[0u32; 4]; m];
    let finite: usize = tets
        .par_chunks_mut(CHUNK)
        .zip(neighbours.par_chunks_mut(CHUNK))
        .zip(order.par_chunks(CHUNK))
        .map(|((tc, nc), oc)| {
            let mut finite = 0;
            for ((tv, nv), &t) in tc.iter_mut().zip(nc.iter_mut()).zip(oc) {
                let r = slots.record(t as usize);
                let gid = |x: u32| if x == INF { INF } else { ids[x as usize] };
                let g = [gid(r[0]), gid(r[1]), gid(r[2]), gid(r[3])];
                let p = canonical(g).map(usize::from);
                *tv = [g[p[0]], g[p[1]], g[p[2]], g[p[3]]];
                *nv = p.map(|k| remap[r[4 + k] as usize].load(Ordering::Relaxed));
                finite += usize::from(g[3] != INF && g[0] != INF && g[1] != INF && g[2] != INF);
            }
            finite
        })
        .sum();
    duplicates.sort_unstable_by_key(|d| d.point);
    let points = points.par_iter().with_min_len(CHUNK).copied().collect();
    Tetrahedralization { points, tets, neighbours, duplicates, finite }
}

#[cfg(test)]
mod tests;
