//! Sliver removal after the refinement: local flips that raise the smallest dihedral
//! angle, inside the solid and never across the surface.
//!
//! - 2-3: two inside tetrahedra on a face that is no subface become three around the
//!   segment joining their far corners (when it crosses the face).
//! - 3-2: three inside tetrahedra around an edge none of whose faces is a subface
//!   become two on the triangle of their far corners (when the edge crosses it).
//! - Flat on the surface: an inside tetrahedron with two subfaces whose four corners
//!   are coplanar (to rounding) is removed, the surface taking its other two faces
//!   (the other diagonal of the flat quadrilateral, as the refinement's coplanar flips).
//!
//! Each is made only when the smallest dihedral angle of the new tetrahedra is over
//! that of the old ones, so the worst angle never gets worse. The flips fill the same
//! region (the volume is the same to rounding; a flat tetrahedron removed had none, to
//! [`FLAT`]), and run serially in a fixed order: the result depends only on the input.

use super::surface::{Map, face_key};
use super::{dihedral_range, radius_edge};
use crate::geom::DVec3;

/// Tetrahedra whose smallest dihedral angle is under this (degrees) are worked on.
pub const SLIVER: f64 = 15.0;

/// Four points whose tetrahedron's volume (times 6) is under this times the cube of
/// their longest distance are flat (as [`super::refine`]'s coplanar flips).
const FLAT: f64 = 1e-12;

/// Passes over the slivers at most.
const PASSES: usize = 4;

/// What the flips changed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Flips {
    /// Two tetrahedra on a face made three around an edge.
    pub two_three: usize,
    /// Three around an edge made two.
    pub three_two: usize,
    /// Flat tetrahedra on the surface removed.
    pub flat: usize,
}

struct Mesh<'a> {
    points: &'a [DVec3],
    tets: Vec<[u32; 4]>,
    alive: Vec<bool>,
    /// The (one or two) live tetrahedra on each face.
    faces: Map<u128, [u32; 2]>,
    /// Subfaces: face key -> index in the surface list.
    sub: Map<u128, usize>,
    /// The refinement's radius-edge bound (a flip makes no more tetrahedra over it).
    ratio: f64,
}

const NONE: u32 = u32::MAX;

fn orient(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> f64 {
    (b - a).cross(c - a).dot(d - a)
}

fn face(v: [u32; 4], g: usize) -> [u32; 3] {
    [v[(g + 1) & 3], v[(g + 2) & 3], v[(g + 3) & 3]]
}

impl Mesh<'_> {
    fn p(&self, v: u32) -> DVec3 {
        self.points[v as usize]
    }

    fn min_angle(&self, v: [u32; 4]) -> f64 {
        dihedral_range(v.map(|i| self.p(i))).0
    }

    /// Whether tetrahedra `new` may replace `old`: a larger smallest dihedral angle,
    /// and no more of them over the radius-edge bound nor a worse ratio over it.
    fn better(&self, old: &[[u32; 4]], new: &[[u32; 4]]) -> bool {
        let lo = |s: &[[u32; 4]]| s.iter().map(|&v| self.min_angle(v)).fold(f64::INFINITY, f64::min);
        if lo(new) <= lo(old) {
            return false;
        }
        let re = |s: &[[u32; 4]]| s.iter().map(|&v| radius_edge(v.map(|i| self.p(i)))).collect::<Vec<f64>>();
        let (ro, rn) = (re(old), re(new));
        let over = |r: &[f64]| r.iter().filter(|&&x| x > self.ratio).count();
        let worst = |r: &[f64]| r.iter().copied().fold(0.0, f64::max);
        over(&rn) <= over(&ro) && worst(&rn) <= worst(&ro).max(self.ratio)
    }

    fn add(&mut self, mut v: [u32; 4]) -> u32 {
        let [a, b, c, d] = v.map(|i| self.p(i));
        if orient(a, b, c, d) < 0.0 {
            v.swap(2, 3);
        }
        let t = self.tets.len() as u32;
        self.tets.push(v);
        self.alive.push(true);
        for g in 0..4 {
            let e = self.faces.entry(face_key(face(v, g))).or_insert([NONE; 2]);
            if e[0] == NONE {
                e[0] = t;
            } else {
                e[1] = t;
            }
        }
        t
    }

    fn remove(&mut self, t: u32) {
        self.alive[t as usize] = false;
        let v = self.tets[t as usize];
        for g in 0..4 {
            let k = face_key(face(v, g));
            if let Some(e) = self.faces.get_mut(&k) {
                if e[0] == t {
                    e[0] = e[1];
                }
                e[1] = NONE;
                if e[0] == NONE {
                    self.faces.remove(&k);
                }
            }
        }
    }

    /// The other live tetrahedron on face `f` of `t`.
    fn across(&self, t: u32, f: [u32; 3]) -> Option<u32> {
        let e = self.faces.get(&face_key(f))?;
        e.iter().copied().find(|&u| u != t && u != NONE)
    }

    /// 2-3 flip of `t` with the tetrahedron across its face `g`, if it raises the angle.
    fn two_three(&mut self, t: u32, g: usize) -> Option<[u32; 3]> {
        let v = self.tets[t as usize];
        let f = face(v, g);
        if self.sub.contains_key(&face_key(f)) {
            return None;
        }
        let u = self.across(t, f)?;
        let w = self.tets[u as usize];
        let (d, e) = (v[g], w.into_iter().find(|x| !f.contains(x))?);
        let [pa, pb, pc, pd, pe] = [f[0], f[1], f[2], d, e].map(|i| self.p(i));
        let s = [orient(pa, pb, pd, pe), orient(pb, pc, pd, pe), orient(pc, pa, pd, pe)];
        if !(s.iter().all(|&x| x > 0.0) || s.iter().all(|&x| x < 0.0)) {
            return None;
        }
        let new = [[f[0], f[1], d, e], [f[1], f[2], d, e], [f[2], f[0], d, e]];
        if !self.better(&[v, w], &new) {
            return None;
        }
        self.remove(t);
        self.remove(u);
        Some(new.map(|n| self.add(n)))
    }

    /// 3-2 flip of the three tetrahedra around edge `a`-`b` of `t`, if it raises the angle.
    fn three_two(&mut self, t: u32, a: u32, b: u32) -> Option<[u32; 2]> {
        // Walk around the edge: from t across its faces holding a and b.
        let mut ring = vec![t];
        let v = self.tets[t as usize];
        let others: Vec<u32> = v.into_iter().filter(|&x| x != a && x != b).collect();
        let (mut cur, mut c) = (t, others[0]);
        let start = others[1];
        for _ in 0..3 {
            let f = [a, b, c];
            if self.sub.contains_key(&face_key(f)) {
                return None;
            }
            let n = self.across(cur, f)?;
            let nv = self.tets[n as usize];
            if n == t {
                break;
            }
            let next = nv.into_iter().find(|&x| x != a && x != b && x != c)?;
            ring.push(n);
            cur = n;
            c = next;
        }
        // Closed after exactly three: the ring came back to t across face a b start.
        if ring.len() != 3 || c != start {
            return None;
        }
        if self.sub.contains_key(&face_key([a, b, start])) || self.across(cur, [a, b, start]) != Some(t) {
            return None;
        }
        let ws: Vec<u32> = ring
            .iter()
            .flat_map(|&r| self.tets[r as usize])
            .filter(|&x| x != a && x != b)
            .collect::<std::collections::BTreeSet<u32>>()
            .into_iter()
            .collect();
        let [p, q, r] = [ws[0], ws[1], ws[2]];
        let [pp, pq, pr, pa, pb] = [p, q, r, a, b].map(|i| self.p(i));
        let (sa, sb) = (orient(pp, pq, pr, pa), orient(pp, pq, pr, pb));
        if sa * sb >= 0.0 {
            return None;
        }
        let s = [orient(pa, pb, pp, pq), orient(pa, pb, pq, pr), orient(pa, pb, pr, pp)];
        if !(s.iter().all(|&x| x > 0.0) || s.iter().all(|&x| x < 0.0)) {
            return None;
        }
        let new = [[p, q, r, a], [p, q, r, b]];
        let old: Vec<[u32; 4]> = ring.iter().map(|&x| self.tets[x as usize]).collect();
        if !self.better(&old, &new) {
            return None;
        }
        for &x in &ring {
            self.remove(x);
        }
        Some(new.map(|n| self.add(n)))
    }

    /// Remove flat `t` with two subfaces, the surface taking its other two faces.
    fn flat(&mut self, t: u32, surface: &mut [[u32; 3]]) -> bool {
        let v = self.tets[t as usize];
        let p = v.map(|i| self.p(i));
        let scale = super::EDGES.iter().map(|&(i, j)| p[i].distance(p[j])).fold(0.0, f64::max);
        if orient(p[0], p[1], p[2], p[3]).abs() > FLAT * scale * scale * scale {
            return false;
        }
        let subs: Vec<usize> = (0..4).filter(|&g| self.sub.contains_key(&face_key(face(v, g)))).collect();
        if subs.len() != 2 {
            return false;
        }
        let (i, j) = (v[subs[0]], v[subs[1]]);
        let (k, l) = {
            let kl: Vec<u32> = v.into_iter().filter(|&x| x != i && x != j).collect();
            (kl[0], kl[1])
        };
        // The quadrilateral k i l j is convex: i and j on either side of k-l, k and l
        // on either side of i-j (in the plane).
        let [pi, pj, pk, pl] = [i, j, k, l].map(|x| self.p(x));
        let n = (pk - pi).cross(pl - pi);
        let side = |a: DVec3, b: DVec3, x: DVec3| (b - a).cross(x - a).dot(n);
        if side(pk, pl, pi) * side(pk, pl, pj) >= 0.0 || side(pi, pj, pk) * side(pi, pj, pl) >= 0.0 {
            return false;
        }
        let s1 = self.sub[&face_key(face(v, subs[0]))];
        let s2 = self.sub[&face_key(face(v, subs[1]))];
        // Subface s1 holds j, k, l: rotate it to [k, l, j] or [l, k, j] (x y z with
        // edge x-y the shared one), then [x, i, z] and [i, y, z] as the surface's flip.
        let f = surface[s1];
        let r = (0..3).find(|&r| f[(r + 2) % 3] == j).unwrap_or(0);
        let (x, y, z) = (f[r], f[(r + 1) % 3], j);
        for key in [face_key(surface[s1]), face_key(surface[s2])] {
            self.sub.remove(&key);
        }
        surface[s1] = [x, i, z];
        surface[s2] = [i, y, z];
        self.sub.insert(face_key(surface[s1]), s1);
        self.sub.insert(face_key(surface[s2]), s2);
        self.remove(t);
        true
    }
}

/// Flip the slivers among `tets` (inside, positively oriented) of the solid bounded
/// by `surface` (its subfaces, changed only by flat removals), refined to radius-edge
/// bound `ratio`.
pub fn improve(
    points: &[DVec3],
    tets: Vec<[u32; 4]>,
    surface: &mut [[u32; 3]],
    ratio: f64,
) -> (Vec<[u32; 4]>, Flips) {
    let n = tets.len();
    let mut m = Mesh {
        points,
        tets: Vec::with_capacity(n + n / 8),
        alive: Vec::with_capacity(n + n / 8),
        faces: Map::with_capacity_and_hasher(2 * n + surface.len(), Default::default()),
        sub: surface.iter().enumerate().map(|(i, &f)| (face_key(f), i)).collect(),
        ratio,
    };
    for t in tets {
        m.add(t);
    }
    let mut flips = Flips::default();
    let mut work: Vec<u32> =
        (0..m.tets.len() as u32).filter(|&t| m.min_angle(m.tets[t as usize]) < SLIVER).collect();
    for _ in 0..PASSES {
        if work.is_empty() {
            break;
        }
        let mut next = Vec::new();
        for &t in &work {
            if !m.alive[t as usize] {
                continue;
            }
            let v = m.tets[t as usize];
            if m.flat(t, surface) {
                flips.flat += 1;
                continue;
            }
            let mut made: Option<Vec<u32>> = None;
            for g in 0..4 {
                if let Some(new) = m.two_three(t, g) {
                    flips.two_three += 1;
                    made = Some(new.to_vec());
                    break;
                }
            }
            if made.is_none() {
                for &(i, j) in &super::EDGES {
                    if let Some(new) = m.three_two(t, v[i], v[j]) {
                        flips.three_two += 1;
                        made = Some(new.to_vec());
                        break;
                    }
                }
            }
            if let Some(new) = made {
                next.extend(new.into_iter().filter(|&x| m.min_angle(m.tets[x as usize]) < SLIVER));
            }
        }
        // Those left as they were get another chance after their neighbours changed.
        next.extend(work.iter().copied().filter(|&t| m.alive[t as usize]));
        next.sort_unstable();
        next.dedup();
        if next == work {
            break;
        }
        work = next;
    }
    let out = m.tets.iter().zip(&m.alive).filter(|&(_, &a)| a).map(|(&t, _)| t).collect();
    (out, flips)
}
