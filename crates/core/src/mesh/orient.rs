use super::{Adjacency, Mesh, NO_NEIGHBOUR, remove_repeated_triangles};
use crate::geom::{DVec3, triangle_normal};
use crate::survey::Warning;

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

/// Clean and orient a raw surface: drop degenerate and repeated triangles,
/// then [`orient`]. Everything dropped or odd is reported.
pub fn repair(mut mesh: Mesh) -> (Mesh, Vec<Warning>) {
    let mut warnings = Vec::new();
    let before = mesh.triangles.len();
    let repeated = remove_repeated_triangles(&mut mesh.triangles);
    let vertices = &mesh.vertices;
    mesh.triangles.retain(|t| {
        let [a, b, c] = t.map(|i| vertices[i as usize]);
        let n = triangle_normal(a, b, c).length();
        let longest = a.distance_squared(b).max(b.distance_squared(c)).max(c.distance_squared(a));
        n.partial_cmp(&(1e-12 * longest)) == Some(std::cmp::Ordering::Greater)
    });
    let degenerate = before - repeated - mesh.triangles.len();
    if repeated > 0 {
        warnings.push(Warning::new("repair", format!("removed {repeated} repeated triangles")));
    }
    if degenerate > 0 {
        warnings
            .push(Warning::new("repair", format!("removed {degenerate} degenerate (zero-area) triangles")));
    }
    let adj = Adjacency::new(&mesh);
    if adj.non_manifold_edges > 0 {
        warnings.push(Warning::new(
            "repair",
            format!(
                "{} edges are shared by more than two triangles; they are treated as borders",
                adj.non_manifold_edges
            ),
        ));
    }
    let o = orient(&mut mesh, &adj);
    if o.conflicts > 0 {
        warnings.push(Warning::new(
            "repair",
            format!(
                "{} edges join triangles that cannot be oriented consistently (non-orientable surface)",
                o.conflicts
            ),
        ));
    }
    (mesh, warnings)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube() -> Mesh {
        let v = (0..8)
            .map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64))
            .collect();
        // Outward CCW faces.
        let t = vec![
            [0, 2, 1],
            [1, 2, 3], // z = 0
            [4, 5, 6],
            [5, 7, 6], // z = 1
            [0, 1, 4],
            [1, 5, 4], // y = 0
            [2, 6, 3],
            [3, 6, 7], // y = 1
            [0, 4, 2],
            [2, 4, 6], // x = 0
            [1, 3, 5],
            [3, 7, 5], // x = 1
        ];
        Mesh::new(v, t)
    }

    #[test]
    fn scrambled_cube_is_oriented_outward() {
        let mut m = cube();
        let reference = m.signed_volume();
        assert!((reference - 1.0).abs() < 1e-12);
        for t in [0usize, 3, 4, 7, 11] {
            m.triangles[t].swap(1, 2);
        }
        m.triangles.iter_mut().for_each(|t| t.swap(0, 1)); // all inside-out now, but mixed
        let (m, w) = repair(m);
        assert!(w.is_empty(), "{w:?}");
        assert!((m.signed_volume() - 1.0).abs() < 1e-12);
        let adj = Adjacency::new(&m);
        assert_eq!(adj.border_edges, 0);
    }

    #[test]
    fn open_surface_faces_up_and_degenerates_go() {
        let v = vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(1.0, 1.0, 0.2),
            DVec3::new(2.0, 2.0, 0.4),
        ];
        // Second triangle wound the other way; third degenerate (collinear 0,3,4).
        let m = Mesh::new(v, vec![[0, 2, 1], [1, 2, 3], [0, 3, 4], [0, 2, 1]]);
        let (m, w) = repair(m);
        assert_eq!(m.triangles.len(), 2);
        assert_eq!(w.len(), 2);
        for t in 0..2 {
            assert!(m.normal(t).z > 0.0);
        }
    }
}
