//! Measures of a surface (thesis Tables 5.1 and 5.2, `quarry geometryinfo`): its points,
//! faces, bounding dimensions, area and, for a closed surface, the volume it encloses
//! (divergence theorem, compensated summation).

use crate::geom::{Aabb, DVec3, triangle_normal};
use crate::mesh::{Adjacency, Mesh};
use serde::Serialize;

/// The statistics block of a surface.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Measures {
    /// Vertices used by the faces.
    pub points: usize,
    /// Triangles.
    pub faces: usize,
    /// Size of the bounding box (x, y, z).
    pub dimensions: [f64; 3],
    /// Lowest corner of the bounding box.
    pub min: [f64; 3],
    /// Highest corner of the bounding box.
    pub max: [f64; 3],
    /// Surface area.
    pub area: f64,
    /// Edges of one triangle only.
    pub border_edges: usize,
    /// Edges of more than two triangles.
    pub non_manifold_edges: usize,
    /// Whether the surface is closed (every edge between exactly two triangles).
    pub closed: bool,
    /// Enclosed volume of a closed surface (`None`: open, "N/A" in the thesis's tables).
    pub volume: Option<f64>,
    /// Whether a closed surface's normals point inwards (its signed volume is negative;
    /// `volume` is the size either way).
    pub inward: bool,
}

/// Neumaier's compensated sum.
#[derive(Clone, Copy, Default)]
struct Sum {
    sum: f64,
    carry: f64,
}

impl Sum {
    fn add(&mut self, x: f64) {
        let t = self.sum + x;
        if self.sum.abs() >= x.abs() {
            self.carry += (self.sum - t) + x;
        } else {
            self.carry += (x - t) + self.sum;
        }
        self.sum = t;
    }

    fn value(self) -> f64 {
        self.sum + self.carry
    }
}

/// The signed volume of `mesh`'s triangles as cones from the centre of its box (exact
/// for a closed surface by the divergence theorem: the apex does not matter, and the
/// centre keeps the terms small), summed with compensation.
pub fn signed_volume(mesh: &Mesh) -> f64 {
    let o = mesh.bounds().center();
    let mut s = Sum::default();
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| mesh.vertices[i as usize] - o);
        s.add(a.dot(b.cross(c)));
    }
    s.value() / 6.0
}

/// Surface area, summed with compensation.
pub fn area(mesh: &Mesh) -> f64 {
    let mut s = Sum::default();
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| mesh.vertices[i as usize]);
        s.add(triangle_normal(a, b, c).length());
    }
    0.5 * s.value()
}

/// Measure a surface.
///
/// # Examples
/// ```
/// use quarry_core::{DVec3, Mesh, analyse::measures::measure};
/// // A unit tetrahedron's corner: volume 1/6.
/// let v = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
/// let m = Mesh::new(v, vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]);
/// let s = measure(&m);
/// assert!(s.closed && (s.volume.unwrap() - 1.0 / 6.0).abs() < 1e-15);
/// assert_eq!((s.points, s.faces, s.dimensions), (4, 4, [1.0, 1.0, 1.0]));
/// ```
pub fn measure(mesh: &Mesh) -> Measures {
    let adj = Adjacency::new(mesh);
    let mut used = vec![false; mesh.vertices.len()];
    mesh.triangles.iter().flatten().for_each(|&v| used[v as usize] = true);
    let bounds = if mesh.triangles.is_empty() { Aabb::from_points(&[DVec3::ZERO]) } else { mesh.bounds() };
    let closed = !mesh.triangles.is_empty() && adj.border_edges == 0 && adj.non_manifold_edges == 0;
    let signed = closed.then(|| signed_volume(mesh));
    Measures {
        points: used.iter().filter(|u| **u).count(),
        faces: mesh.triangles.len(),
        dimensions: bounds.size().to_array(),
        min: bounds.min.to_array(),
        max: bounds.max.to_array(),
        area: area(mesh),
        border_edges: adj.border_edges,
        non_manifold_edges: adj.non_manifold_edges,
        closed,
        volume: signed.map(f64::abs),
        inward: signed.is_some_and(|v| v < 0.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An axis-aligned box of `n` x `n` quads a side, far from the origin.
    fn box_mesh(size: DVec3, at: DVec3, n: u32) -> Mesh {
        let mut v = Vec::new();
        let mut t = Vec::new();
        // Six faces, each a grid, outward (u x v = out).
        let faces = [
            (DVec3::ZERO, DVec3::Y, DVec3::X),
            (DVec3::Z, DVec3::X, DVec3::Y),
            (DVec3::ZERO, DVec3::Z, DVec3::Y),
            (DVec3::X, DVec3::Y, DVec3::Z),
            (DVec3::ZERO, DVec3::X, DVec3::Z),
            (DVec3::Y, DVec3::Z, DVec3::X),
        ];
        for (o, du, dv) in faces {
            let base = v.len() as u32;
            for j in 0..=n {
                for i in 0..=n {
                    let p = o + du * (i as f64 / n as f64) + dv * (j as f64 / n as f64);
                    v.push(at + p * size);
                }
            }
            for j in 0..n {
                for i in 0..n {
                    let k = base + j * (n + 1) + i;
                    t.push([k, k + 1, k + n + 2]);
                    t.push([k, k + n + 2, k + n + 1]);
                }
            }
        }
        // Weld the faces' shared border vertices.
        let (mut welded, mut index) = (Vec::new(), Vec::new());
        for p in &v {
            match welded.iter().position(|q: &DVec3| q.distance(*p) < 1e-9) {
                Some(k) => index.push(k as u32),
                None => {
                    welded.push(*p);
                    index.push(welded.len() as u32 - 1);
                }
            }
        }
        Mesh::new(welded, t.iter().map(|f| f.map(|i| index[i as usize])).collect())
    }

    #[test]
    fn a_box_far_from_the_origin_measures_exactly() {
        let size = DVec3::new(3.0, 5.0, 7.0);
        let m = box_mesh(size, DVec3::new(478_000.0, 6_771_700.0, 250.0), 4);
        let s = measure(&m);
        assert!(s.closed && !s.inward);
        assert_eq!((s.points, s.faces), (6 * 16 + 2, 6 * 32));
        assert_eq!(s.dimensions, [3.0, 5.0, 7.0]);
        let v = s.volume.unwrap();
        assert!((v - 105.0).abs() <= 1e-12 * 105.0, "{v}");
        assert!((s.area - 2.0 * (15.0 + 21.0 + 35.0)).abs() < 1e-9, "{}", s.area);
        // Inside out: the same size, said to face in.
        let mut inv = m.clone();
        inv.triangles.iter_mut().for_each(|t| t.swap(1, 2));
        let s = measure(&inv);
        assert!(s.inward && (s.volume.unwrap() - 105.0).abs() < 1e-9);
        // Open: no volume.
        inv.triangles.pop();
        let s = measure(&inv);
        assert_eq!((s.closed, s.volume, s.border_edges), (false, None, 3));
    }
}
