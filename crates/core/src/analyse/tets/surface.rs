//! The protected surface of the refinement: its triangles (subfaces), found by
//! their corners, and split at edge midpoints so it stays closed and keeps its shape.

pub use crate::reconstruct::delaunay3::hash::Map;

/// No triangle.
pub const NONE: u32 = u32::MAX;

/// Key of an undirected edge.
pub fn edge_key(a: u32, b: u32) -> u64 {
    let (a, b) = if a < b { (a, b) } else { (b, a) };
    (u64::from(a) << 32) | u64::from(b)
}

/// Key of a triangle whatever the order of its corners.
pub fn face_key(f: [u32; 3]) -> u128 {
    let mut k = f;
    k.sort_unstable();
    (u128::from(k[0]) << 64) | (u128::from(k[1]) << 32) | u128::from(k[2])
}

/// A closed triangle mesh that can be split along its edges.
#[derive(Clone)]
pub struct Surface {
    /// Triangles, as oriented in the input; a split triangle keeps its index for one
    /// half and the other half is appended.
    pub tris: Vec<[u32; 3]>,
    /// The shortest edge a split may halve in each triangle (set by the caller; 0: any).
    pub floor: Vec<f64>,
    /// The input triangle each triangle lies in (a coplanar flip keeps each of its
    /// two triangles' origins: both lie in the plane of either).
    pub origin: Vec<u32>,
    faces: Map<u128, u32>,
    edges: Map<u64, [u32; 2]>,
    /// The changes since [`Surface::begin`], while a trial is open.
    undo: Option<Undo>,
}

/// What a trial changed, oldest first: the lengths before it and each value it
/// overwrote (`None`: the key was absent).
#[derive(Clone, Default)]
struct Undo {
    len: usize,
    tris: Vec<(u32, [u32; 3])>,
    floor: Vec<(u32, f64)>,
    faces: Vec<(u128, Option<u32>)>,
    edges: Vec<(u64, Option<[u32; 2]>)>,
}

impl Surface {
    /// `tris` must be closed and manifold: every edge in exactly two triangles.
    pub fn new(tris: Vec<[u32; 3]>) -> Surface {
        let mut s = Surface {
            tris: Vec::new(),
            floor: vec![0.0; tris.len()],
            origin: (0..tris.len() as u32).collect(),
            faces: Map::default(),
            edges: Map::default(),
            undo: None,
        };
        s.faces.reserve(tris.len() * 2);
        s.edges.reserve(tris.len() * 3);
        for (t, &f) in tris.iter().enumerate() {
            s.faces.insert(face_key(f), t as u32);
            for k in 0..3 {
                s.edge_add(edge_key(f[k], f[(k + 1) % 3]), t as u32);
            }
        }
        s.tris = tris;
        s
    }

    /// The triangle with corners `f` (any order).
    pub fn face(&self, f: [u32; 3]) -> Option<u32> {
        self.faces.get(&face_key(f)).copied()
    }

    /// Start recording changes so that [`Surface::rollback`] can undo them.
    pub fn begin(&mut self) {
        self.undo = Some(Undo { len: self.tris.len(), ..Undo::default() });
    }

    /// Keep the changes since [`Surface::begin`].
    pub fn keep(&mut self) {
        self.undo = None;
    }

    /// Undo every change since [`Surface::begin`].
    pub fn rollback(&mut self) {
        let Some(u) = self.undo.take() else { return };
        for (k, v) in u.edges.into_iter().rev() {
            match v {
                Some(v) => self.edges.insert(k, v),
                None => self.edges.remove(&k),
            };
        }
        for (k, v) in u.faces.into_iter().rev() {
            match v {
                Some(v) => self.faces.insert(k, v),
                None => self.faces.remove(&k),
            };
        }
        for (t, f) in u.tris.into_iter().rev() {
            self.tris[t as usize] = f;
        }
        for (t, d) in u.floor.into_iter().rev() {
            self.floor[t as usize] = d;
        }
        self.tris.truncate(u.len);
        self.floor.truncate(u.len);
        self.origin.truncate(u.len);
    }

    fn set_tri(&mut self, t: u32, f: [u32; 3]) {
        if let Some(u) = &mut self.undo {
            u.tris.push((t, self.tris[t as usize]));
        }
        self.tris[t as usize] = f;
    }

    fn set_floor(&mut self, t: u32, d: f64) {
        if let Some(u) = &mut self.undo {
            u.floor.push((t, self.floor[t as usize]));
        }
        self.floor[t as usize] = d;
    }

    fn set_face(&mut self, k: u128, t: Option<u32>) {
        let old = match t {
            Some(t) => self.faces.insert(k, t),
            None => self.faces.remove(&k),
        };
        if let Some(u) = &mut self.undo {
            u.faces.push((k, old));
        }
    }

    fn set_edge(&mut self, e: u64, pair: Option<[u32; 2]>) -> Option<[u32; 2]> {
        let old = match pair {
            Some(p) => self.edges.insert(e, p),
            None => self.edges.remove(&e),
        };
        if let Some(u) = &mut self.undo {
            u.edges.push((e, old));
        }
        old
    }

    fn edge_add(&mut self, e: u64, t: u32) {
        let mut pair = self.edges.get(&e).copied().unwrap_or([NONE; 2]);
        if pair[0] == NONE {
            pair[0] = t;
        } else {
            pair[1] = t;
        }
        self.set_edge(e, Some(pair));
    }

    fn edge_replace(&mut self, e: u64, old: u32, new: u32) {
        if let Some(mut pair) = self.edges.get(&e).copied() {
            for x in &mut pair {
                if *x == old {
                    *x = new;
                }
            }
            self.set_edge(e, Some(pair));
        }
    }

    /// The other triangle on edge `a`-`b` of triangle `t`.
    pub fn across(&self, t: u32, a: u32, b: u32) -> Option<u32> {
        let pair = self.edges.get(&edge_key(a, b))?;
        pair.iter().copied().find(|&u| u != t && u != NONE)
    }

    /// The corners opposite edge `a`-`b` in its (up to two) triangles.
    pub fn apexes(&self, a: u32, b: u32) -> Vec<u32> {
        let Some(pair) = self.edges.get(&edge_key(a, b)) else { return Vec::new() };
        pair.iter()
            .filter(|&&t| t != NONE)
            .filter_map(|&t| self.tris[t as usize].into_iter().find(|&v| v != a && v != b))
            .collect()
    }

    /// Flip edge `x`-`y` of triangle `t = [x, y, z]` (in this rotation) and of `u`,
    /// the triangle across it with far corner `w`: they become `[x, w, z]` (in `t`)
    /// and `[w, y, z]` (in `u`). Only for coplanar pairs forming a convex quadrilateral.
    pub fn flip(&mut self, t: u32, u: u32, [x, y, z]: [u32; 3], w: u32) {
        self.set_face(face_key(self.tris[t as usize]), None);
        self.set_face(face_key(self.tris[u as usize]), None);
        self.set_tri(t, [x, w, z]);
        self.set_tri(u, [w, y, z]);
        let d = self.floor[t as usize].min(self.floor[u as usize]);
        self.set_floor(t, d);
        self.set_floor(u, d);
        self.set_face(face_key([x, w, z]), Some(t));
        self.set_face(face_key([w, y, z]), Some(u));
        self.set_edge(edge_key(x, y), None);
        self.edge_replace(edge_key(x, w), u, t);
        self.edge_replace(edge_key(y, z), t, u);
        self.set_edge(edge_key(w, z), Some([t, u]));
    }

    /// Split edge `a`-`b` at vertex `m` (its midpoint) and the two triangles on it;
    /// returns the four triangles around `m`.
    pub fn split(&mut self, a: u32, b: u32, m: u32) -> [u32; 4] {
        let e = edge_key(a, b);
        let pair = self.set_edge(e, None).unwrap_or([NONE; 2]);
        let mut out = [NONE; 4];
        for (k, &t) in pair.iter().enumerate() {
            if t == NONE {
                continue;
            }
            let f = self.tris[t as usize];
            let i = (0..3).find(|&i| edge_key(f[i], f[(i + 1) % 3]) == e).unwrap_or(0);
            let (x, y, z) = (f[i], f[(i + 1) % 3], f[(i + 2) % 3]);
            let n = self.tris.len() as u32;
            self.set_face(face_key(f), None);
            self.set_tri(t, [x, m, z]);
            self.tris.push([m, y, z]);
            self.floor.push(self.floor[t as usize]);
            self.origin.push(self.origin[t as usize]);
            self.set_face(face_key([x, m, z]), Some(t));
            self.set_face(face_key([m, y, z]), Some(n));
            self.edge_replace(edge_key(y, z), t, n);
            self.edge_add(edge_key(m, z), t);
            self.edge_add(edge_key(m, z), n);
            self.edge_add(edge_key(x, m), t);
            self.edge_add(edge_key(m, y), n);
            out[2 * k] = t;
            out[2 * k + 1] = n;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitting_an_edge_of_a_tetrahedron_keeps_it_closed() {
        let mut s = Surface::new(vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]]);
        let around = s.split(0, 1, 4);
        assert_eq!(s.tris.len(), 6);
        assert!(around.iter().all(|&t| t != NONE && s.tris[t as usize].contains(&4)));
        // Every edge in exactly two triangles, used once in each direction.
        let mut directed: Vec<(u32, u32)> =
            s.tris.iter().flat_map(|f| (0..3).map(move |k| (f[k], f[(k + 1) % 3]))).collect();
        directed.sort_unstable();
        for &(a, b) in &directed {
            assert!(directed.binary_search(&(b, a)).is_ok(), "{a}-{b} has no twin");
        }
        assert_eq!(s.face([4, 0, 2]), Some(4));
        assert_eq!(s.face([1, 4, 2]), Some(0));
        assert_eq!(s.face([0, 1, 2]), None);
        assert_eq!(s.edges.len(), 9);
    }

    #[test]
    fn flipping_keeps_the_orientation_and_the_edges() {
        // A square 0 1 2 3 (counter-clockwise) cut along 0-2, closed by a cap on 4.
        let mut s = Surface::new(vec![[0, 1, 2], [0, 2, 3], [1, 0, 4], [2, 1, 4], [3, 2, 4], [0, 3, 4]]);
        let u = s.across(0, 2, 0).unwrap();
        assert_eq!(u, 1);
        // Triangle 0 rotated to [2, 0, 1]: edge 2-0, far corner of the other: 3.
        s.flip(0, 1, [2, 0, 1], 3);
        assert_eq!(s.tris[0], [2, 3, 1]);
        assert_eq!(s.tris[1], [3, 0, 1]);
        assert_eq!(s.face([1, 2, 3]), Some(0));
        assert_eq!(s.face([0, 1, 2]), None);
        assert_eq!(s.across(0, 1, 3), Some(1));
        assert_eq!(s.across(0, 2, 3), None.or(s.across(0, 3, 2)));
        assert_eq!(s.across(1, 0, 1), Some(2));
        assert_eq!(s.edges.len(), 9);
    }
}
