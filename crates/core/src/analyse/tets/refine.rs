//! Boundary-conforming Delaunay refinement (Shewchuk's, as TetGen's `-q` does it,
//! with the surface protected by splitting its edges).
//!
//! The tetrahedralization grows one point at a time ([`Incremental`]), in two phases.
//!
//! Recovery (the conforming tetrahedra): a surface triangle (subface) that is not a
//! Delaunay face has its longest edge split at the midpoint (or, in a flat place,
//! flipped): the point lies on the surface, so its shape and volume stay exact. The
//! subfaces the new point destroys are checked again, until every one is a face.
//!
//! Quality (with a bound), which never loses a subface:
//! 1. The tetrahedra new since the last time are labelled inside or outside from
//!    their neighbours (crossing a subface changes side), and the inside ones over
//!    the bound are queued.
//! 2. A queued tetrahedron's circumcentre is inserted only when its conflict zone
//!    holds no subface (one would be destroyed: then the centre would also be on the
//!    other side of the surface) and the centre encroaches none (lies strictly inside
//!    its diametral sphere); otherwise those subfaces are split instead (their
//!    longest edge at the midpoint) and the tetrahedron tried again later.
//! 3. A subface split is protected: it is made only when the midpoint's conflict
//!    zone destroys no other subface and keeps the edges the four halves need (so
//!    every subface stays a Delaunay face, checked before the point is added), and
//!    only on edges at least [`SPLIT_FLOOR`] times the input triangle's shortest
//!    edge. A subface an apex of its tetrahedra encroaches after a split is split
//!    the same way.
//! 4. A tetrahedron whose centre is refused and none of whose encroached subfaces
//!    may be split is given up: marked once and never queued again (the inside
//!    tetrahedra over the bound at the end are counted: [`Refined::unrefined`]).
//!
//! A subface is destroyed exactly when both its tetrahedra are in a conflict zone,
//! and a new triangle `x m z` through the added point `m` is a face exactly when
//! edge `x z` is on the zone's boundary, so the checks are exact and the surface
//! stays a union of Delaunay faces. The refinement ends: surface splits are bounded
//! by the floor, every added point by [`super::TetOptions::max_added`] (at the bound
//! it stops and says so).

use super::surface::{NONE, Surface, edge_key};
use super::{QualityBound, dihedral_range, radius_edge};
use crate::geom::DVec3;
use crate::reconstruct::delaunay3::{Incremental, Refused, Tetrahedralization, circumcenter};
use std::collections::{BTreeSet, VecDeque};

const OUTSIDE: u8 = 0;
const INSIDE: u8 = 1;
const UNKNOWN: u8 = 2;
const INF: u32 = Tetrahedralization::INFINITE;

/// The shortest edge a quality split may halve, as a fraction of the shortest edge of
/// the input triangle it lies in: near sharp creases, points on one side encroach
/// the other side without end; below this the tetrahedra there are left as they are.
pub const SPLIT_FLOOR: f64 = 0.25;

/// Four surface points whose tetrahedron's volume (times 6) is under this times the
/// cube of their longest distance are flat: their two triangles may be flipped.
const FLAT: f64 = 1e-12;

/// Midpoint splits a repair after a quality split may add to get lost subfaces back.
const REPAIR_SPLITS: usize = 8;

/// Flips and splits a repair may make in all.
const REPAIR_STEPS: usize = 64;

/// What became of a subface split.
enum Split {
    Made,
    /// The midpoint is already a vertex.
    Repeats,
    /// Not made: it would have lost a subface.
    Loses,
}

/// What the refinement made.
pub struct Refined {
    pub dt: Tetrahedralization,
    pub surface: Vec<[u32; 3]>,
    /// Points added on the surface and inside.
    pub on_surface: usize,
    pub inside: usize,
    /// Circumcentres left out for encroaching the surface.
    pub rejected: usize,
    /// The quality bound stopped at `budget` points.
    pub bound_reached: bool,
    /// Subfaces that are still not Delaunay faces (recovery ran out of points).
    pub missing: Vec<[u32; 3]>,
    /// The input triangle each subface lies in.
    pub origin: Vec<u32>,
    /// Inside tetrahedra over the bound at the end (given up: their centre encroaches
    /// subfaces that may not be split; or left when the bound on points stopped it).
    pub unrefined: usize,
}

/// A change of the tetrahedralization, as [`Journal`] replays it.
enum Op {
    Search(DVec3, u32),
    Commit,
    Discard,
}

/// Undo of a trial split without a copy of the tetrahedralization per trial: a copy
/// (`base`) lags behind it, and the operations since are logged. A trial first brings
/// the copy up to date by replaying the log (the insertion is deterministic, so it
/// ends in the very same state); a failed trial takes the copy back. A copy is made
/// only after a failed trial (the first time, and once the copy was taken back).
#[derive(Default)]
struct Journal {
    base: Option<Incremental>,
    log: Vec<Op>,
}

/// The Refiner's own state a trial split changes, to put it back.
struct Trial {
    on_surface: usize,
    added_surface: usize,
    label_len: usize,
    /// Labels overwritten (slot, old label), oldest first.
    labels: Vec<(u32, u8)>,
    unlabelled: usize,
    subq: usize,
    flipped: usize,
}

struct Refiner {
    dt: Incremental,
    journal: Journal,
    trial: Option<Trial>,
    surf: Surface,
    label: Vec<u8>,
    on_surface: Vec<bool>,
    subq: VecDeque<(u32, bool)>,
    tetq: VecDeque<(u32, [u32; 4])>,
    unlabelled: Vec<u32>,
    bound: Option<QualityBound>,
    /// Points quality may still add.
    budget: usize,
    /// Points the recovery of missing subfaces may still add.
    recovery: usize,
    added_surface: usize,
    added_inside: usize,
    rejected: usize,
    /// Tetrahedra given up on (sorted corners): never queued again.
    given_up: BTreeSet<[u32; 4]>,
    /// Corners of the coplanar flips since the last relabelling.
    flipped: Vec<u32>,
    bound_reached: bool,
    /// Recovery is done: every subface is a face and each split is protected.
    quality: bool,
    mark: Vec<u32>,
    stamp: u32,
    star: Vec<u32>,
}

/// Refine the Delaunay tetrahedralization `dt` of the surface `tris`' vertices.
pub fn refine(
    dt: Tetrahedralization,
    tris: Vec<[u32; 3]>,
    bound: Option<QualityBound>,
    budget: usize,
) -> Refined {
    let n = dt.points().len();
    let recovery = 16 * tris.len() + 1024;
    let mut on_surface = vec![false; n];
    for f in &tris {
        for &v in f {
            on_surface[v as usize] = true;
        }
    }
    let dt = Incremental::new(dt);
    let slots = dt.slots();
    let mut label = vec![UNKNOWN; slots];
    let mut unlabelled = Vec::with_capacity(slots);
    for t in 0..slots as u32 {
        match dt.tet(t) {
            Some(v) if v.contains(&INF) => label[t as usize] = OUTSIDE,
            Some(_) => unlabelled.push(t),
            None => {}
        }
    }
    let subq = (0..tris.len() as u32).map(|t| (t, false)).collect();
    let mut surf = Surface::new(tris);
    surf.floor = surf
        .tris
        .iter()
        .map(|f| {
            let [a, b, c] = f.map(|i| dt.point(i));
            SPLIT_FLOOR * a.distance(b).min(b.distance(c)).min(c.distance(a))
        })
        .collect();
    let mut r = Refiner {
        dt,
        journal: Journal::default(),
        trial: None,
        surf,
        label,
        on_surface,
        subq,
        tetq: VecDeque::new(),
        unlabelled,
        bound,
        budget,
        recovery,
        added_surface: 0,
        added_inside: 0,
        rejected: 0,
        given_up: BTreeSet::new(),
        flipped: Vec::new(),
        bound_reached: false,
        quality: false,
        mark: Vec::new(),
        stamp: 0,
        star: Vec::new(),
    };
    r.run();
    let unrefined = r.over_bound();
    let mut missing = Vec::new();
    for t in 0..r.surf.tris.len() {
        let f = r.surf.tris[t];
        if r.find_face(f).is_none() {
            missing.push(f);
        }
    }
    Refined {
        on_surface: r.added_surface,
        inside: r.added_inside,
        rejected: r.rejected,
        bound_reached: r.bound_reached,
        missing,
        unrefined,
        origin: std::mem::take(&mut r.surf.origin),
        surface: std::mem::take(&mut r.surf.tris),
        dt: r.dt.finish(),
    }
}

impl Refiner {
    fn run(&mut self) {
        while let Some((t, force)) = self.subq.pop_front() {
            self.check_subface(t, force);
        }
        // Without a bound, or with subfaces the recovery could not make faces (the
        // labels need them all), there is nothing more to do.
        if self.bound.is_none() || self.recovery == 0 {
            return;
        }
        self.quality = true;
        loop {
            while let Some((t, force)) = self.subq.pop_front() {
                self.check_subface(t, force);
            }
            self.propagate();
            let Some((t, v)) = self.tetq.pop_front() else { break };
            self.refine_tet(t, v);
        }
    }

    /// Search for point `p` from `start` ([`Incremental::search`]), logged.
    fn search(&mut self, p: DVec3, start: u32) -> Result<(), Refused> {
        if self.journal.base.is_some() {
            self.journal.log.push(Op::Search(p, start));
        }
        self.dt.search(p, start)
    }

    /// Add the point searched for, logged.
    fn commit(&mut self) -> u32 {
        if self.journal.base.is_some() {
            self.journal.log.push(Op::Commit);
        }
        self.dt.commit()
    }

    /// Forget the point searched for, logged.
    fn discard(&mut self) {
        if self.journal.base.is_some() {
            self.journal.log.push(Op::Discard);
        }
        self.dt.discard();
    }

    /// Start a trial split: bring the copy of the tetrahedralization up to date and
    /// record what the trial changes.
    fn begin_trial(&mut self) {
        let j = &mut self.journal;
        match &mut j.base {
            None => j.base = Some(self.dt.clone()),
            Some(base) => {
                for op in j.log.drain(..) {
                    match op {
                        Op::Search(p, start) => {
                            let _ = base.search(p, start);
                        }
                        Op::Commit => {
                            base.commit();
                        }
                        Op::Discard => base.discard(),
                    }
                }
            }
        }
        self.surf.begin();
        self.trial = Some(Trial {
            on_surface: self.on_surface.len(),
            added_surface: self.added_surface,
            label_len: self.label.len(),
            labels: Vec::new(),
            unlabelled: self.unlabelled.len(),
            subq: self.subq.len(),
            flipped: self.flipped.len(),
        });
    }

    /// The trial split stays.
    fn keep(&mut self) {
        self.trial = None;
        self.surf.keep();
    }

    /// Undo the trial split: everything as before [`Self::begin_trial`].
    fn rollback(&mut self) {
        let Some(t) = self.trial.take() else { return };
        if let Some(base) = self.journal.base.take() {
            self.dt = base;
        }
        self.journal.log.clear();
        self.surf.rollback();
        for (slot, l) in t.labels.into_iter().rev() {
            self.label[slot as usize] = l;
        }
        self.label.truncate(t.label_len);
        self.on_surface.truncate(t.on_surface);
        self.added_surface = t.added_surface;
        self.unlabelled.truncate(t.unlabelled);
        self.subq.truncate(t.subq);
        self.flipped.truncate(t.flipped);
    }

    /// The inside tetrahedra over the bound.
    fn over_bound(&self) -> usize {
        if self.bound.is_none() || !self.quality {
            return 0;
        }
        (0..self.dt.slots() as u32)
            .filter(|&t| self.label[t as usize] == INSIDE)
            .filter_map(|t| self.dt.tet(t))
            .filter(|v| !v.contains(&INF) && self.is_bad(*v))
            .count()
    }

    fn sorted(mut v: [u32; 4]) -> [u32; 4] {
        v.sort_unstable();
        v
    }

    fn point(&self, v: u32) -> DVec3 {
        self.dt.point(v)
    }

    fn is_bad(&self, v: [u32; 4]) -> bool {
        let Some(b) = self.bound else { return false };
        let p = v.map(|i| self.point(i));
        radius_edge(p) > b.radius_edge || (b.min_dihedral > 0.0 && dihedral_range(p).0 < b.min_dihedral)
    }

    /// The subface with corners `face`, if the three are surface vertices and it is one.
    fn subface(&self, face: [u32; 3]) -> Option<u32> {
        if face.iter().any(|&x| x == INF || !self.on_surface[x as usize]) {
            return None;
        }
        self.surf.face(face)
    }

    /// Face `g` of tetrahedron `v` (the corners but `g`'s).
    fn face_of(v: [u32; 4], g: usize) -> [u32; 3] {
        [v[(g + 1) & 3], v[(g + 2) & 3], v[(g + 3) & 3]]
    }

    /// The tetrahedron and face index holding triangle `f`, by a search of the star
    /// of its first corner.
    fn find_face(&mut self, f: [u32; 3]) -> Option<(u32, usize)> {
        let start = self.dt.vertex_tet(f[0])?;
        if self.mark.len() < self.dt.slots() {
            self.mark.resize(self.dt.slots() * 2, 0);
        }
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.mark.fill(0);
            self.stamp = 1;
        }
        self.star.clear();
        self.star.push(start);
        self.mark[start as usize] = self.stamp;
        let mut i = 0;
        while i < self.star.len() {
            let t = self.star[i];
            i += 1;
            let v = self.dt.tet(t)?;
            if v.contains(&f[1]) && v.contains(&f[2]) {
                let k = (0..4).find(|&k| !f.contains(&v[k]))?;
                return Some((t, k));
            }
            for g in 0..4 {
                if v[g] == f[0] {
                    continue;
                }
                let n = self.dt.neighbour(t, g);
                if self.mark[n as usize] != self.stamp {
                    self.mark[n as usize] = self.stamp;
                    self.star.push(n);
                }
            }
        }
        None
    }

    /// Whether point `p` lies strictly inside the diametral sphere of triangle `f`.
    fn encroaches(&self, p: DVec3, f: [u32; 3]) -> bool {
        let [a, b, c] = f.map(|i| self.point(i));
        let (ab, ac) = (b - a, c - a);
        let n = ab.cross(ac);
        let d = 2.0 * n.length_squared();
        if d <= 0.0 {
            return false;
        }
        let cc = a + (n.cross(ab) * ac.length_squared() + ac.cross(n) * ab.length_squared()) / d;
        let r2 = cc.distance_squared(a);
        p.distance_squared(cc) < r2 * (1.0 - 1e-10)
    }

    fn check_subface(&mut self, t: u32, force: bool) {
        let f = self.surf.tris[t as usize];
        match self.find_face(f) {
            // Never in the quality phase: its splits keep every subface (then the
            // subface is reported missing).
            None if self.quality => {}
            None => {
                if self.flip_coplanar(t, f) || self.recovery == 0 {
                    return;
                }
                self.recovery -= 1;
                if !matches!(self.split_longest(f, false), Split::Made) {
                    // The midpoint repeats a vertex: nothing smaller can be made here.
                    self.recovery = 0;
                }
            }
            Some((tet, k)) => {
                if self.quality && (force || self.encroached(f, tet, k)) {
                    self.split_protected(t);
                }
            }
        }
    }

    /// Split subface `t`'s longest edge if it is at least the floor and the split
    /// keeps every subface (for quality: it costs a point of the budget).
    fn split_protected(&mut self, t: u32) -> bool {
        if self.budget == 0 {
            self.stop();
            return false;
        }
        let f = self.surf.tris[t as usize];
        let p = f.map(|i| self.point(i));
        let longest = (0..3).map(|i| p[i].distance(p[(i + 1) % 3])).fold(0.0, f64::max);
        if longest < self.surf.floor[t as usize] {
            return false;
        }
        match self.split_longest(f, true) {
            Split::Made => {}
            Split::Repeats => return false,
            Split::Loses => {
                // The split loses subfaces (most often a flat stretch of the surface
                // whose triangulation must change around the new point): make it,
                // then get them back by flips and a few more splits, or undo it all.
                self.begin_trial();
                let repaired = match self.split_longest(f, false) {
                    Split::Made => self.repair(),
                    _ => None,
                };
                let Some(flipped) = repaired else {
                    self.rollback();
                    return false;
                };
                self.keep();
                if flipped {
                    self.relabel_flipped();
                }
            }
        }
        self.budget -= 1;
        true
    }

    /// Make every queued subface a face again after a split that lost some, by
    /// coplanar flips and at most [`REPAIR_SPLITS`] midpoint splits. False when that
    /// is not enough (the caller undoes the split); else whether it flipped.
    ///
    /// Every subface was a face before the trial, and the trial queues each one it
    /// destroys or changes, so only those queued since are looked up (in queue order).
    fn repair(&mut self) -> Option<bool> {
        let mut splits = REPAIR_SPLITS;
        let mut flipped = false;
        let from = self.trial.as_ref().map_or(0, |t| t.subq);
        let mut changed: Vec<u32> = Vec::new();
        for _ in 0..REPAIR_STEPS {
            changed.clear();
            changed.extend(self.subq.range(from..).map(|e| e.0));
            changed.sort_unstable();
            changed.dedup();
            let mut missing = None;
            for i in 0..self.subq.len() {
                let s = self.subq[i].0;
                if changed.binary_search(&s).is_err() {
                    continue;
                }
                let f = self.surf.tris[s as usize];
                if self.find_face(f).is_none() {
                    missing = Some((s, f));
                    break;
                }
            }
            let Some((s, f)) = missing else { return Some(flipped) };
            if self.flip_coplanar(s, f) {
                flipped = true;
                continue;
            }
            if splits == 0 || !matches!(self.split_longest(f, false), Split::Made) {
                return None;
            }
            splits -= 1;
        }
        None
    }

    /// Label again the tetrahedra around the coplanar flips since the last time (a
    /// flip moves subfaces past tetrahedra already labelled, flat ones between the
    /// two diagonals, all of them in the stars of the flipped quadrilateral's
    /// corners), from their neighbours, and queue the bad inside ones.
    fn relabel_flipped(&mut self) {
        let mut corners = std::mem::take(&mut self.flipped);
        corners.sort_unstable();
        corners.dedup();
        if self.label.len() < self.dt.slots() {
            self.label.resize(self.dt.slots(), UNKNOWN);
        }
        for v in corners {
            for t in self.star_of(v) {
                match self.dt.tet(t) {
                    Some(w) if w.contains(&INF) => self.label[t as usize] = OUTSIDE,
                    Some(_) if self.label[t as usize] != UNKNOWN => {
                        self.label[t as usize] = UNKNOWN;
                        self.unlabelled.push(t);
                    }
                    _ => {}
                }
            }
        }
        self.propagate();
    }

    /// The tetrahedra with corner `v`.
    fn star_of(&mut self, v: u32) -> Vec<u32> {
        let Some(start) = self.dt.vertex_tet(v) else { return Vec::new() };
        let mut star = vec![start];
        let mut i = 0;
        while i < star.len() {
            let t = star[i];
            i += 1;
            let Some(w) = self.dt.tet(t) else { continue };
            for g in 0..4 {
                if w[g] == v {
                    continue;
                }
                let n = self.dt.neighbour(t, g);
                if !star.contains(&n) {
                    star.push(n);
                }
            }
        }
        star
    }

    /// Whether adding the point searched for (the midpoint of surface edge `a`-`b`)
    /// keeps every subface: its conflict zone destroys none but the two on `a`-`b`,
    /// and the edges from `a` and `b` to their far corners stay (on the zone's
    /// boundary), so the four halves are faces.
    fn keeps_surface(&self, a: u32, b: u32) -> bool {
        let mut edges: Vec<u64> = Vec::with_capacity(3 * self.dt.cavity().len());
        for &c in self.dt.cavity() {
            let Some(v) = self.dt.tet(c) else { continue };
            for g in 0..4 {
                let face = Self::face_of(v, g);
                if self.dt.in_cavity(self.dt.neighbour(c, g)) {
                    if self.subface(face).is_some() && !(face.contains(&a) && face.contains(&b)) {
                        return false;
                    }
                } else {
                    edges.extend((0..3).map(|i| edge_key(face[i], face[(i + 1) % 3])));
                }
            }
        }
        edges.sort_unstable();
        edges.dedup();
        self.surf
            .apexes(a, b)
            .into_iter()
            .all(|z| [a, b].iter().all(|&x| edges.binary_search(&edge_key(x, z)).is_ok()))
    }

    /// Flip an edge of missing subface `t` (corners `f`) shared with a coplanar
    /// triangle when the other diagonal's two triangles are Delaunay faces: the
    /// surface keeps its shape (flat there) and its volume, and needs no new point.
    fn flip_coplanar(&mut self, t: u32, f: [u32; 3]) -> bool {
        for k in 0..3 {
            let (x, y, z) = (f[k], f[(k + 1) % 3], f[(k + 2) % 3]);
            let Some(u) = self.surf.across(t, x, y) else { continue };
            let Some(w) = self.surf.tris[u as usize].into_iter().find(|&v| v != x && v != y) else {
                continue;
            };
            // Flat: exactly, or to rounding (midpoints of edges in a plane are off it
            // by an ulp): the volume changes by at most FLAT times the cube of the edge.
            let [px, py, pz, pw] = [x, y, z, w].map(|v| self.point(v));
            let n = (py - px).cross(pz - px);
            let scale = [py - px, pz - px, pw - px, pw - py, pw - pz]
                .map(DVec3::length)
                .into_iter()
                .fold(0.0, f64::max);
            if n.dot(pw - px).abs() > FLAT * scale * scale * scale {
                continue;
            }
            let (sx, sy) = ((pw - pz).cross(px - pz).dot(n), (pw - pz).cross(py - pz).dot(n));
            if (sx * sy).partial_cmp(&0.0) != Some(std::cmp::Ordering::Less) {
                continue;
            }
            // Lawson's flip (w inside the circle of x, y, z), or the Delaunay faces
            // already have the other diagonal (a tie the perturbation decided).
            if self.encroaches(pw, f)
                || self.find_face([x, w, z]).is_some() && self.find_face([w, y, z]).is_some()
            {
                self.surf.flip(t, u, [x, y, z], w);
                if self.quality {
                    self.flipped.extend([x, y, z, w]);
                }
                self.subq.push_back((t, false));
                self.subq.push_back((u, false));
                return true;
            }
        }
        false
    }

    /// Stop refining for quality (the bound was reached).
    fn stop(&mut self) {
        if self.bound.is_some() {
            self.bound_reached = true;
            self.budget = 0;
            self.tetq.clear();
        }
    }

    /// Whether an apex of the two tetrahedra on face `k` of `tet` (subface `f`)
    /// encroaches `f`.
    fn encroached(&self, f: [u32; 3], tet: u32, k: usize) -> bool {
        let Some(v) = self.dt.tet(tet) else { return false };
        let n = self.dt.neighbour(tet, k);
        let other = self.dt.tet(n).and_then(|w| w.into_iter().find(|x| !f.contains(x)));
        [Some(v[k]), other]
            .into_iter()
            .flatten()
            .any(|apex| apex != INF && self.encroaches(self.point(apex), f))
    }

    /// Split the longest edge of subface `f` at its midpoint, unless the midpoint is
    /// already a vertex or (`protect`) the split would lose a subface.
    fn split_longest(&mut self, f: [u32; 3], protect: bool) -> Split {
        let p = f.map(|i| self.point(i));
        let k = (0..3)
            .max_by(|&i, &j| {
                let li = p[i].distance_squared(p[(i + 1) % 3]);
                let lj = p[j].distance_squared(p[(j + 1) % 3]);
                li.total_cmp(&lj).then(j.cmp(&i))
            })
            .unwrap_or(0);
        let (a, b) = (f[k], f[(k + 1) % 3]);
        let m = (p[k] + p[(k + 1) % 3]) * 0.5;
        let Some(start) = self.dt.vertex_tet(a) else { return Split::Repeats };
        if self.search(m, start).is_err() {
            return Split::Repeats;
        }
        if protect && !self.keeps_surface(a, b) {
            self.discard();
            return Split::Loses;
        }
        let mut recheck = Vec::new();
        for &c in self.dt.cavity() {
            let Some(v) = self.dt.tet(c) else { continue };
            for g in 0..4 {
                if let Some(s) = self.subface(Self::face_of(v, g)) {
                    recheck.push(s);
                }
            }
        }
        let w = self.commit();
        self.on_surface.push(true);
        self.added_surface += 1;
        self.adopt_new(UNKNOWN);
        let around = self.surf.split(a, b, w);
        recheck.sort_unstable();
        recheck.dedup();
        self.subq
            .extend(recheck.into_iter().chain(around.into_iter().filter(|&t| t != NONE)).map(|t| (t, false)));
        Split::Made
    }

    /// Give the last commit's tetrahedra `label` (unknown ones wait for [`Self::propagate`]).
    fn adopt_new(&mut self, label: u8) {
        if self.label.len() < self.dt.slots() {
            self.label.resize(self.dt.slots(), UNKNOWN);
        }
        for i in 0..self.dt.new_tets().len() {
            let t = self.dt.new_tets()[i];
            if let Some(trial) = &mut self.trial {
                trial.labels.push((t, self.label[t as usize]));
            }
            self.label[t as usize] = label;
            if label == UNKNOWN {
                self.unlabelled.push(t);
            } else if label == INSIDE {
                self.queue_if_bad(t);
            }
        }
    }

    fn queue_if_bad(&mut self, t: u32) {
        if let Some(v) = self.dt.tet(t)
            && !v.contains(&INF)
            && self.is_bad(v)
            && !self.given_up.contains(&Self::sorted(v))
        {
            self.tetq.push_back((t, v));
        }
    }

    /// Whether face `g` of `t` is a subface.
    fn wall(&self, v: [u32; 4], g: usize) -> bool {
        self.subface(Self::face_of(v, g)).is_some()
    }

    /// Label the unlabelled tetrahedra from their labelled neighbours (every subface
    /// is a Delaunay face now), and queue the bad inside ones.
    fn propagate(&mut self) {
        if self.unlabelled.is_empty() {
            return;
        }
        let list = std::mem::take(&mut self.unlabelled);
        let mut queue = VecDeque::new();
        for &u in &list {
            let Some(v) = self.dt.tet(u) else { continue };
            if self.label[u as usize] != UNKNOWN {
                continue;
            }
            for g in 0..4 {
                let n = self.dt.neighbour(u, g);
                let l = self.label[n as usize];
                if l != UNKNOWN {
                    self.label[u as usize] = l ^ u8::from(self.wall(v, g));
                    queue.push_back(u);
                    break;
                }
            }
        }
        while let Some(t) = queue.pop_front() {
            let Some(v) = self.dt.tet(t) else { continue };
            for g in 0..4 {
                let n = self.dt.neighbour(t, g);
                if self.label[n as usize] == UNKNOWN {
                    self.label[n as usize] = self.label[t as usize] ^ u8::from(self.wall(v, g));
                    queue.push_back(n);
                }
            }
        }
        for u in list {
            if self.label[u as usize] == INSIDE {
                self.queue_if_bad(u);
            }
        }
    }

    /// Insert the circumcentre of bad tetrahedron `t` (corners `v`, if it still
    /// exists), or split the subfaces it would destroy or encroach.
    fn refine_tet(&mut self, t: u32, v: [u32; 4]) {
        if self.dt.tet(t) != Some(v)
            || self.label[t as usize] != INSIDE
            || self.given_up.contains(&Self::sorted(v))
        {
            return;
        }
        if self.budget == 0 {
            self.stop();
            return;
        }
        let [a, b, c, d] = v.map(|i| self.point(i));
        let centre = circumcenter(a, b, c, d);
        if self.search(centre, t).is_err() {
            return;
        }
        let mut reject = Vec::new();
        for &ct in self.dt.cavity() {
            let Some(cv) = self.dt.tet(ct) else { continue };
            for g in 0..4 {
                let face = Self::face_of(cv, g);
                if let Some(s) = self.subface(face)
                    && (self.dt.in_cavity(self.dt.neighbour(ct, g)) || self.encroaches(centre, face))
                {
                    reject.push(s);
                }
            }
        }
        if !reject.is_empty() {
            self.discard();
            self.rejected += 1;
            reject.sort_unstable();
            reject.dedup();
            let mut split = false;
            for s in reject {
                split |= self.split_protected(s);
            }
            if split {
                self.tetq.push_back((t, v));
            } else {
                // The surface there is as fine as it may get: give this one up.
                self.given_up.insert(Self::sorted(v));
            }
            return;
        }
        debug_assert!(self.dt.cavity().iter().all(|&c| self.label[c as usize] == INSIDE));
        self.commit();
        self.on_surface.push(false);
        self.added_inside += 1;
        self.budget -= 1;
        self.adopt_new(INSIDE);
    }
}
