use super::Mesh;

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
    /// Build by bucketing half-edges on their lower vertex (a counting sort, linear
    /// and free of hashing: the same result on every target), then matching each
    /// bucket's few entries on the upper vertex.
    pub fn new(mesh: &Mesh) -> Adjacency {
        let n = mesh.triangles.len();
        let nv = mesh.vertices.len();
        let mut start = vec![0u32; nv + 1];
        for tri in &mesh.triangles {
            for e in 0..3 {
                let lo = tri[e].min(tri[(e + 1) % 3]) as usize;
                start[lo + 1] += 1;
            }
        }
        for v in 0..nv {
            start[v + 1] += start[v];
        }
        // (upper vertex, half-edge id), grouped by lower vertex, in half-edge order.
        let mut fill = start.clone();
        let mut bucket = vec![(0u32, 0u32); 3 * n];
        for (t, tri) in mesh.triangles.iter().enumerate() {
            for e in 0..3 {
                let (a, b) = (tri[e], tri[(e + 1) % 3]);
                let slot = &mut fill[a.min(b) as usize];
                bucket[*slot as usize] = (a.max(b), (t * 3 + e) as u32);
                *slot += 1;
            }
        }
        let mut neighbours = vec![[NO_NEIGHBOUR; 3]; n];
        let (mut border_edges, mut non_manifold_edges) = (0, 0);
        for v in 0..nv {
            let group = &mut bucket[start[v] as usize..start[v + 1] as usize];
            group.sort_unstable();
            let mut i = 0;
            while i < group.len() {
                let mut j = i + 1;
                while j < group.len() && group[j].0 == group[i].0 {
                    j += 1;
                }
                match j - i {
                    1 => border_edges += 1,
                    2 => {
                        let (h0, h1) = (group[i].1, group[i + 1].1);
                        neighbours[(h0 / 3) as usize][(h0 % 3) as usize] = h1 / 3;
                        neighbours[(h1 / 3) as usize][(h1 % 3) as usize] = h0 / 3;
                    }
                    _ => non_manifold_edges += 1,
                }
                i = j;
            }
        }
        Adjacency { neighbours, border_edges, non_manifold_edges }
    }

    /// Which edge of triangle `t` has neighbour `n`.
    pub fn edge_to(&self, t: usize, n: u32) -> Option<usize> {
        self.neighbours[t].iter().position(|&x| x == n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::DVec3;

    #[test]
    fn borders_neighbours_and_non_manifold_edges() {
        let v = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0), DVec3::Z];
        // Two triangles sharing edge 1-2, and a third on the same edge: non-manifold.
        let m = Mesh::new(v.clone(), vec![[0, 1, 2], [1, 3, 2]]);
        let a = Adjacency::new(&m);
        assert_eq!(a.neighbours, vec![[NO_NEIGHBOUR, 1, NO_NEIGHBOUR], [NO_NEIGHBOUR, NO_NEIGHBOUR, 0]]);
        assert_eq!((a.border_edges, a.non_manifold_edges), (4, 0));
        let m = Mesh::new(v, vec![[0, 1, 2], [1, 3, 2], [1, 2, 4]]);
        let a = Adjacency::new(&m);
        assert_eq!(a.non_manifold_edges, 1);
        assert_eq!(a.neighbours[0][1], NO_NEIGHBOUR);
        assert_eq!(a.edge_to(1, 0), None);
    }
}
