//! A Delaunay tetrahedralization that keeps growing after it is built: points are
//! added one at a time (Bowyer-Watson, the same [`super::insert`] code the build
//! uses), and a caller may look at a point's conflict zone before deciding to add it
//! (Delaunay refinement rejects points that would destroy a protected face).
//!
//! Vertex numbers are the points' indices: the built tetrahedralization's input
//! indices, then the added points in order. The perturbation keys on them too, so the
//! result depends only on the points and the order they are added in, and
//! [`Incremental::finish`] gives the canonical [`Tetrahedralization`] of the whole.

use super::insert::{self, Geometry, NONE, Scratch, Store, VecStore};
use super::predicates::P;
use super::{Duplicate, Tetrahedralization, finish};
use crate::geom::DVec3;

/// A tetrahedralization open to more points (serial).
#[derive(Clone)]
pub struct Incremental {
    pts: Vec<P>,
    ids: Vec<u32>,
    store: VecStore,
    scratch: Scratch,
    /// A live tetrahedron of each vertex (`NONE` for repeats).
    vtet: Vec<u32>,
    duplicates: Vec<Duplicate>,
    /// A point searched for ([`Incremental::search`]) and not yet added or left out.
    pending: bool,
}

/// Why a point cannot be added.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Refused {
    /// It repeats this vertex.
    Repeats(u32),
    /// A coordinate is not finite.
    NotFinite,
}

impl Incremental {
    /// Open `dt` to more points.
    pub fn new(dt: Tetrahedralization) -> Incremental {
        let Tetrahedralization { points, tets, neighbours, duplicates, .. } = dt;
        let pts: Vec<P> = points.iter().map(|p| p.to_array()).collect();
        let ids: Vec<u32> = (0..pts.len() as u32).collect();
        let store = VecStore {
            tets: tets
                .iter()
                .zip(&neighbours)
                .map(|(v, n)| [v[0], v[1], v[2], v[3], n[0], n[1], n[2], n[3]])
                .collect(),
            ..VecStore::default()
        };
        let mut vtet = vec![NONE; pts.len()];
        for (t, v) in tets.iter().enumerate() {
            for &x in v {
                if x != insert::INF {
                    vtet[x as usize] = t as u32;
                }
            }
        }
        Incremental {
            pts,
            ids,
            store,
            scratch: Scratch::new(0x2545_F491_4F6C_DD1D),
            vtet,
            duplicates,
            pending: false,
        }
    }

    /// Number of points (vertices, repeats, and a point being searched for).
    pub fn len(&self) -> usize {
        self.pts.len()
    }

    /// Whether there are no points (never, once built).
    pub fn is_empty(&self) -> bool {
        self.pts.is_empty()
    }

    /// Point `v`.
    pub fn point(&self, v: u32) -> DVec3 {
        DVec3::from_array(self.pts[v as usize])
    }

    /// One more than the largest tetrahedron slot in use.
    pub fn slots(&self) -> usize {
        self.store.slots()
    }

    /// Corners of the tetrahedron in slot `t` (the infinite vertex is
    /// [`Tetrahedralization::INFINITE`]), or `None` for a free slot.
    pub fn tet(&self, t: u32) -> Option<[u32; 4]> {
        let r = self.store.tets.get(t as usize)?;
        if insert::is_free(r) { None } else { Some(self.store.verts(t)) }
    }

    /// The tetrahedron across face `f` (opposite corner `f`) of `t`.
    pub fn neighbour(&self, t: u32, f: usize) -> u32 {
        self.store.nbr(t, f)
    }

    /// A live tetrahedron with corner `v`, or `None` when `v` is not a vertex.
    pub fn vertex_tet(&self, v: u32) -> Option<u32> {
        self.vtet.get(v as usize).copied().filter(|&t| t != NONE)
    }

    /// Find the conflict zone of `p` (the tetrahedra whose circumsphere holds it),
    /// walking from the live tetrahedron `start`. Nothing changes until
    /// [`Incremental::commit`]; [`Incremental::discard`] forgets the point.
    ///
    /// # Errors
    /// `p` repeats a vertex or is not finite (nothing pending then).
    pub fn search(&mut self, p: DVec3, start: u32) -> Result<(), Refused> {
        debug_assert!(!self.pending, "search before the last point was committed or discarded");
        if !p.is_finite() {
            return Err(Refused::NotFinite);
        }
        let v = self.pts.len() as u32;
        self.pts.push(p.to_array());
        self.ids.push(v);
        let Incremental { pts, ids, store, scratch, .. } = self;
        let g = Geometry { pts: pts.as_slice(), ids: ids.as_slice() };
        match insert::conflict_zone(store, scratch, &g, v, start) {
            Ok(()) => {
                self.pending = true;
                Ok(())
            }
            Err(o) => {
                self.pts.pop();
                self.ids.pop();
                match o {
                    insert::Outcome::Duplicate(w) => Err(Refused::Repeats(w)),
                    // The serial store never locks and always has room.
                    _ => Err(Refused::NotFinite),
                }
            }
        }
    }

    /// The tetrahedra of the last conflict zone.
    pub fn cavity(&self) -> &[u32] {
        self.scratch.cavity()
    }

    /// Whether `t` is in the last conflict zone.
    pub fn in_cavity(&self, t: u32) -> bool {
        self.scratch.in_cavity(t)
    }

    /// Add the point searched for; returns its vertex number. The new tetrahedra are
    /// [`Incremental::new_tets`].
    pub fn commit(&mut self) -> u32 {
        debug_assert!(self.pending, "commit without a search");
        self.pending = false;
        let v = (self.pts.len() - 1) as u32;
        let Incremental { pts, ids, store, scratch, .. } = self;
        let g = Geometry { pts: pts.as_slice(), ids: ids.as_slice() };
        insert::fill(store, scratch, &g, v, None);
        self.vtet.push(NONE);
        for &t in self.scratch.new_tets() {
            for x in self.store.verts(t) {
                if x != insert::INF {
                    self.vtet[x as usize] = t;
                }
            }
        }
        v
    }

    /// Forget the point searched for.
    pub fn discard(&mut self) {
        if std::mem::take(&mut self.pending) {
            self.pts.pop();
            self.ids.pop();
            self.store.release();
        }
    }

    /// The tetrahedra the last commit made.
    pub fn new_tets(&self) -> &[u32] {
        self.scratch.new_tets()
    }

    /// Add `p` from `start` at once.
    ///
    /// # Errors
    /// `p` repeats a vertex or is not finite.
    pub fn insert(&mut self, p: DVec3, start: u32) -> Result<u32, Refused> {
        self.search(p, start)?;
        Ok(self.commit())
    }

    /// The tetrahedralization of every point, in canonical form.
    pub fn finish(mut self) -> Tetrahedralization {
        self.discard();
        let points: Vec<DVec3> = self.pts.iter().map(|p| DVec3::from_array(*p)).collect();
        finish(&points, &self.ids, self.store.tets.as_slice(), self.duplicates)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;
    use crate::reconstruct::delaunay3::{Delaunay3Options, delaunay3};

    fn cloud(n: usize, seed: u64) -> Vec<DVec3> {
        let mut s = seed;
        let mut r = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n).map(|_| DVec3::new(r(), r(), r())).collect()
    }

    /// Points added one by one give the tetrahedralization of all of them at once.
    #[test]
    fn growing_equals_building_at_once() {
        let all = cloud(600, 7);
        let (first, rest) = all.split_at(200);
        let mut inc = Incremental::new(delaunay3(first, &Delaunay3Options::default()).unwrap());
        for &p in rest {
            let start = inc.vertex_tet(0).unwrap();
            inc.insert(p, start).unwrap();
        }
        let grown = inc.finish();
        assert!(grown.sanity_check().is_empty(), "{:?}", grown.sanity_check());
        let at_once = delaunay3(&all, &Delaunay3Options::default()).unwrap();
        let set = |dt: &Tetrahedralization| {
            let mut v: Vec<[u32; 4]> = dt.tets().to_vec();
            v.sort_unstable();
            v
        };
        assert_eq!(set(&grown), set(&at_once));
    }

    #[test]
    fn a_discarded_point_changes_nothing_and_repeats_are_refused() {
        let pts = cloud(100, 3);
        let dt = delaunay3(&pts, &Delaunay3Options::default()).unwrap();
        let mut inc = Incremental::new(dt.clone());
        let start = inc.vertex_tet(5).unwrap();
        inc.search(DVec3::splat(0.5), start).unwrap();
        assert!(!inc.cavity().is_empty());
        inc.discard();
        assert_eq!(inc.insert(pts[7], start), Err(Refused::Repeats(7)));
        let mut a: Vec<[u32; 4]> = inc.finish().tets().to_vec();
        let mut b: Vec<[u32; 4]> = dt.tets().to_vec();
        a.sort_unstable();
        b.sort_unstable();
        assert_eq!(a, b);
    }
}
