//! Hole filling (thesis 2.5.1, Liepa 2003, "Filling holes in meshes"): the border
//! loops found by [`super::border_loops`], each
//! 1. triangulated by the minimum-weight triangulation of the loop (dynamic programming
//!    over its vertices), the weight being the largest dihedral angle between
//!    neighbouring triangles (the mesh's own along the loop), then the area;
//! 2. refined: a triangle is split at its centroid while the centroid is farther from
//!    its corners than √2 times the edge lengths wanted there (the mean edge length
//!    round each loop vertex, interpolated), each split followed by edge swaps towards
//!    a Delaunay patch, so the new triangles match their neighbours' size;
//! 3. faired: the new vertices are moved so the patch's uniform bi-Laplacian vanishes
//!    (Gauss-Seidel, loop vertices fixed): the patch continues the surface's curvature.
//!
//! An open surface's outer rim is not a hole ([`super::is_rim`]); nor is a loop longer
//! than [`HoleOptions::max_edges`] (the triangulation takes the cube of its length).

use super::border::{BorderEdge, border_loops, is_rim};
use super::umbrella::Incidence;
use super::{Adjacency, Mesh};
use crate::geom::{DVec3, triangle_normal};
use serde::Serialize;
use std::collections::BTreeMap;

/// Which border loops are filled.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Fill {
    /// None.
    #[default]
    Off,
    /// Every loop but an open surface's outer rim.
    Openings,
    /// Every loop (a closed surface with holes).
    Every,
}

/// Options of [`fill_holes`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HoleOptions {
    /// Which loops are filled.
    pub fill: Fill,
    /// Loops of more edges are left open (reported).
    pub max_edges: usize,
}

impl HoleOptions {
    /// Default of [`HoleOptions::max_edges`]: a loop of 400 edges takes about 0.1 s.
    pub const DEFAULT_MAX_EDGES: usize = 400;
}

impl Default for HoleOptions {
    fn default() -> Self {
        HoleOptions { fill: Fill::Off, max_edges: Self::DEFAULT_MAX_EDGES }
    }
}

/// What [`fill_holes`] found and did.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct HoleReport {
    /// Border loops that are holes (not an open surface's outer rim).
    pub holes: usize,
    /// Outer rims of an open surface, left as they are.
    pub rims: usize,
    /// Holes filled.
    pub filled: usize,
    /// Holes left open because they have more than `max_edges` edges.
    pub too_long: usize,
    /// Holes that have no triangulation without repeating an edge of the mesh (or
    /// without zero-area triangles).
    pub unfillable: usize,
    /// Edges round the largest hole filled.
    pub largest: usize,
    /// Triangles added.
    pub triangles: usize,
    /// Vertices added (by refinement).
    pub vertices: usize,
    /// Area of the patches.
    pub area: f64,
}

/// The same "degenerate" as repair's cleaning: twice the area at most 1e-12 of the
/// longest edge squared.
fn degenerate(a: DVec3, b: DVec3, c: DVec3) -> bool {
    let n = triangle_normal(a, b, c).length();
    let longest = a.distance_squared(b).max(b.distance_squared(c)).max(c.distance_squared(a));
    n.partial_cmp(&(1e-12 * longest)) != Some(std::cmp::Ordering::Greater)
}

fn key(a: u32, b: u32) -> (u32, u32) {
    (a.min(b), a.max(b))
}

/// Fill the holes of `mesh` (its triangles consistently wound) as `opts` says.
pub fn fill_holes(mesh: &mut Mesh, opts: &HoleOptions) -> HoleReport {
    let mut report = HoleReport::default();
    let adj = Adjacency::new(mesh);
    if adj.border_edges == 0 {
        return report;
    }
    let loops = border_loops(mesh, &adj);
    // Undirected edges of the mesh, for the triangulation not to repeat one.
    let mut edges: Vec<(u32, u32)> =
        mesh.triangles.iter().flat_map(|t| (0..3).map(move |e| key(t[e], t[(e + 1) % 3]))).collect();
    edges.sort_unstable();
    edges.dedup();
    let mut added_edges: Vec<(u32, u32)> = Vec::new();
    let inc = Incidence::new(mesh);
    // Mean length of the edges round each vertex (each edge seen from both triangles).
    let spacing = |mesh: &Mesh, v: u32| -> f64 {
        let (mut sum, mut n) = (0.0, 0usize);
        for &t in inc.of(v as usize) {
            let tri = mesh.triangles[t as usize];
            for &w in &tri {
                if w != v {
                    sum += mesh.vertices[v as usize].distance(mesh.vertices[w as usize]);
                    n += 1;
                }
            }
        }
        if n > 0 { sum / n as f64 } else { 0.0 }
    };
    let original = mesh.triangles.len();
    for ring in loops {
        let open = opts.fill == Fill::Openings && is_rim(mesh, &ring);
        if open {
            report.rims += 1;
            continue;
        }
        report.holes += 1;
        if opts.fill == Fill::Off {
            continue;
        }
        if ring.len() > opts.max_edges {
            report.too_long += 1;
            continue;
        }
        let closed = ring.len() >= 3 && ring[ring.len() - 1].1 == ring[0].0;
        let exists = |a: u32, b: u32| {
            edges.binary_search(&key(a, b)).is_ok() || added_edges.binary_search(&key(a, b)).is_ok()
        };
        let Some(patch) = closed.then(|| triangulate(mesh, &ring, &exists)).flatten() else {
            report.unfillable += 1;
            continue;
        };
        let loop_vertices: Vec<u32> = ring.iter().map(|e| e.0).collect();
        let sigma: BTreeMap<u32, f64> = loop_vertices.iter().map(|&v| (v, spacing(mesh, v))).collect();
        let first_new = mesh.vertices.len() as u32;
        let patch = refine(mesh, patch, sigma, &exists);
        fair(mesh, &patch, first_new, &inc, original);
        report.filled += 1;
        report.largest = report.largest.max(ring.len());
        report.vertices += mesh.vertices.len() - first_new as usize;
        report.triangles += patch.len();
        report.area += patch
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| mesh.vertices[i as usize]);
                0.5 * triangle_normal(a, b, c).length()
            })
            .sum::<f64>();
        for t in &patch {
            for e in 0..3 {
                added_edges.push(key(t[e], t[(e + 1) % 3]));
            }
        }
        added_edges.sort_unstable();
        added_edges.dedup();
        mesh.triangles.extend(patch);
    }
    report
}

/// Dihedral weight of two unit normals: 1 - cos of the angle between them (0: flat).
fn bend(n1: DVec3, n2: DVec3) -> f64 {
    1.0 - n1.dot(n2)
}

/// Weight of a (partial) triangulation: the largest bend, then the area.
#[derive(Clone, Copy, Debug)]
struct Weight {
    bend: f64,
    area: f64,
}

impl Weight {
    const NONE: Weight = Weight { bend: f64::INFINITY, area: f64::INFINITY };

    fn better(self, other: Weight) -> bool {
        if (self.bend - other.bend).abs() > 1e-12 { self.bend < other.bend } else { self.area < other.area }
    }
}

/// Liepa's minimum-weight triangulation of the loop. Its vertices run against the
/// border edges, so every triangle (i, m, k), i < m < k, is wound like the mesh.
fn triangulate(mesh: &Mesh, ring: &[BorderEdge], exists: &dyn Fn(u32, u32) -> bool) -> Option<Vec<[u32; 3]>> {
    let n = ring.len();
    // u_j = v_{(n - j) % n}: u_j -> u_{j+1} is border edge n-1-j reversed.
    let u: Vec<u32> = (0..n).map(|j| ring[(n - j) % n].0).collect();
    let p: Vec<DVec3> = u.iter().map(|&v| mesh.vertices[v as usize]).collect();
    // The mesh's face across fill edge (u_j, u_{j+1}) (j = n-1: the closing edge).
    let outer: Vec<DVec3> = (0..n).map(|j| mesh.normal(ring[n - 1 - j].2 as usize)).collect();
    let unit = |i: usize, m: usize, k: usize| triangle_normal(p[i], p[m], p[k]).normalize_or_zero();
    // A diagonal (not a loop edge) must be new, between two distinct vertices.
    let diagonal_ok = |a: usize, b: usize| u[a] != u[b] && !exists(u[a], u[b]);
    let idx = |i: usize, k: usize| i * n + k;
    let mut w = vec![Weight::NONE; n * n];
    let mut choice = vec![u32::MAX; n * n];
    for i in 0..n - 1 {
        w[idx(i, i + 1)] = Weight { bend: 0.0, area: 0.0 };
    }
    for len in 2..n {
        for i in 0..n - len {
            let k = i + len;
            let top = i == 0 && k == n - 1;
            if !top && !diagonal_ok(i, k) {
                continue;
            }
            let mut best = Weight::NONE;
            let mut arg = u32::MAX;
            for m in i + 1..k {
                let (left, right) = (w[idx(i, m)], w[idx(m, k)]);
                if !left.bend.is_finite() || !right.bend.is_finite() {
                    continue;
                }
                if degenerate(p[i], p[m], p[k]) || u[i] == u[m] || u[m] == u[k] || u[i] == u[k] {
                    continue;
                }
                let nt = unit(i, m, k);
                let side = |a: usize, b: usize| {
                    if b == a + 1 { outer[a] } else { unit(a, choice[idx(a, b)] as usize, b) }
                };
                let mut b = left.bend.max(right.bend).max(bend(nt, side(i, m))).max(bend(nt, side(m, k)));
                if top {
                    b = b.max(bend(nt, outer[n - 1]));
                }
                let area = left.area + right.area + 0.5 * triangle_normal(p[i], p[m], p[k]).length();
                let cand = Weight { bend: b, area };
                if cand.better(best) {
                    best = cand;
                    arg = m as u32;
                }
            }
            w[idx(i, k)] = best;
            choice[idx(i, k)] = arg;
        }
    }
    if !w[idx(0, n - 1)].bend.is_finite() {
        return None;
    }
    let mut out = Vec::with_capacity(n - 2);
    let mut stack = vec![(0usize, n - 1)];
    while let Some((i, k)) = stack.pop() {
        if k < i + 2 {
            continue;
        }
        let m = choice[idx(i, k)] as usize;
        out.push([u[i], u[m], u[k]]);
        stack.push((m, k));
        stack.push((i, m));
    }
    Some(out)
}

/// Liepa's refinement with √2 as the density factor: split triangles at their centroid
/// where it lies too far from the corners for the spacing wanted, swap edges towards
/// Delaunay after each round. New vertices are appended to `mesh.vertices`.
fn refine(
    mesh: &mut Mesh,
    mut patch: Vec<[u32; 3]>,
    mut sigma: BTreeMap<u32, f64>,
    exists: &dyn Fn(u32, u32) -> bool,
) -> Vec<[u32; 3]> {
    const ALPHA: f64 = std::f64::consts::SQRT_2;
    // Bounded: each round at least triples the triangles it splits; stop well short of
    // a runaway on a degenerate spacing.
    let limit = 64 * patch.len() + 1024;
    relax(mesh, &mut patch, exists);
    loop {
        let mut split = false;
        let mut next = Vec::with_capacity(patch.len());
        for &t in &patch {
            let c = t.iter().map(|&v| mesh.vertices[v as usize]).sum::<DVec3>() / 3.0;
            let s = t.iter().map(|v| sigma[v]).sum::<f64>() / 3.0;
            let far = t.iter().all(|v| {
                let d = ALPHA * c.distance(mesh.vertices[*v as usize]);
                d > s && d > sigma[v]
            });
            if far && patch.len() + next.len() < limit {
                let id = mesh.vertices.len() as u32;
                mesh.vertices.push(c);
                sigma.insert(id, s);
                let [a, b, cc] = t;
                next.extend([[a, b, id], [b, cc, id], [cc, a, id]]);
                split = true;
            } else {
                next.push(t);
            }
        }
        patch = next;
        if !split {
            break;
        }
        relax(mesh, &mut patch, exists);
    }
    patch
}

/// Swap inner edges of the patch whose opposite angles sum to more than π (towards a
/// Delaunay patch), never onto an edge that exists already nor into a zero-area
/// triangle.
fn relax(mesh: &Mesh, patch: &mut [[u32; 3]], exists: &dyn Fn(u32, u32) -> bool) {
    let angle = |at: u32, a: u32, b: u32| {
        let p = mesh.vertices[at as usize];
        (mesh.vertices[a as usize] - p).angle_between(mesh.vertices[b as usize] - p)
    };
    for _ in 0..4 * patch.len() + 16 {
        // Directed half-edge -> (triangle, corner opposite).
        let mut half: BTreeMap<(u32, u32), (usize, u32)> = BTreeMap::new();
        for (i, t) in patch.iter().enumerate() {
            for e in 0..3 {
                half.insert((t[e], t[(e + 1) % 3]), (i, t[(e + 2) % 3]));
            }
        }
        let mut swapped = false;
        for (&(a, b), &(t1, c)) in &half {
            if a > b {
                continue;
            }
            let Some(&(t2, d)) = half.get(&(b, a)) else { continue };
            if c == d || exists(c, d) || half.contains_key(&(c, d)) || half.contains_key(&(d, c)) {
                continue;
            }
            if angle(c, a, b) + angle(d, b, a) <= std::f64::consts::PI + 1e-12 {
                continue;
            }
            let [pa, pb, pc, pd] = [a, b, c, d].map(|v| mesh.vertices[v as usize]);
            if degenerate(pa, pb, pd) || degenerate(pc, pd, pb) {
                continue;
            }
            // a -> b -> c and b -> a -> d become c -> a -> d and d -> b -> c.
            let (n_old, n1, n2) =
                (triangle_normal(pa, pb, pc), triangle_normal(pc, pa, pd), triangle_normal(pd, pb, pc));
            if n1.dot(n_old) <= 0.0 || n2.dot(n_old) <= 0.0 {
                continue;
            }
            patch[t1] = [c, a, d];
            patch[t2] = [d, b, c];
            swapped = true;
            break;
        }
        if !swapped {
            break;
        }
    }
}

/// Move the new vertices (ids from `first_new`) so the uniform bi-Laplacian vanishes
/// over them, the others fixed.
fn fair(mesh: &mut Mesh, patch: &[[u32; 3]], first_new: u32, inc: &Incidence, original: usize) {
    if mesh.vertices.len() as u32 == first_new {
        return;
    }
    // Neighbours of the patch's vertices: from the patch, and for loop vertices also
    // from the mesh's original triangles.
    let mut nb: BTreeMap<u32, Vec<u32>> = BTreeMap::new();
    let mut link = |a: u32, b: u32| {
        nb.entry(a).or_default().push(b);
        nb.entry(b).or_default().push(a);
    };
    for t in patch {
        for e in 0..3 {
            link(t[e], t[(e + 1) % 3]);
        }
    }
    let loop_vertices: Vec<u32> = nb.keys().copied().filter(|&v| v < first_new).collect();
    for v in loop_vertices {
        let mut extra = Vec::new();
        for &t in inc.of(v as usize) {
            if (t as usize) < original {
                extra.extend(mesh.triangles[t as usize].iter().copied().filter(|&w| w != v));
            }
        }
        nb.entry(v).or_default().extend(extra);
    }
    for list in nb.values_mut() {
        list.sort_unstable();
        list.dedup();
    }
    let laplace = |mesh: &Mesh, v: u32| -> DVec3 {
        match nb.get(&v) {
            Some(l) if !l.is_empty() => {
                l.iter().map(|&w| mesh.vertices[w as usize]).sum::<DVec3>() / l.len() as f64
                    - mesh.vertices[v as usize]
            }
            _ => DVec3::ZERO,
        }
    };
    let scale = patch
        .iter()
        .map(|t| mesh.vertices[t[0] as usize].distance(mesh.vertices[t[1] as usize]))
        .fold(0.0, f64::max);
    for _ in 0..500 {
        let mut moved = 0.0f64;
        for v in first_new..mesh.vertices.len() as u32 {
            let Some(l) = nb.get(&v) else { continue };
            if l.is_empty() {
                continue;
            }
            let deg = l.len() as f64;
            let mut l2 = -laplace(mesh, v);
            let mut coef = 1.0;
            for &w in l {
                l2 += laplace(mesh, w) / deg;
                coef += 1.0 / (deg * nb.get(&w).map_or(1, Vec::len).max(1) as f64);
            }
            let step = l2 / coef;
            mesh.vertices[v as usize] -= step;
            moved = moved.max(step.length());
        }
        if moved <= 1e-12 * scale {
            break;
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::mesh::orient;

    /// An icosphere of radius 1 (outward), `levels` times subdivided.
    pub(crate) fn icosphere(levels: u32) -> Mesh {
        let t = (1.0 + 5f64.sqrt()) / 2.0;
        let mut v: Vec<DVec3> = [
            [-1.0, t, 0.0],
            [1.0, t, 0.0],
            [-1.0, -t, 0.0],
            [1.0, -t, 0.0],
            [0.0, -1.0, t],
            [0.0, 1.0, t],
            [0.0, -1.0, -t],
            [0.0, 1.0, -t],
            [t, 0.0, -1.0],
            [t, 0.0, 1.0],
            [-t, 0.0, -1.0],
            [-t, 0.0, 1.0],
        ]
        .iter()
        .map(|p| DVec3::from_array(*p).normalize())
        .collect();
        let mut f: Vec<[u32; 3]> = vec![
            [0, 11, 5],
            [0, 5, 1],
            [0, 1, 7],
            [0, 7, 10],
            [0, 10, 11],
            [1, 5, 9],
            [5, 11, 4],
            [11, 10, 2],
            [10, 7, 6],
            [7, 1, 8],
            [3, 9, 4],
            [3, 4, 2],
            [3, 2, 6],
            [3, 6, 8],
            [3, 8, 9],
            [4, 9, 5],
            [2, 4, 11],
            [6, 2, 10],
            [8, 6, 7],
            [9, 8, 1],
        ];
        for _ in 0..levels {
            let mut mid: BTreeMap<(u32, u32), u32> = BTreeMap::new();
            let mut next = Vec::new();
            for t in &f {
                let mut m = [0u32; 3];
                for e in 0..3 {
                    let k = key(t[e], t[(e + 1) % 3]);
                    m[e] = *mid.entry(k).or_insert_with(|| {
                        v.push(((v[k.0 as usize] + v[k.1 as usize]) * 0.5).normalize());
                        v.len() as u32 - 1
                    });
                }
                next.extend([[t[0], m[0], m[2]], [t[1], m[1], m[0]], [t[2], m[2], m[1]], m]);
            }
            f = next;
        }
        Mesh::new(v, f)
    }

    /// Remove the triangles with a corner within `r` of `p`.
    fn punch(m: &mut Mesh, p: DVec3, r: f64) -> usize {
        let before = m.triangles.len();
        let v = m.vertices.clone();
        m.triangles.retain(|t| t.iter().all(|&i| v[i as usize].distance(p) > r));
        before - m.triangles.len()
    }

    #[test]
    fn a_punched_sphere_is_closed_again_near_its_volume() {
        let whole = icosphere(3);
        let (v0, a0) = (whole.signed_volume(), whole.area());
        let mut m = whole.clone();
        let removed = punch(&mut m, DVec3::Z, 0.35) + punch(&mut m, DVec3::new(1.0, 0.0, 0.0), 0.25);
        assert!(removed > 20, "{removed}");
        let r = fill_holes(&mut m, &HoleOptions { fill: Fill::Every, ..HoleOptions::default() });
        assert_eq!((r.holes, r.filled, r.rims, r.unfillable), (2, 2, 0, 0), "{r:?}");
        let adj = Adjacency::new(&m);
        assert_eq!((adj.border_edges, adj.non_manifold_edges), (0, 0));
        assert!(m.sanity_check().is_empty());
        // Consistent winding: orienting flips nothing.
        assert_eq!(orient(&mut m.clone(), &adj).flipped, 0);
        let (v1, a1) = (m.signed_volume(), m.area());
        // The faired patches follow the curvature: within 0.5 % of the volume.
        assert!((v1 - v0).abs() < 5e-3 * v0, "{v1} vs {v0}");
        assert!((a1 - a0).abs() < 5e-3 * a0, "{a1} vs {a0}");
        assert!(r.vertices > 0, "refinement added no vertices: {r:?}");
        // Filling again changes nothing.
        let again = fill_holes(&mut m.clone(), &HoleOptions { fill: Fill::Every, ..HoleOptions::default() });
        assert_eq!((again.holes, again.triangles), (0, 0));
    }

    #[test]
    fn an_open_sheets_rim_stays_and_its_holes_are_filled() {
        // A 6 x 6 grid facing up with one inner vertex's fan removed.
        let n = 6u32;
        let mut v = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                v.push(DVec3::new(i as f64, j as f64, 0.1 * ((i * j) % 3) as f64));
            }
        }
        let mut t = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let k = j * (n + 1) + i;
                t.push([k, k + 1, k + n + 2]);
                t.push([k, k + n + 2, k + n + 1]);
            }
        }
        let mut m = Mesh::new(v, t);
        let full = m.triangles.len();
        let centre = 3 * (n + 1) + 3;
        m.triangles.retain(|t| !t.contains(&centre));
        let removed = full - m.triangles.len();
        let r = fill_holes(&mut m, &HoleOptions { fill: Fill::Openings, ..HoleOptions::default() });
        assert_eq!((r.rims, r.holes, r.filled), (1, 1, 1), "{r:?}");
        // A hexagon of 6 edges needs 4 triangles; it is small enough for no refinement.
        assert_eq!((r.triangles, r.vertices, r.largest), (4, 0, 6));
        assert_eq!(m.triangles.len(), full - removed + 4);
        let adj = Adjacency::new(&m);
        assert_eq!(adj.border_edges, 4 * n as usize);
        // Off: every loop counted (no rule tells the rim without knowing the surface is
        // open), none filled.
        let mut m2 = m.clone();
        m2.triangles.truncate(full - removed);
        let r = fill_holes(&mut m2, &HoleOptions::default());
        assert_eq!((r.holes, r.filled, r.rims), (2, 0, 0));
    }
}
