//! Incremental insertion (Bowyer-Watson): walk to the point, grow its conflict zone
//! (the tetrahedra whose circumsphere holds it), replace the zone by the star of the
//! point on the zone's boundary. Written once over a [`Store`], so the same code runs
//! serially on plain vectors and in parallel on shared atomics with per-tet locks.

use super::predicates::{P, in_circle_coplanar_sos, insphere, insphere_sos, orient};

/// The vertex at infinity: every hull facet has a tetrahedron joining it to this.
pub const INF: u32 = u32::MAX;

/// No tetrahedron.
pub const NONE: u32 = u32::MAX;

/// Face `i` of tetrahedron (v0, v1, v2, v3) is opposite `vi`; its corners listed so the
/// face is counter-clockwise seen from outside the tetrahedron.
pub const FACES: [[usize; 3]; 4] = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];

/// Storage of the tetrahedra: plain vectors (serial) or shared atomics (parallel).
pub trait Store {
    /// Corners of `t`.
    fn verts(&self, t: u32) -> [u32; 4];
    /// Neighbour of `t` across face `f`.
    fn nbr(&self, t: u32, f: usize) -> u32;
    /// Write a whole tetrahedron.
    fn write(&mut self, t: u32, v: [u32; 4], n: [u32; 4]);
    /// Set one neighbour.
    fn set_nbr(&mut self, t: u32, f: usize, n: u32);
    /// Lock `t` for this insertion; false when another thread holds it.
    fn acquire(&mut self, t: u32) -> bool;
    /// Unlock what this insertion locked (freed tetrahedra stay with their thread).
    fn release(&mut self);
    /// Unlock everything this insertion locked but the most recent (a walk's step).
    fn release_all_but_last(&mut self);
    /// Make sure `count` slots can be taken; false when there is no room.
    fn reserve(&mut self, count: usize) -> bool;
    /// A slot for a new tetrahedron (after `reserve`), locked by this insertion.
    fn take(&mut self) -> u32;
    /// Give back the slot of a deleted tetrahedron.
    fn free(&mut self, t: u32);
    /// One more than the largest slot index in use (for scratch arrays).
    fn slots(&self) -> usize;
}

/// The serial store: per slot the four corners then the four neighbours (one
/// 32-byte record, so a step of a walk or of the conflict search reads one line).
#[derive(Clone, Default)]
pub struct VecStore {
    /// Corners (0..4) and neighbours (4..8) per slot; a free slot has all corners `NONE`.
    pub tets: Vec<[u32; 8]>,
    /// Free slots.
    pub free: Vec<u32>,
}

/// Whether a stored record is a free slot.
#[inline]
pub fn is_free(r: &[u32; 8]) -> bool {
    r[0] == NONE && r[1] == NONE
}

impl Store for VecStore {
    #[inline]
    fn verts(&self, t: u32) -> [u32; 4] {
        let r = &self.tets[t as usize];
        [r[0], r[1], r[2], r[3]]
    }
    #[inline]
    fn nbr(&self, t: u32, f: usize) -> u32 {
        self.tets[t as usize][4 + f]
    }
    #[inline]
    fn write(&mut self, t: u32, v: [u32; 4], n: [u32; 4]) {
        self.tets[t as usize] = [v[0], v[1], v[2], v[3], n[0], n[1], n[2], n[3]];
    }
    #[inline]
    fn set_nbr(&mut self, t: u32, f: usize, n: u32) {
        self.tets[t as usize][4 + f] = n;
    }
    #[inline]
    fn acquire(&mut self, _t: u32) -> bool {
        true
    }
    #[inline]
    fn release(&mut self) {}
    #[inline]
    fn release_all_but_last(&mut self) {}
    #[inline]
    fn reserve(&mut self, _count: usize) -> bool {
        true
    }
    #[inline]
    fn take(&mut self) -> u32 {
        match self.free.pop() {
            Some(t) => t,
            None => {
                self.tets.push([NONE; 8]);
                (self.tets.len() - 1) as u32
            }
        }
    }
    #[inline]
    fn free(&mut self, t: u32) {
        let r = &mut self.tets[t as usize];
        r[0] = NONE;
        r[1] = NONE;
        self.free.push(t);
    }
    fn slots(&self) -> usize {
        self.tets.len()
    }
}

/// Why an insertion did not happen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Inserted; a new tetrahedron to start the next walk from.
    Inserted(u32),
    /// The point repeats this vertex (not inserted).
    Duplicate(u32),
    /// Another thread holds a tetrahedron the insertion needs (nothing changed).
    Locked,
    /// The store has no room (nothing changed).
    NoRoom,
}

/// One boundary facet of the conflict zone: conflict tet `c`, its face `f`.
#[derive(Clone, Copy)]
struct Facet {
    c: u32,
    f: u8,
}

/// Per-thread scratch: marks, stacks, the edge table that links the new star.
#[derive(Clone)]
pub struct Scratch {
    mark: Vec<u32>,
    stamp: u32,
    stack: Vec<u32>,
    cavity: Vec<u32>,
    boundary: Vec<Facet>,
    new_tets: Vec<u32>,
    /// Edge table: key, new tet, its face, stamp of the insertion that wrote it.
    table: Vec<(u64, u32, u32, u32)>,
    rng: u64,
    /// Walk steps taken (for statistics).
    pub steps: u64,
    /// Conflict tests and cavity tetrahedra (for statistics).
    pub tests: u64,
    /// Tetrahedra deleted.
    pub deleted: u64,
}

impl Scratch {
    /// Fresh scratch for a walk seeded by `seed`.
    pub fn new(seed: u64) -> Scratch {
        Scratch {
            mark: Vec::new(),
            stamp: 0,
            stack: Vec::new(),
            cavity: Vec::new(),
            boundary: Vec::new(),
            new_tets: Vec::new(),
            table: Vec::new(),
            rng: seed | 1,
            steps: 0,
            tests: 0,
            deleted: 0,
        }
    }

    /// The tetrahedra of the last conflict zone (deleted once it is filled).
    pub fn cavity(&self) -> &[u32] {
        &self.cavity
    }

    /// The tetrahedra the last insertion made, one per facet of the conflict zone's boundary.
    pub fn new_tets(&self) -> &[u32] {
        &self.new_tets
    }

    /// Whether `t` is in the last conflict zone (valid until the next search).
    pub fn in_cavity(&self, t: u32) -> bool {
        self.mark.get(t as usize) == Some(&(2 * self.stamp))
    }

    #[inline]
    fn rand4(&mut self) -> usize {
        // xorshift64
        self.rng ^= self.rng << 13;
        self.rng ^= self.rng >> 7;
        self.rng ^= self.rng << 17;
        (self.rng >> 33) as usize & 3
    }
}

/// The points and their perturbation keys, shared read-only by every thread.
pub struct Geometry<'a> {
    /// Coordinates, by internal vertex index.
    pub pts: &'a [P],
    /// Global index of each internal vertex (the perturbation order).
    pub ids: &'a [u32],
}

impl Geometry<'_> {
    #[inline]
    fn p(&self, v: u32) -> &P {
        &self.pts[v as usize]
    }

    /// Whether point `v` conflicts with tetrahedron `tv` (its circumsphere holds the
    /// point; for a hull tetrahedron, the point sees the hull facet), perturbed.
    #[inline(always)]
    pub fn conflict(&self, tv: [u32; 4], v: u32) -> bool {
        let p = self.p(v);
        if let Some(i) = tv.iter().position(|&x| x == INF) {
            let mut q = [p; 4];
            for k in 0..4 {
                if k != i {
                    q[k] = self.p(tv[k]);
                }
            }
            let o = orient(q[0], q[1], q[2], q[3]);
            if o != 0 {
                return o > 0;
            }
            let f = FACES[i];
            let (a, b, c) = (tv[f[0]], tv[f[1]], tv[f[2]]);
            let ids =
                [self.ids[a as usize], self.ids[b as usize], self.ids[c as usize], self.ids[v as usize]];
            return in_circle_coplanar_sos(self.p(a), self.p(b), self.p(c), p, ids);
        }
        let pts = [self.p(tv[0]), self.p(tv[1]), self.p(tv[2]), self.p(tv[3]), p];
        let o = insphere(pts[0], pts[1], pts[2], pts[3], pts[4]);
        if o != 0 {
            return o > 0;
        }
        let ids = [
            self.ids[tv[0] as usize],
            self.ids[tv[1] as usize],
            self.ids[tv[2] as usize],
            self.ids[tv[3] as usize],
            self.ids[v as usize],
        ];
        insphere_sos(pts, ids) > 0
    }

    /// Orientation of `tv` with corner `f` replaced by point `v` (no corner infinite).
    #[inline]
    fn orient_with(&self, tv: [u32; 4], f: usize, v: u32) -> i32 {
        let mut q = [self.p(v); 4];
        for k in 0..4 {
            if k != f {
                q[k] = self.p(tv[k]);
            }
        }
        orient(q[0], q[1], q[2], q[3])
    }
}

/// Walk from `start` to a tetrahedron in conflict with point `v`: one that holds it,
/// or a hull tetrahedron whose facet it sees. Locks the tetrahedra it passes, hand
/// over hand (locking the next before letting go of the last keeps the next alive).
/// `Err(Outcome)` for a repeated point or a lock held elsewhere.
fn locate<S: Store>(
    store: &mut S,
    s: &mut Scratch,
    g: &Geometry,
    v: u32,
    start: u32,
) -> Result<u32, Outcome> {
    let mut t = start;
    if !store.acquire(t) {
        store.release();
        return Err(Outcome::Locked);
    }
    let mut prev = NONE;
    loop {
        s.steps += 1;
        let tv = store.verts(t);
        let next = if let Some(i) = tv.iter().position(|&x| x == INF) {
            // Outside the hull: done if the point sees this facet, else step inside.
            if g.conflict(tv, v) {
                return Ok(t);
            }
            store.nbr(t, i)
        } else {
            let r = s.rand4();
            let mut next = NONE;
            for k in 0..4 {
                let f = (r + k) & 3;
                let n = store.nbr(t, f);
                if n != prev && g.orient_with(tv, f, v) < 0 {
                    next = n;
                    break;
                }
            }
            if next == NONE {
                // In t (or on its border): a repeated point sits on a corner.
                let p = g.pts[v as usize];
                if let Some(&w) = tv.iter().find(|&&w| g.pts[w as usize] == p) {
                    store.release();
                    return Err(Outcome::Duplicate(w));
                }
                return Ok(t);
            }
            next
        };
        if !store.acquire(next) {
            store.release();
            return Err(Outcome::Locked);
        }
        store.release_all_but_last();
        prev = t;
        t = next;
    }
}

/// Insert point `v`, starting the walk at `start` (a live tetrahedron).
pub fn insert<S: Store>(
    store: &mut S,
    s: &mut Scratch,
    g: &Geometry,
    v: u32,
    start: u32,
    next: Option<&P>,
) -> Outcome {
    if let Err(o) = conflict_zone(store, s, g, v, start) {
        return o;
    }
    fill(store, s, g, v, next)
}

/// The conflict zone of point `v` (not yet a vertex), found from `start`: the
/// tetrahedra it would delete go to [`Scratch::cavity`]. Nothing changes; follow with [`fill`] to insert, or with
/// `store.release()` to leave the point out. `Err` for a repeated point or a lock
/// held elsewhere (nothing held then).
pub fn conflict_zone<S: Store>(
    store: &mut S,
    s: &mut Scratch,
    g: &Geometry,
    v: u32,
    start: u32,
) -> Result<(), Outcome> {
    let t0 = locate(store, s, g, v, start)?;
    // Conflict zone: depth-first from t0, marking conflict (2 stamp) and tested-clear
    // (2 stamp + 1) tetrahedra.
    if s.mark.len() < store.slots() {
        s.mark.resize(store.slots() + store.slots() / 2 + 16, 0);
    }
    s.stamp += 1;
    let inside = 2 * s.stamp;
    let outside = inside + 1;
    s.cavity.clear();
    s.boundary.clear();
    s.stack.clear();
    s.mark[t0 as usize] = inside;
    s.stack.push(t0);
    s.cavity.push(t0);
    while let Some(c) = s.stack.pop() {
        for f in 0..4 {
            let n = store.nbr(c, f);
            let m = s.mark[n as usize];
            if m == inside {
                continue;
            }
            if m != outside {
                if !store.acquire(n) {
                    store.release();
                    return Err(Outcome::Locked);
                }
                s.tests += 1;
                if g.conflict(store.verts(n), v) {
                    s.mark[n as usize] = inside;
                    s.stack.push(n);
                    s.cavity.push(n);
                    continue;
                }
                s.mark[n as usize] = outside;
            }
            s.boundary.push(Facet { c, f: f as u8 });
        }
    }
    Ok(())
}

/// Replace the conflict zone [`conflict_zone`] found for `v` by the star of `v`
/// on its boundary; `next` (the next point, if known) chooses the hint returned.
pub fn fill<S: Store>(store: &mut S, s: &mut Scratch, g: &Geometry, v: u32, next: Option<&P>) -> Outcome {
    if !store.reserve(s.boundary.len()) {
        store.release();
        return Outcome::NoRoom;
    }
    // The new star: one tetrahedron per boundary facet, the conflict tet's corners
    // with the one opposite the facet replaced by v (so the orientation is kept).
    let cap = (s.boundary.len() * 3).next_power_of_two() * 2;
    if s.table.len() < cap {
        s.table.resize(cap, (0, 0, 0, 0));
    }
    let mask = cap - 1;
    let tstamp = s.stamp;
    s.new_tets.clear();
    for b in 0..s.boundary.len() {
        let Facet { c, f } = s.boundary[b];
        let f = f as usize;
        let mut tv = store.verts(c);
        tv[f] = v;
        let out = store.nbr(c, f);
        let nt = store.take();
        if s.mark.len() <= nt as usize {
            s.mark.resize(nt as usize + 1 + store.slots() / 2, 0);
        }
        let mut tn = [NONE; 4];
        tn[f] = out;
        store.write(nt, tv, tn);
        // The outside tet now faces nt where it faced c.
        for k in 0..4 {
            if store.nbr(out, k) == c {
                store.set_nbr(out, k, nt);
                break;
            }
        }
        s.new_tets.push(nt);
        // Link across the three faces through v, keyed by their edge on the boundary.
        for (j, k, l) in OTHER[f] {
            let (a, bb) = (tv[k & 3], tv[l & 3]);
            let key = (u64::from(a.min(bb)) << 32) | u64::from(a.max(bb));
            let mut h = (key.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 32) as usize & mask;
            loop {
                let slot = &mut s.table[h];
                if slot.3 != tstamp {
                    *slot = (key, nt, j as u32, tstamp);
                    break;
                }
                if slot.0 == key {
                    let (other, oj) = (slot.1, slot.2);
                    // Taken: a boundary edge has two facets, never a third.
                    slot.0 = u64::MAX;
                    store.set_nbr(nt, j & 3, other);
                    store.set_nbr(other, oj as usize & 3, nt);
                    break;
                }
                h = (h + 1) & mask;
            }
        }
    }
    // Delete the conflict zone. Marks of reused slots are stale but never equal a
    // later generation's.
    s.deleted += s.cavity.len() as u64;
    for i in 0..s.cavity.len() {
        let c = s.cavity[i];
        store.free(c);
    }
    // Start the next walk from the new tetrahedron whose facet is nearest the next
    // point (the points come in Hilbert order, so it is close).
    let mut hint = s.new_tets[0];
    if let Some(q) = next {
        let mut best = f64::INFINITY;
        for (b, &nt) in s.boundary.iter().zip(&s.new_tets) {
            // One corner of the facet stands for it.
            let x = store.verts(nt)[FACES[b.f as usize & 3][0]];
            if x == INF {
                continue;
            }
            let p = &g.pts[x as usize];
            let d =
                (p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]);
            if d < best {
                best = d;
                hint = nt;
            }
        }
    }
    store.release();
    Outcome::Inserted(hint)
}

/// For a new tetrahedron made on its face `f`: its three faces through the new
/// point as (face, the two corners on the boundary edge).
const OTHER: [[(usize, usize, usize); 3]; 4] = [
    [(1, 2, 3), (2, 1, 3), (3, 1, 2)],
    [(0, 2, 3), (2, 0, 3), (3, 0, 2)],
    [(0, 1, 3), (1, 0, 3), (3, 0, 1)],
    [(0, 1, 2), (1, 0, 2), (2, 0, 1)],
];

/// Insert `vs` in order on one thread, from `hint`: repeats go to `dups`, points
/// refused (locked elsewhere, no room) to `deferred`. Returns the last good hint.
pub fn insert_all<S: Store>(
    store: &mut S,
    s: &mut Scratch,
    g: &Geometry,
    vs: &[u32],
    mut hint: u32,
    dups: &mut Vec<(u32, u32)>,
    deferred: &mut Vec<u32>,
) -> u32 {
    for (i, &v) in vs.iter().enumerate() {
        let next = vs.get(i + 1).map(|&w| &g.pts[w as usize]);
        match insert(store, s, g, v, hint, next) {
            Outcome::Inserted(t) => hint = t,
            Outcome::Duplicate(w) => dups.push((v, w)),
            Outcome::Locked | Outcome::NoRoom => deferred.push(v),
        }
    }
    hint
}

/// The two indices of 0..4 other than `a` and `b`, ordered so that faces line up.
#[inline]
fn other_two(a: usize, b: usize) -> (usize, usize) {
    let mut r = [0usize; 2];
    let mut n = 0;
    for k in 0..4 {
        if k != a && k != b {
            r[n] = k;
            n += 1;
        }
    }
    (r[0], r[1])
}

/// Build the first tetrahedron and its four hull neighbours from four points in
/// general position (`orient(a, b, c, d) != 0`). Returns a live tetrahedron.
pub fn first_tet<S: Store>(store: &mut S, g: &Geometry, quad: [u32; 4]) -> u32 {
    let [a, b, mut c, mut d] = quad;
    if orient(g.p(a), g.p(b), g.p(c), g.p(d)) < 0 {
        std::mem::swap(&mut c, &mut d);
    }
    let fin = [a, b, c, d];
    let mut tets: Vec<[u32; 4]> = vec![fin];
    for i in 0..4 {
        // Replace corner i by the infinite vertex and swap two others: replacing
        // INF by a point beyond face i must give a positive tetrahedron.
        let mut t = fin;
        t[i] = INF;
        let (k, l) = other_two(i, (i + 1) & 3);
        t.swap(k, l);
        tets.push(t);
    }
    let ids: Vec<u32> = (0..5).map(|_| store.take()).collect();
    // Neighbours by matching faces (sorted corner triples).
    let face_key = |t: &[u32; 4], f: usize| {
        let mut k = [t[FACES[f][0]], t[FACES[f][1]], t[FACES[f][2]]];
        k.sort_unstable();
        k
    };
    for (x, tx) in tets.iter().enumerate() {
        let mut n = [NONE; 4];
        for f in 0..4 {
            let key = face_key(tx, f);
            for (y, ty) in tets.iter().enumerate() {
                if y != x && (0..4).any(|h| face_key(ty, h) == key) {
                    n[f] = ids[y];
                }
            }
        }
        store.write(ids[x], *tx, n);
    }
    ids[0]
}
