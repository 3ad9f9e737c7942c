//! Border loops: the edges with a face on one side only, followed round (thesis 2.5.1),
//! and the one rule that tells an open surface's outer rim from its holes. Hole filling
//! (`holes`) and the leak search's openings (`solid::border`) both use it.

use super::{Adjacency, Mesh, NO_NEIGHBOUR};

/// A border half-edge: `from -> to` as the triangle `face` runs it (the face lies on its
/// left, seen from the front).
pub type BorderEdge = (u32, u32, u32);

/// Loops of border half-edges, each followed from its lowest edge (sorted by `from`,
/// `to`, `face`): the same loops in the same order on every target. Where a vertex
/// starts two border edges the lowest unused one is taken, so a loop through a pinched
/// vertex may visit it twice.
pub fn border_loops(mesh: &Mesh, adj: &Adjacency) -> Vec<Vec<BorderEdge>> {
    let mut edges: Vec<BorderEdge> = Vec::new();
    for (f, t) in mesh.triangles.iter().enumerate() {
        for e in 0..3 {
            if adj.neighbours[f][e] == NO_NEIGHBOUR {
                edges.push((t[e], t[(e + 1) % 3], f as u32));
            }
        }
    }
    edges.sort_unstable();
    let mut used = vec![false; edges.len()];
    let mut out = Vec::new();
    for first in 0..edges.len() {
        if used[first] {
            continue;
        }
        used[first] = true;
        let mut ring = vec![edges[first]];
        let home = edges[first].0;
        let mut at = edges[first].1;
        while at != home {
            let from = edges.partition_point(|e| e.0 < at);
            let Some(k) = (from..edges.len()).take_while(|&k| edges[k].0 == at).find(|&k| !used[k]) else {
                break;
            };
            used[k] = true;
            ring.push(edges[k]);
            at = edges[k].1;
        }
        out.push(ring);
    }
    out
}

/// Twice the loop's area in plan view (x, y), counter-clockwise positive.
pub fn plan_area(mesh: &Mesh, ring: &[BorderEdge]) -> f64 {
    let pos = |v: u32| mesh.vertices[v as usize].truncate();
    ring.iter().map(|&(a, b, _)| pos(a).perp_dot(pos(b))).sum()
}

/// Whether `ring` is the outer rim of an open surface (a pit or terrain, its visible
/// side up): the rim of a surface seen from above runs counter-clockwise along its
/// faces, a hole in it clockwise. Only meaningful for a surface treated as open; every
/// loop of a closed surface is a hole.
pub fn is_rim(mesh: &Mesh, ring: &[BorderEdge]) -> bool {
    plan_area(mesh, ring) > 0.0
}
