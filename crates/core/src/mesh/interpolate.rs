//! Evening out resolution by interpolation (thesis 2.6.2, `--interpolate`): faces
//! whose area lies more than one standard deviation above the mean are split into four
//! by their midpoint triangle, round after round, until no face lies more than two
//! standard deviations above the mean of its round. A neighbour that shares a split
//! edge is split along it too (into two, three or four), so the mesh stays conforming;
//! every new point lies on its face.
//!
//! The thesis names the contact triangle (the incircle's touching points) "where
//! possible", so that no small angle becomes smaller. The midpoint triangle keeps every
//! angle exactly (four copies at half the size) and quarters the area, where on a thin
//! face the contact triangle's tip keeps most of it (88 % of a 1 x 8 sliver, which
//! would take rounds on end): so the midpoints are used.

use super::Mesh;
use crate::geom::{DVec3, triangle_area};
use serde::Serialize;
use std::collections::BTreeMap;

/// What [`interpolate`] did.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct InterpolateReport {
    /// Rounds that split faces.
    pub rounds: usize,
    /// Faces split into four because they were large.
    pub split: usize,
    /// Neighbours split along a shared edge.
    pub conforming: usize,
    /// Triangles added.
    pub triangles: usize,
    /// Vertices added.
    pub vertices: usize,
    /// Mean face area before and after.
    pub mean_area: [f64; 2],
}

impl InterpolateReport {
    /// Default of the rounds [`interpolate`] makes at most.
    pub const MAX_ROUNDS: usize = 8;
}

/// Mean and standard deviation of the face areas.
fn area_stats(areas: &[f64]) -> (f64, f64) {
    if areas.is_empty() {
        return (0.0, 0.0);
    }
    let n = areas.len() as f64;
    let mean = areas.iter().sum::<f64>() / n;
    let var = areas.iter().map(|a| (a - mean) * (a - mean)).sum::<f64>() / n;
    (mean, var.sqrt())
}

/// Split large faces as the thesis says, at most `max_rounds` rounds.
pub fn interpolate(mesh: &mut Mesh, max_rounds: usize) -> InterpolateReport {
    let areas = |m: &Mesh| -> Vec<f64> {
        (0..m.triangles.len())
            .map(|t| {
                let [a, b, c] = m.corners(t);
                triangle_area(a, b, c)
            })
            .collect()
    };
    let (faces0, verts0) = (mesh.triangles.len(), mesh.vertices.len());
    let mut report = InterpolateReport::default();
    report.mean_area[0] = area_stats(&areas(mesh)).0;
    for _ in 0..max_rounds {
        let area = areas(mesh);
        let (mean, sd) = area_stats(&area);
        if sd <= 0.0 || !area.iter().any(|&a| a > mean + 2.0 * sd) {
            break;
        }
        // Split points: the midpoints of the large faces' edges.
        let mut points: BTreeMap<(u32, u32), DVec3> = BTreeMap::new();
        let mut large = 0;
        for (t, tri) in mesh.triangles.iter().enumerate() {
            if area[t] <= mean + sd {
                continue;
            }
            large += 1;
            for e in 0..3 {
                let (a, b) = (tri[e], tri[(e + 1) % 3]);
                let p = (mesh.vertices[a as usize] + mesh.vertices[b as usize]) * 0.5;
                points.insert((a.min(b), a.max(b)), p);
            }
        }
        if large == 0 {
            break;
        }
        let mut id: BTreeMap<(u32, u32), u32> = BTreeMap::new();
        for (k, p) in &points {
            id.insert(*k, mesh.vertices.len() as u32);
            mesh.vertices.push(*p);
        }
        let mid = |a: u32, b: u32| id.get(&(a.min(b), a.max(b))).copied();
        let mut next = Vec::with_capacity(mesh.triangles.len() + 3 * large);
        for (t, &tri) in mesh.triangles.iter().enumerate() {
            let m = [0, 1, 2].map(|e| mid(tri[e], tri[(e + 1) % 3]));
            let count = m.iter().filter(|x| x.is_some()).count();
            if count > 0 && area[t] <= mean + sd {
                report.conforming += 1;
            }
            match count {
                0 => next.push(tri),
                3 => {
                    let [ab, bc, ca] = m.map(|x| x.unwrap_or(0));
                    let [a, b, c] = tri;
                    next.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
                }
                1 => {
                    // Rotate so the split edge is a -> b.
                    let e = m.iter().position(Option::is_some).unwrap_or(0);
                    let (a, b, c) = (tri[e], tri[(e + 1) % 3], tri[(e + 2) % 3]);
                    let p = m[e].unwrap_or(0);
                    next.extend([[a, p, c], [p, b, c]]);
                }
                _ => {
                    // Two split edges: rotate so they are a -> b (p) and b -> c (q);
                    // the quad a p q c is cut along its shorter diagonal.
                    let e = (0..3).find(|&e| m[e].is_some() && m[(e + 1) % 3].is_some()).unwrap_or(0);
                    let (a, b, c) = (tri[e], tri[(e + 1) % 3], tri[(e + 2) % 3]);
                    let (p, q) = (m[e].unwrap_or(0), m[(e + 1) % 3].unwrap_or(0));
                    next.push([p, b, q]);
                    let at = |v: u32| mesh.vertices[v as usize];
                    if at(a).distance_squared(at(q)) <= at(p).distance_squared(at(c)) {
                        next.extend([[a, p, q], [a, q, c]]);
                    } else {
                        next.extend([[a, p, c], [p, q, c]]);
                    }
                }
            }
        }
        report.split += large;
        report.rounds += 1;
        mesh.triangles = next;
    }
    report.triangles = mesh.triangles.len() - faces0;
    report.vertices = mesh.vertices.len() - verts0;
    report.mean_area[1] = area_stats(&areas(mesh)).0;
    report
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Adjacency;

    /// A 4 x 4 grid of unit squares (32 triangles of area 0.5) and one long thin
    /// triangle of area 4 on its edge x = 4, y 0..1.
    fn uneven() -> Mesh {
        let n = 4u32;
        let mut v = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                v.push(DVec3::new(i as f64, j as f64, 0.0));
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
        v.push(DVec3::new(12.0, 0.5, 0.0));
        t.push([9, 4, 25]);
        Mesh::new(v, t)
    }

    fn perimeter(m: &Mesh) -> (usize, f64) {
        let loops = crate::mesh::border_loops(m, &Adjacency::new(m));
        let p = |v: u32| m.vertices[v as usize];
        (loops.len(), loops.iter().flatten().map(|&(a, b, _)| p(a).distance(p(b))).sum())
    }

    #[test]
    fn a_large_face_is_split_and_its_neighbours_follow() {
        let mut m = uneven();
        let area0 = m.area();
        let outline = perimeter(&m);
        let r = interpolate(&mut m, InterpolateReport::MAX_ROUNDS);
        // Round 1: the thin face (area 4; mean 0.61, deviation 0.6) is split into four
        // of area 1 and its grid neighbour in two (4 triangles, 3 vertices more). Round
        // 2: those four lie 1.6 deviations above the new mean: each is split into four,
        // the two grid halves beside them in two (14 triangles, 9 vertices). Then no face
        // is two deviations above the mean.
        assert_eq!((r.rounds, r.split, r.conforming), (2, 1 + 4, 1 + 2), "{r:?}");
        assert_eq!((r.triangles, r.vertices), (4 + 14, 3 + 9), "{r:?}");
        assert!((m.area() - area0).abs() < 1e-12);
        // Conforming: no T-junction (it would open a slit: another loop, a longer border).
        let after = perimeter(&m);
        assert_eq!(after.0, 1);
        assert!((after.1 - outline.1).abs() < 1e-9, "{after:?} vs {outline:?}");
        assert_eq!(Adjacency::new(&m).non_manifold_edges, 0);
        assert!(m.sanity_check().is_empty());
        // Again: nothing to do.
        let again = interpolate(&mut m, InterpolateReport::MAX_ROUNDS);
        assert_eq!((again.rounds, again.triangles), (0, 0));
    }
}
