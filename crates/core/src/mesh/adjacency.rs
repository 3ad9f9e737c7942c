use super::Mesh;
use rayon::prelude::*;

/// Marks an edge with no (manifold) neighbour.
pub const NO_NEIGHBOUR: u32 = u32::MAX;

/// Edge neighbours of every triangle: `neighbours[t][e]` is the triangle across
/// edge e (corners e -> e+1), or [`NO_NEIGHBOUR`] on a border or a non-manifold edge.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Adjacency {
    /// Per triangle, per edge.
    pub neighbours: Vec<[u32; 3]>,
    /// Edges with one triangle.
    pub border_edges: usize,
    /// Edges shared by more than two triangles (left without neighbours).
    pub non_manifold_edges: usize,
}

impl Adjacency {
    /// Build by sorting half-edges (no hashing: same result on every target).
    pub fn new(mesh: &Mesh) -> Adjacency {
        let n = mesh.triangles.len();
        let mut half: Vec<(u64, u32)> = Vec::with_capacity(3 * n);
        for (t, tri) in mesh.triangles.iter().enumerate() {
            for e in 0..3 {
                let (a, b) = (tri[e], tri[(e + 1) % 3]);
                let key = ((a.min(b) as u64) << 32) | a.max(b) as u64;
                half.push((key, (t as u32) * 3 + e as u32));
            }
        }
        // Keys are unique (edge, half-edge id), so the parallel unstable sort is
        // deterministic.
        half.par_sort_unstable();
        let mut neighbours = vec![[NO_NEIGHBOUR; 3]; n];
        let (mut border_edges, mut non_manifold_edges) = (0, 0);
        let mut i = 0;
        while i < half.len() {
            let mut j = i + 1;
            while j < half.len() && half[j].0 == half[i].0 {
                j += 1;
            }
            match j - i {
                1 => border_edges += 1,
                2 => {
                    let (h0, h1) = (half[i].1, half[i + 1].1);
                    neighbours[(h0 / 3) as usize][(h0 % 3) as usize] = h1 / 3;
                    neighbours[(h1 / 3) as usize][(h1 % 3) as usize] = h0 / 3;
                }
                _ => non_manifold_edges += 1,
            }
            i = j;
        }
        Adjacency { neighbours, border_edges, non_manifold_edges }
    }

    /// Which edge of triangle `t` has neighbour `n`.
    pub fn edge_to(&self, t: usize, n: u32) -> Option<usize> {
        self.neighbours[t].iter().position(|&x| x == n)
    }
}
