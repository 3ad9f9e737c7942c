//! A closed box room for the leak search (thesis 2.7): sealed, or with one square
//! missing from a wall, the gap a level must not be reported fine with.

use crate::geom::DVec3;
use crate::mesh::Mesh;
use std::collections::BTreeMap;

/// A box room of `cells` squares of `step` metres along x, y and z, corner at the
/// origin, its faces pointing out (extrude it: the player stands inside).
#[derive(Clone, Debug, PartialEq)]
pub struct RoomOptions {
    /// Squares along x, y and z.
    pub cells: [u32; 3],
    /// Side of a square (metres).
    pub step: f64,
    /// Leave out the square of the +x wall at these (y, z) square indices.
    pub hole: Option<[u32; 2]>,
}

impl Default for RoomOptions {
    fn default() -> Self {
        RoomOptions { cells: [20, 16, 8], step: 2.0, hole: None }
    }
}

impl RoomOptions {
    /// The default room with the middle square of its +x wall missing.
    pub fn holed() -> RoomOptions {
        let d = RoomOptions::default();
        RoomOptions { hole: Some([d.cells[1] / 2, d.cells[2] / 2]), ..d }
    }
}

/// The room's surface (see [`RoomOptions`]).
///
/// # Examples
/// ```
/// use quarry_core::demo::{RoomOptions, room};
/// let sealed = room(&RoomOptions::default());
/// assert!(sealed.sanity_check().is_empty());
/// // 2 triangles a square: 2 (20 x 16 + 20 x 8 + 16 x 8) squares.
/// assert_eq!(sealed.triangles.len(), 2 * 2 * (320 + 160 + 128));
/// assert!((sealed.signed_volume() - 40.0 * 32.0 * 16.0).abs() < 1e-6);
/// assert_eq!(room(&RoomOptions::holed()).triangles.len(), sealed.triangles.len() - 2);
/// ```
pub fn room(o: &RoomOptions) -> Mesh {
    let [w, d, h] = o.cells;
    let mut index: BTreeMap<[u32; 3], u32> = BTreeMap::new();
    let mut vertices = Vec::new();
    let mut id = |k: [u32; 3]| {
        *index.entry(k).or_insert_with(|| {
            vertices.push(DVec3::new(k[0] as f64, k[1] as f64, k[2] as f64) * o.step);
            vertices.len() as u32 - 1
        })
    };
    let e = |a: usize| {
        let mut k = [0u32; 3];
        k[a] = 1;
        k
    };
    // (corner, u axis, v axis, u squares, v squares, is the +x wall) with u x v out.
    let faces = [
        ([0, 0, 0], e(1), e(0), d, w, false),
        ([0, 0, h], e(0), e(1), w, d, false),
        ([0, 0, 0], e(2), e(1), h, d, false),
        ([w, 0, 0], e(1), e(2), d, h, true),
        ([0, 0, 0], e(0), e(2), w, h, false),
        ([0, d, 0], e(2), e(0), h, w, false),
    ];
    let mut triangles = Vec::new();
    for (c, u, v, nu, nv, plus_x) in faces {
        for i in 0..nu {
            for j in 0..nv {
                if plus_x && o.hole == Some([i, j]) {
                    continue;
                }
                let at = |a: u32, b: u32| [0, 1, 2].map(|k| c[k] + u[k] * (i + a) + v[k] * (j + b));
                let (p00, p10, p11, p01) = (id(at(0, 0)), id(at(1, 0)), id(at(1, 1)), id(at(0, 1)));
                triangles.push([p00, p10, p11]);
                triangles.push([p00, p11, p01]);
            }
        }
    }
    Mesh::new(vertices, triangles)
}
