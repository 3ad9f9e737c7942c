use super::{Adjacency, Mesh, NO_NEIGHBOUR};
use crate::geom::{DVec3, triangle_normal};

/// What [`orient`] found and did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Orientation {
    /// Connected components (through manifold edges).
    pub components: usize,
    /// Components without border edges (closed surfaces).
    pub closed_components: usize,
    /// Triangles whose winding was reversed.
    pub flipped: usize,
    /// Edges where the two triangles could not be made consistent (a Moebius-like
    /// surface): the surface there is not orientable.
    pub conflicts: usize,
}

/// Interior/exterior propagation (thesis 3.3.1): make every triangle's winding agree
/// with its neighbours' by walking out from a seed, then point each component's
/// normals outward (closed: positive volume) or upward (open: area-weighted normal
/// has z >= 0, the sampled side of a pit or terrain).
pub fn orient(mesh: &mut Mesh, adj: &Adjacency) -> Orientation {
    let n = mesh.triangles.len();
    let mut comp = vec![u32::MAX; n];
    let mut out = Orientation::default();
    let mut queue: Vec<u32> = Vec::new();
    let mut reversed = vec![false; n];
    for seed in 0..n {
        if comp[seed] != u32::MAX {
            continue;
        }
        let id = out.components as u32;
        out.components += 1;
        comp[seed] = id;
        queue.clear();
        queue.push(seed as u32);
        let mut members: Vec<u32> = Vec::new();
        let mut closed = true;
        let mut head = 0;
        while head < queue.len() {
            let t = queue[head] as usize;
            head += 1;
            members.push(t as u32);
            for &nb in &adj.neighbours[t] {
                if nb == NO_NEIGHBOUR {
                    closed = false;
                    continue;
                }
                let nb = nb as usize;
                // The shared edge as t runs it now (t may have been flipped, so the
                // adjacency's edge numbering is not used for direction).
                let tt = mesh.triangles[t];
                let tn = mesh.triangles[nb];
                let Some(k) = (0..3).find(|&k| tn.contains(&tt[k]) && tn.contains(&tt[(k + 1) % 3])) else {
                    continue;
                };
                let (a, b) = (tt[k], tt[(k + 1) % 3]);
                // Consistent when the neighbour runs the shared edge b -> a.
                let same_direction = (0..3).any(|k| tn[k] == a && tn[(k + 1) % 3] == b);
                if comp[nb] == u32::MAX {
                    comp[nb] = id;
                    if same_direction {
                        mesh.triangles[nb].swap(1, 2);
                        reversed[nb] = true;
                    }
                    queue.push(nb as u32);
                } else if same_direction && nb > t {
                    out.conflicts += 1;
                }
            }
        }
        // Choose the side.
        let flip = if closed {
            out.closed_components += 1;
            let v: f64 = members
                .iter()
                .map(|&t| {
                    let [a, b, c] = mesh.corners(t as usize);
                    a.dot(b.cross(c))
                })
                .sum();
            v < 0.0
        } else {
            let s: DVec3 = members
                .iter()
                .map(|&t| {
                    let [a, b, c] = mesh.corners(t as usize);
                    triangle_normal(a, b, c)
                })
                .sum();
            s.z < 0.0
        };
        if flip {
            for &t in &members {
                mesh.triangles[t as usize].swap(1, 2);
                reversed[t as usize] = !reversed[t as usize];
            }
        }
    }
    out.flipped = reversed.iter().filter(|r| **r).count();
    out
}
