//! Merging across a channel (thesis 3.3.4, Fig. 3.4 bottom right): the overlap faces on
//! either side form two patches; both are deleted (with any faces they enclose) and an
//! irregular cylinder joins their outer borders, zipped from the closest pair of
//! corners round both loops. The channel becomes a passage; the rest of the mesh is
//! left as it was, then re-extruded and re-checked.

use super::detect::{Pair, overlap_faces};
use super::handlers::Outcome;
use super::{OverlapHandler, OverlapOptions, Work};
use crate::geom::{DVec3, triangle_area};
use crate::mesh::{Adjacency, Mesh, NO_NEIGHBOUR};
use crate::solid::Extrusion;

/// Connected parts (across shared edges) of the faces marked in `mask`: the part of
/// each marked face (`u32::MAX` elsewhere) and the number of parts.
fn components(adj: &Adjacency, mask: &[bool]) -> (Vec<u32>, u32) {
    let mut part = vec![u32::MAX; mask.len()];
    let mut parts = 0;
    let mut stack = Vec::new();
    for f in 0..mask.len() {
        if !mask[f] || part[f] != u32::MAX {
            continue;
        }
        part[f] = parts;
        stack.push(f);
        while let Some(g) = stack.pop() {
            for &nb in &adj.neighbours[g] {
                if nb != NO_NEIGHBOUR && mask[nb as usize] && part[nb as usize] == u32::MAX {
                    part[nb as usize] = parts;
                    stack.push(nb as usize);
                }
            }
        }
        parts += 1;
    }
    (part, parts)
}

/// Grow `region` over every face it encloses: the faces outside it fall into parts;
/// the largest (lowest-numbered on a tie) is the outside, the others are enclosed.
/// `None` when the region reaches the mesh's border (it cannot be a disk).
fn fill(adj: &Adjacency, region: &mut [bool]) -> Option<()> {
    for (f, n) in adj.neighbours.iter().enumerate() {
        if region[f] && n.contains(&NO_NEIGHBOUR) {
            return None;
        }
    }
    let outside: Vec<bool> = region.iter().map(|r| !r).collect();
    let (part, parts) = components(adj, &outside);
    let mut size = vec![0usize; parts as usize];
    for &p in &part {
        if p != u32::MAX {
            size[p as usize] += 1;
        }
    }
    let keep = (0..parts as usize).max_by(|&a, &b| size[a].cmp(&size[b]).then(b.cmp(&a)))?;
    for f in 0..region.len() {
        if part[f] != u32::MAX && part[f] as usize != keep {
            region[f] = true;
        }
    }
    Some(())
}

/// The border of a disk-shaped region as one loop of vertices, in the direction its
/// own faces run along it. `None` unless the border is a single simple loop.
fn border_loop(mesh: &Mesh, adj: &Adjacency, region: &[bool]) -> Option<Vec<u32>> {
    let mut edges: Vec<(u32, u32)> = Vec::new();
    for f in 0..region.len() {
        if !region[f] {
            continue;
        }
        let t = mesh.triangles[f];
        for e in 0..3 {
            let nb = adj.neighbours[f][e];
            if nb == NO_NEIGHBOUR || !region[nb as usize] {
                edges.push((t[e], t[(e + 1) % 3]));
            }
        }
    }
    edges.sort_unstable();
    if edges.len() < 3 || edges.windows(2).any(|w| w[0].0 == w[1].0) {
        return None;
    }
    let next = |v: u32| edges.binary_search_by(|e| e.0.cmp(&v)).ok().map(|i| edges[i].1);
    let start = edges[0].0;
    let mut ring = vec![start];
    let mut v = next(start)?;
    while v != start {
        if ring.len() > edges.len() {
            return None;
        }
        ring.push(v);
        v = next(v)?;
    }
    (ring.len() == edges.len()).then_some(ring)
}

/// Triangles joining loop `a` (walked forwards) to loop `b` (walked backwards): each
/// step adds the shorter new rung (the zipper), starting from the closest pair.
fn zip(a: &[u32], b: &[u32], pos: &[DVec3]) -> Vec<[u32; 3]> {
    let (n, m) = (a.len(), b.len());
    let mut start = (0, 0, f64::INFINITY);
    for (i, &p) in a.iter().enumerate() {
        for (j, &q) in b.iter().enumerate() {
            let d = pos[p as usize].distance_squared(pos[q as usize]);
            if d < start.2 {
                start = (i, j, d);
            }
        }
    }
    let av = |i: usize| a[(start.0 + i) % n];
    let bv = |j: usize| b[(start.1 + m - j % m) % m];
    let d = |p: u32, q: u32| pos[p as usize].distance_squared(pos[q as usize]);
    let (mut i, mut j) = (0, 0);
    let mut out = Vec::with_capacity(n + m);
    while i < n || j < m {
        let forward_a = if i == n {
            false
        } else if j == m {
            true
        } else {
            d(av(i + 1), bv(j)) <= d(av(i), bv(j + 1))
        };
        if forward_a {
            out.push([av(i), av(i + 1), bv(j)]);
            i += 1;
        } else {
            out.push([bv(j + 1), bv(j), av(i)]);
            j += 1;
        }
    }
    out
}

/// One merge: the patches to delete and the tube to add.
struct Plan {
    delete: Vec<bool>,
    tube: Vec<[u32; 3]>,
}

/// Pair up the overlap faces' patches (the two linked by most pairs first, each patch
/// once) and plan a tube for each pair. `None` when no pair of patches can be merged.
fn plan(mesh: &Mesh, adj: &Adjacency, pairs: &[Pair]) -> Option<Plan> {
    let faces = overlap_faces(pairs);
    let mut mask = vec![false; mesh.triangles.len()];
    for &f in &faces {
        mask[f as usize] = true;
    }
    let (part, _) = components(adj, &mask);
    let mut links: Vec<(u32, u32)> = pairs
        .iter()
        .map(|p| (part[p.owner as usize], part[p.other as usize]))
        .filter(|(a, b)| a != b)
        .map(|(a, b)| (a.min(b), a.max(b)))
        .collect();
    links.sort_unstable();
    let mut counted: Vec<(usize, (u32, u32))> = Vec::new();
    for l in links {
        match counted.last_mut() {
            Some((c, k)) if *k == l => *c += 1,
            _ => counted.push((1, l)),
        }
    }
    counted.sort_by(|x, y| y.0.cmp(&x.0).then(x.1.cmp(&y.1)));
    let mut used: Vec<u32> = Vec::new();
    let mut delete = vec![false; mesh.triangles.len()];
    let mut tube = Vec::new();
    for (_, (pa, pb)) in counted {
        if used.contains(&pa) || used.contains(&pb) {
            continue;
        }
        let mut ra: Vec<bool> = part.iter().map(|&p| p == pa).collect();
        let mut rb: Vec<bool> = part.iter().map(|&p| p == pb).collect();
        if fill(adj, &mut ra).is_none() || fill(adj, &mut rb).is_none() {
            continue;
        }
        if ra.iter().zip(&rb).any(|(a, b)| *a && *b) || ra.iter().zip(&delete).any(|(a, d)| *a && *d) {
            continue;
        }
        let (Some(la), Some(lb)) = (border_loop(mesh, adj, &ra), border_loop(mesh, adj, &rb)) else {
            continue;
        };
        if la.iter().any(|v| lb.contains(v)) {
            continue;
        }
        used.extend([pa, pb]);
        for f in 0..delete.len() {
            delete[f] |= ra[f] || rb[f];
        }
        tube.extend(zip(&la, &lb, &mesh.vertices));
    }
    (!tube.is_empty()).then_some(Plan { delete, tube })
}

/// Signed volume term of one triangle (the enclosed volume of a closed set of them).
fn volume_term(m: &Mesh, t: [u32; 3]) -> f64 {
    let [a, b, c] = t.map(|v| m.vertices[v as usize]);
    a.dot(b.cross(c)) / 6.0
}

/// Merge across the channels until no overlap is left. The tube's own prisms, which
/// start inside the thin wall, are shortened (as dynamic offsets) where they reach
/// the wall's faces beyond the passage; the faces kept keep their full depth. The
/// change measured is the volume the passage opens (between the deleted patches and
/// the tube) plus the prisms of the deleted faces and what the tube's prisms lost.
pub(crate) fn merge(
    mut work: Work,
    ex: &Extrusion,
    pairs: &[Pair],
    opts: &OverlapOptions,
) -> Option<Outcome> {
    let (mut ex, mut pairs) = (ex.clone(), pairs.to_vec());
    let (mut removed, mut added, mut change) = (0, 0, 0.0);
    let mut joining = vec![false; work.mesh.triangles.len()];
    for round in 1..=opts.max_rounds {
        let (tube_pairs, rest): (Vec<Pair>, Vec<Pair>) =
            pairs.iter().partition(|p| joining[p.owner as usize]);
        if rest.is_empty() {
            let before = work.depths.clone();
            let changed = super::handlers::shorten(&mut work, &ex, tube_pairs.iter())?;
            for (t, (b, a)) in before.iter().zip(&work.depths).enumerate() {
                if a < b {
                    let [p, q, r] = work.mesh.corners(t);
                    change += triangle_area(p, q, r) * (b - a);
                }
            }
            work.depths_changed(&mut ex, &mut pairs, &changed);
        } else {
            let plan = plan(&work.mesh, &work.adj, &rest)?;
            let brush_of = work.brush_of(&ex);
            let mut opened = 0.0;
            let mut triangles = Vec::with_capacity(work.mesh.triangles.len() + plan.tube.len());
            let mut depths = Vec::with_capacity(triangles.capacity());
            let mut kept_joining = Vec::with_capacity(triangles.capacity());
            for (f, &t) in work.mesh.triangles.iter().enumerate() {
                if plan.delete[f] {
                    opened += volume_term(&work.mesh, t);
                    let [a, b, c] = work.mesh.corners(f);
                    change += triangle_area(a, b, c) * work.reach(&ex, &brush_of, f);
                    removed += 1;
                } else {
                    triangles.push(t);
                    depths.push(work.depths[f]);
                    kept_joining.push(joining[f]);
                }
            }
            for &t in &plan.tube {
                opened -= volume_term(&work.mesh, t);
                triangles.push(t);
                depths.push(work.depth);
                kept_joining.push(true);
            }
            added += plan.tube.len();
            change += opened.abs();
            work.mesh.triangles = triangles;
            work.depths = depths;
            joining = kept_joining;
            work.adj = Adjacency::new(&work.mesh);
            work.mesh_changed();
            ex = work.extrude();
            pairs = work.detect(&ex);
        }
        if pairs.is_empty() {
            let mut out = Outcome::new(OverlapHandler::Merge, work, ex, round);
            out.report.change = change;
            out.report.removed_faces = removed;
            out.report.added_faces = added;
            out.report.shortened =
                joining.iter().zip(&out.work.depths).filter(|(j, d)| **j && **d < out.work.depth).count();
            return Some(out);
        }
    }
    None
}
