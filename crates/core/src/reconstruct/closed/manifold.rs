//! From labels to a closed 2-manifold: drop stray islands and bubbles, then make
//! every vertex's umbrella a single disk by relabelling tetrahedra around the vertices
//! where it is not (Tight Cocone's idea: the surface is the boundary of a set of
//! tetrahedra, so it is closed by construction; only its manifoldness needs care).

use super::label::Side;
use crate::reconstruct::delaunay3::Tetrahedralization;
use std::collections::VecDeque;

const INF: u32 = Tetrahedralization::INFINITE;

/// Volume of finite tetrahedron `t`.
pub fn tet_volume(dt: &Tetrahedralization, t: usize) -> f64 {
    let p = dt.points();
    let [a, b, c, d] = dt.tets()[t].map(|i| p[i as usize]);
    (b - a).cross(c - a).dot(d - a) / 6.0
}

/// Face-connected components of the tetrahedra with `side`; returns a component id
/// per tetrahedron (`u32::MAX` for the others) and the count.
fn components(dt: &Tetrahedralization, side: &[Side], want: Side) -> (Vec<u32>, usize) {
    let n = side.len();
    let mut comp = vec![u32::MAX; n];
    let mut count = 0u32;
    let mut stack = Vec::new();
    for seed in 0..n {
        if side[seed] != want || comp[seed] != u32::MAX {
            continue;
        }
        comp[seed] = count;
        stack.push(seed);
        while let Some(t) = stack.pop() {
            for &nb in &dt.neighbours()[t] {
                let nb = nb as usize;
                if side[nb] == want && comp[nb] == u32::MAX {
                    comp[nb] = count;
                    stack.push(nb);
                }
            }
        }
        count += 1;
    }
    (comp, count as usize)
}

/// What [`clean`] removed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Cleaned {
    /// Inside components dropped for their small volume.
    pub islands: usize,
    /// Enclosed outside components filled for their small volume.
    pub bubbles: usize,
}

/// Drop inside components smaller than `fraction` of the largest, fill enclosed
/// outside components smaller than `fraction` of the inside volume.
pub fn clean(dt: &Tetrahedralization, side: &mut [Side], fraction: f64) -> Cleaned {
    let mut out = Cleaned::default();
    let (comp, count) = components(dt, side, Side::In);
    let mut vol = vec![0.0f64; count];
    for t in 0..side.len() {
        if comp[t] != u32::MAX {
            vol[comp[t] as usize] += tet_volume(dt, t);
        }
    }
    let largest = vol.iter().copied().fold(0.0, f64::max);
    let total: f64 = vol.iter().sum();
    for t in 0..side.len() {
        if comp[t] != u32::MAX && vol[comp[t] as usize] < fraction * largest {
            side[t] = Side::Out;
        }
    }
    out.islands = vol.iter().filter(|&&v| v < fraction * largest).count();
    let (comp, count) = components(dt, side, Side::Out);
    let mut vol = vec![0.0f64; count];
    let mut open = vec![false; count];
    for t in 0..side.len() {
        if comp[t] != u32::MAX {
            if dt.is_finite(t) {
                vol[comp[t] as usize] += tet_volume(dt, t);
            } else {
                open[comp[t] as usize] = true;
            }
        }
    }
    let fill: Vec<bool> = (0..count).map(|c| !open[c] && vol[c] < fraction * total).collect();
    for t in 0..side.len() {
        if comp[t] != u32::MAX && fill[comp[t] as usize] {
            side[t] = Side::In;
        }
    }
    out.bubbles = fill.iter().filter(|&&f| f).count();
    out
}

/// The boundary faces around vertex `v` as link edges (the two other corners), for
/// the inside tetrahedra of `star` that face an outside one.
fn link_edges(dt: &Tetrahedralization, side: &[Side], star: &[u32], v: u32, edges: &mut Vec<(u32, u32)>) {
    edges.clear();
    for &t in star {
        let t = t as usize;
        if side[t] != Side::In {
            continue;
        }
        let tv = dt.tets()[t];
        for f in 0..4 {
            if tv[f] == v {
                continue;
            }
            let nb = dt.neighbours()[t][f] as usize;
            if side[nb] == Side::In {
                continue;
            }
            let face = dt.face(t, f);
            let k = face.iter().position(|&x| x == v).unwrap_or(0);
            edges.push((face[(k + 1) % 3], face[(k + 2) % 3]));
        }
    }
}

/// Whether the boundary around `v` is one disk (or `v` is not on it): the link
/// edges form a single simple cycle.
fn regular(edges: &[(u32, u32)]) -> bool {
    if edges.is_empty() {
        return true;
    }
    // Oriented faces give a directed cycle: every corner once as a start, once as an end.
    let mut starts: Vec<u32> = edges.iter().map(|e| e.0).collect();
    let mut ends: Vec<u32> = edges.iter().map(|e| e.1).collect();
    starts.sort_unstable();
    ends.sort_unstable();
    if starts.windows(2).any(|w| w[0] == w[1]) || starts != ends {
        return false;
    }
    // Follow it from the first edge.
    let (first, mut at) = edges[0];
    let mut steps = 1;
    while at != first {
        let Some(e) = edges.iter().find(|e| e.0 == at) else { return false };
        at = e.1;
        steps += 1;
        if steps > edges.len() {
            return false;
        }
    }
    steps == edges.len()
}

/// What [`make_manifold`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Repaired {
    /// Vertices whose umbrella was not a disk.
    pub vertices: usize,
    /// Tetrahedra relabelled to make umbrellas disks.
    pub flipped: usize,
    /// Vertices taken off the surface altogether (their tetrahedra set outside).
    pub carved: usize,
}

/// Make every vertex regular. Around a bad vertex the inside tetrahedra of its star
/// (or the outside ones) fall into several pieces: relabel the smaller pieces
/// (whichever side needs fewer tetrahedra changed, keeping the most confident piece).
/// A tetrahedron relabelled twice stops being relabelled; a vertex still bad then
/// has its star set outside (carved), which only shrinks the solid, so this ends.
pub fn make_manifold(
    dt: &Tetrahedralization,
    star: &(Vec<u32>, Vec<u32>),
    side: &mut [Side],
    confidence: &[f32],
) -> Repaired {
    let (offsets, tets) = star;
    let nv = dt.points().len();
    let around = |v: usize| &tets[offsets[v] as usize..offsets[v + 1] as usize];
    let mut flips = vec![0u8; side.len()];
    let mut queued = vec![false; nv];
    let mut queue: VecDeque<u32> = VecDeque::new();
    let mut edges = Vec::new();
    let mut out = Repaired::default();
    for v in 0..nv {
        link_edges(dt, side, around(v), v as u32, &mut edges);
        if !regular(&edges) {
            queued[v] = true;
            queue.push_back(v as u32);
        }
    }
    out.vertices = queue.len();
    let mut budget = 50 * nv + 1000;
    let mut changed: Vec<usize> = Vec::new();
    while let Some(v) = queue.pop_front() {
        let v = v as usize;
        queued[v] = false;
        let star_v = around(v);
        link_edges(dt, side, star_v, v as u32, &mut edges);
        if regular(&edges) {
            continue;
        }
        budget = budget.saturating_sub(1);
        changed.clear();
        let plan = if budget > 0 { plan_fix(dt, side, confidence, star_v, v as u32) } else { None };
        match plan {
            Some((to, list)) if list.iter().all(|&t| flips[t] < 2) => {
                for t in list {
                    side[t] = to;
                    flips[t] += 1;
                    changed.push(t);
                }
                out.flipped += changed.len();
            }
            _ => {
                for &t in star_v {
                    let t = t as usize;
                    if side[t] == Side::In {
                        side[t] = Side::Out;
                        changed.push(t);
                    }
                }
                out.carved += 1;
            }
        }
        for &t in &changed {
            for &w in &dt.tets()[t] {
                if w != INF && !queued[w as usize] {
                    queued[w as usize] = true;
                    queue.push_back(w);
                }
            }
        }
    }
    out
}

/// The relabelling that makes `v`'s umbrella one disk with the fewest tetrahedra
/// changed: `(new side, tetrahedra)`, or `None` when no piece can be changed.
fn plan_fix(
    dt: &Tetrahedralization,
    side: &[Side],
    confidence: &[f32],
    star: &[u32],
    v: u32,
) -> Option<(Side, Vec<usize>)> {
    // Pieces of each side within the star, joined across faces through v.
    let local = |t: u32| star.binary_search(&t).ok();
    let mut piece = vec![usize::MAX; star.len()];
    let mut pieces: Vec<(Side, Vec<usize>, f32, bool)> = Vec::new();
    for i in 0..star.len() {
        if piece[i] != usize::MAX {
            continue;
        }
        let s = side[star[i] as usize];
        let id = pieces.len();
        let mut members = Vec::new();
        let (mut conf, mut infinite) = (0f32, false);
        let mut stack = vec![i];
        piece[i] = id;
        while let Some(j) = stack.pop() {
            let t = star[j] as usize;
            members.push(t);
            conf += confidence[t];
            infinite |= !dt.is_finite(t);
            let tv = dt.tets()[t];
            for f in 0..4 {
                if tv[f] == v {
                    continue;
                }
                let nb = dt.neighbours()[t][f];
                if let Some(k) = local(nb).filter(|&k| piece[k] == usize::MAX && side[nb as usize] == s) {
                    piece[k] = id;
                    stack.push(k);
                }
            }
        }
        pieces.push((s, members, conf, infinite));
    }
    let mut best: Option<(Side, Vec<usize>)> = None;
    for (from, to) in [(Side::In, Side::Out), (Side::Out, Side::In)] {
        let mine: Vec<&(Side, Vec<usize>, f32, bool)> = pieces.iter().filter(|p| p.0 == from).collect();
        if mine.len() < 2 {
            continue;
        }
        // Keep the piece with the infinite tetrahedra (outside), else the most confident.
        let keep = mine
            .iter()
            .enumerate()
            .max_by(|a, b| (a.1.3, a.1.2).partial_cmp(&(b.1.3, b.1.2)).unwrap_or(std::cmp::Ordering::Equal))
            .map_or(0, |(i, _)| i);
        if from == Side::Out && mine.iter().enumerate().any(|(i, p)| i != keep && p.3) {
            continue; // would put an infinite tetrahedron inside
        }
        let list: Vec<usize> = mine
            .iter()
            .enumerate()
            .filter(|&(i, _)| i != keep)
            .flat_map(|(_, p)| p.1.iter().copied())
            .collect();
        if best.as_ref().is_none_or(|b| list.len() < b.1.len()) {
            best = Some((to, list));
        }
    }
    best
}

/// The boundary of the inside tetrahedra: one triangle per face between an inside
/// and an outside tetrahedron, counter-clockwise seen from outside (normals out),
/// each rotated to start at its smallest corner, sorted.
pub fn boundary(dt: &Tetrahedralization, side: &[Side]) -> Vec<[u32; 3]> {
    let mut out = Vec::new();
    for t in 0..side.len() {
        if side[t] != Side::In {
            continue;
        }
        for f in 0..4 {
            if side[dt.neighbours()[t][f] as usize] != Side::In {
                let mut tri = dt.face(t, f);
                let m = (0..3).min_by_key(|&k| tri[k]).unwrap_or(0);
                tri.rotate_left(m);
                out.push(tri);
            }
        }
    }
    out.sort_unstable();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn umbrellas() {
        assert!(regular(&[]));
        assert!(regular(&[(1, 2), (2, 3), (3, 1)]));
        // Two cycles (a pinched vertex).
        assert!(!regular(&[(1, 2), (2, 3), (3, 1), (4, 5), (5, 6), (6, 4)]));
        // A corner used twice (a non-manifold edge).
        assert!(!regular(&[(1, 2), (2, 3), (3, 1), (1, 4), (4, 5), (5, 1)]));
        // Open.
        assert!(!regular(&[(1, 2), (2, 3)]));
    }
}
