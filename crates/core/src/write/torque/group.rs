//! One group of brushes as map2dif will read it: the written coordinates, the planes
//! map2dif computes from them, each brush's corners, the pairs of brushes that must
//! not share a piece, and the pieces (layers) that keep them apart, as text.

use super::WORLD_UNIT;
use super::pieces::TBrush;
use super::pieces::{REACH, pull_in};
use super::rules::{self, Eq, Flaw, MAX_LIGHTMAP, Table};
use super::text::{self, Tails, base_axis, worldspawn};
use crate::geom::DVec3;
use crate::solid::Surface;
use crate::write::num::written;

/// How coordinates are written.
#[derive(Clone, Copy, Debug)]
pub struct Quantum {
    /// File units per map unit, per axis.
    pub resolution: DVec3,
    /// Whole numbers (early Torque) or four decimals (TGE 1.5).
    pub integer: bool,
}

impl Quantum {
    /// A file coordinate rounded as it is written, to the very bits map2dif reads back
    /// from the text: its plane of three nearly collinear points can move by more than
    /// [`rules::PRECISION`] when one coordinate is one unit in the last place off.
    #[inline]
    pub fn round(&self, f: DVec3) -> DVec3 {
        if self.integer { f.round() } else { DVec3::new(written(f.x), written(f.y), written(f.z)) }
    }
}

/// The group as map2dif reads it: written points and planes side by side (brush `k`
/// has sides `start[k]..start[k + 1]`), each brush's corners and flaw.
struct Model {
    points: Vec<[DVec3; 3]>,
    eqs: Vec<Eq>,
    /// Per side: its plane as the level has it (before any snap or turn).
    level_eqs: Vec<Eq>,
    /// Per side: its brush.
    brush_of: Vec<u32>,
    start: Vec<usize>,
    flaws: Vec<Option<Flaw>>,
    /// Corners of all brushes, with a bit per side each lies on; brush `k`'s are
    /// `crange[k]` (a brush whose corners are computed again gets a new range).
    cpts: Vec<DVec3>,
    con: Vec<u64>,
    crange: Vec<(u32, u32)>,
    /// Per side: its face's corner sum, count and width as last judged, with the corner
    /// range of its brush then ([`Shape`]).
    shapes: Vec<Shape>,
    /// Per side: which of its points are not corners of the brush (a bit each).
    free: Vec<u8>,
    /// Per side: never drawn (`NULL`), so its plane may change.
    hidden: Vec<bool>,
    q: Quantum,
    /// Largest written coordinate.
    radius: f64,
}

/// A group's sides before an origin is taken off: what [`Model::at`] needs of the
/// level, read once for every origin tried.
struct Scaled {
    /// Per side: its points pulled in ([`pull_in`]) and times the resolution.
    points: Vec<[DVec3; 3]>,
    brush_of: Vec<u32>,
    start: Vec<usize>,
    free: Vec<u8>,
    hidden: Vec<bool>,
    q: Quantum,
}

impl Scaled {
    fn new(brushes: &[TBrush<'_>], group: &[u32], q: Quantum) -> Scaled {
        let sides: usize = group.iter().map(|&i| brushes[i as usize].sides.len()).sum();
        let mut w = Scaled {
            points: Vec::with_capacity(sides),
            brush_of: Vec::with_capacity(sides),
            start: Vec::with_capacity(group.len() + 1),
            free: Vec::with_capacity(sides),
            hidden: Vec::with_capacity(sides),
            q,
        };
        let reach = REACH / q.resolution.max_element();
        for (k, &i) in group.iter().enumerate() {
            w.start.push(w.points.len());
            let b = &brushes[i as usize];
            for (si, s) in b.sides.iter().enumerate() {
                let f = (b.free >> (3 * si.min(20))) & 7;
                let [a, b, c] = pull_in(s.points, f, reach);
                w.points.push([a * q.resolution, b * q.resolution, c * q.resolution]);
                w.brush_of.push(k as u32);
                w.free.push(f as u8);
                w.hidden.push(s.surface != Surface::Visible);
            }
        }
        w.start.push(w.points.len());
        w
    }

    /// The sides' points as written around `origin` (file units), to the bits the text
    /// gives back.
    fn written(&self, origin: DVec3) -> Vec<[DVec3; 3]> {
        let q = self.q;
        self.points
            .iter()
            .map(|p| [q.round(p[0] - origin), q.round(p[1] - origin), q.round(p[2] - origin)])
            .collect()
    }
}

impl Model {
    /// The group written around `origin` (file units): points, map2dif's planes, each
    /// brush's corners (selfClip) and flaw.
    #[cfg(test)]
    fn new(brushes: &[TBrush<'_>], group: &[u32], origin: DVec3, q: Quantum) -> Model {
        Model::at(&Scaled::new(brushes, group, q), origin)
    }

    /// [`Model::new`] of the group's [`Scaled`] sides.
    #[cfg(test)]
    fn at(w: &Scaled, origin: DVec3) -> Model {
        Model::of(w, w.written(origin))
    }

    /// [`Model::at`] of the group's sides as [`Scaled::written`] gives them.
    fn of(w: &Scaled, points: Vec<[DVec3; 3]>) -> Model {
        let q = w.q;
        let n = w.start.len() - 1;
        let mut m = Model {
            points,
            eqs: Vec::with_capacity(w.points.len()),
            level_eqs: Vec::new(),
            brush_of: w.brush_of.clone(),
            start: w.start.clone(),
            flaws: vec![None; n],
            cpts: Vec::with_capacity(n * 6),
            con: Vec::with_capacity(n * 6),
            crange: vec![(0, 0); n],
            shapes: vec![Shape::NONE; w.points.len()],
            free: w.free.clone(),
            hidden: w.hidden.clone(),
            q,
            radius: 1.0,
        };
        for p in &m.points {
            for x in p {
                m.radius = m.radius.max(x.abs().max_element());
            }
        }
        // map2dif's error on a plane, judged out to the group's largest coordinate (a
        // piece's is at most that).
        for s in 0..m.points.len() {
            let e = plane(&m.points[s], m.radius, &mut m.flaws[m.brush_of[s] as usize]);
            m.eqs.push(e);
        }
        m.level_eqs.clone_from(&m.eqs);
        for k in 0..n {
            if m.flaws[k].is_none()
                && let Err(f) = m.recompute(k)
            {
                m.flaws[k] = Some(f);
            }
        }
        m
    }

    /// Brush `k`'s corners from its current planes.
    fn recompute(&mut self, k: usize) -> Result<(), Flaw> {
        let at = self.cpts.len() as u32;
        rules::corners(&self.eqs[self.start[k]..self.start[k + 1]], &mut self.cpts, &mut self.con)?;
        self.crange[k] = (at, self.cpts.len() as u32 - at);
        Ok(())
    }

    /// The corners of side `s`.
    fn face(&self, s: usize) -> impl Iterator<Item = DVec3> + Clone + '_ {
        let k = self.brush_of[s] as usize;
        let bit = 1u64 << (s - self.start[k]);
        let (a, len) = self.crange[k];
        let r = a as usize..(a + len) as usize;
        self.cpts[r.clone()].iter().zip(&self.con[r]).filter(move |(_, m)| *m & bit != 0).map(|(p, _)| *p)
    }

    /// How far the corners of side `s` are from plane `e`, at most.
    fn off(&self, s: usize, e: &Eq) -> f64 {
        self.face(s).map(|p| e.distance(p).abs()).fold(0.0, f64::max)
    }

    /// The corners of side `s` gathered once, to measure against many planes
    /// ([`Corners::off`] is [`Model::off`]).
    fn corners_of(&self, s: usize) -> Corners {
        let mut c = Corners { pts: [DVec3::ZERO; MAX_FACE], len: 0, side: s };
        for p in self.face(s) {
            if c.len == MAX_FACE {
                // More than a sound brush's face has: measured from the brush instead.
                c.len = usize::MAX;
                break;
            }
            c.pts[c.len] = p;
            c.len += 1;
        }
        c
    }

    /// How far the corners of side `s` that are also corners of a drawn side of its
    /// brush are from plane `e`, at most.
    fn off_drawn(&self, s: usize, e: &Eq) -> f64 {
        let k = self.brush_of[s] as usize;
        let mut drawn = 0u64;
        for t in self.start[k]..self.start[k + 1] {
            if !self.hidden[t] {
                drawn |= 1 << (t - self.start[k]);
            }
        }
        let bit = 1u64 << (s - self.start[k]);
        let (a, len) = self.crange[k];
        let r = a as usize..(a + len) as usize;
        self.cpts[r.clone()]
            .iter()
            .zip(&self.con[r])
            .filter(|(_, m)| *m & bit != 0 && *m & drawn != 0)
            .map(|(p, _)| e.distance(*p).abs())
            .fold(0.0, f64::max)
    }

    /// How far the corners of brush `k` on its drawn sides are outside the brush as the
    /// level has it (its sides' first planes), at most.
    fn drawn_outside(&self, k: usize) -> f64 {
        let sides = self.start[k]..self.start[k + 1];
        let mut drawn = 0u64;
        for t in sides.clone() {
            if !self.hidden[t] {
                drawn |= 1 << (t - self.start[k]);
            }
        }
        let (a, len) = self.crange[k];
        let r = a as usize..(a + len) as usize;
        let level = &self.level_eqs[sides];
        self.cpts[r.clone()]
            .iter()
            .zip(&self.con[r])
            .filter(|(_, m)| *m & drawn != 0)
            .map(|(p, _)| level.iter().map(|e| e.distance(*p)).fold(0.0, f64::max))
            .fold(0.0, f64::max)
    }

    /// Write side `s` with `p`, keeping it only if its brush stays sound and, with
    /// `within`, its new corners (or those it shares with a drawn side) stay near a
    /// plane and the corners of its drawn sides within the limit of the brush as the
    /// level has it: a snap or a turn moves the drawn surface by no more than the limit,
    /// even where a corner slides along a nearly parallel neighbour (as the sides of
    /// a merged polygon's runs can meet it).
    fn set_side(&mut self, s: usize, p: [DVec3; 3], within: Option<Within>) -> bool {
        let k = self.brush_of[s] as usize;
        let (old_p, old_e, old_r) = (self.points[s], self.eqs[s], self.crange[k]);
        let mut flaw = None;
        self.points[s] = p;
        self.eqs[s] = plane(&p, self.radius, &mut flaw);
        if flaw.is_none()
            && self.recompute(k).is_ok()
            && within.is_none_or(|w| {
                let off = if w.drawn { self.off_drawn(s, &w.plane) } else { self.off(s, &w.plane) };
                off <= w.limit && self.drawn_outside(k) <= w.limit
            })
        {
            return true;
        }
        self.points[s] = old_p;
        self.eqs[s] = old_e;
        self.crange[k] = old_r;
        false
    }

    /// Change hidden side `s` so it leaves the planes it conflicts with: a side through
    /// an edge of its brush (one point off the corners) turns about that edge by
    /// [`TURN`] (one way, then the other, further each attempt); any other moves
    /// [`SHIFT`] out (or in). Kept only if the brush stays sound.
    fn tweak(&mut self, s: usize, attempt: u32, within: Within) -> bool {
        let old = self.points[s];
        let n = self.eqs[s].n;
        let step = if self.q.integer { 1.0 } else { SHIFT } * f64::from(attempt + 1);
        for sign in [1.0, -1.0] {
            let mut p = old;
            if self.free[s].count_ones() == 1 {
                let f = self.free[s].trailing_zeros() as usize;
                let (mut a, mut b) = (old[(f + 1) % 3], old[(f + 2) % 3]);
                // The same turn for both copies of a shared side, whatever their order.
                if a.to_array() > b.to_array() {
                    std::mem::swap(&mut a, &mut b);
                }
                let axis = (b - a).normalize();
                let v = old[f] - a;
                let (sin, cos) = (TURN * f64::from(attempt + 1) * sign).sin_cos();
                let turned = v * cos + axis.cross(v) * sin + axis * axis.dot(v) * (1.0 - cos);
                p[f] = self.q.round(a + turned);
            } else {
                for x in &mut p {
                    *x = self.q.round(*x + n * (step * sign));
                }
            }
            if self.set_side(s, p, Some(within)) {
                return true;
            }
        }
        false
    }
}

/// A bound on how far a changed side's corners move: at most `limit` off `plane` (the
/// side as the level has it), for all its corners or (`drawn`) those of drawn sides.
#[derive(Clone, Copy)]
struct Within {
    plane: Eq,
    limit: f64,
    drawn: bool,
}

/// A face's corner sum and count and its width ([`sum_count_width`]) as its side was
/// last judged, and the corner range of its brush then: a range is never given to
/// another computation (each starts at the end of all corners so far), so while the
/// brush keeps it the corners, and so these figures, are the same.
#[derive(Clone, Copy)]
struct Shape {
    sum: DVec3,
    count: f64,
    width: f64,
    range: (u32, u32),
}

impl Shape {
    const NONE: Shape = Shape { sum: DVec3::ZERO, count: 0.0, width: 0.0, range: (u32::MAX, 0) };
}

/// A side's corners in file order, at most [`MAX_FACE`] (map2dif's winding limit, which
/// every face of a sound brush keeps); `len` is `usize::MAX` when there were more.
struct Corners {
    pts: [DVec3; MAX_FACE],
    len: usize,
    side: usize,
}

/// Corners [`Corners`] holds: map2dif's `MaxWindingPoints`.
const MAX_FACE: usize = rules::MAX_WINDING;

impl Corners {
    /// [`Model::off`] of its side: how far its corners are from plane `e`, at most.
    #[inline]
    fn off(&self, m: &Model, e: &Eq) -> f64 {
        match self.pts.get(..self.len) {
            Some(pts) => pts.iter().map(|p| e.distance(*p).abs()).fold(0.0, f64::max),
            None => m.off(self.side, e),
        }
    }

    /// [`sum_count_width`] of the face.
    fn sum_count_width(&self, m: &Model) -> (DVec3, f64, f64) {
        match self.pts.get(..self.len) {
            Some(pts) => sum_count_width(pts.iter().copied()),
            None => sum_count_width(m.face(self.side)),
        }
    }
}

/// How far a hidden side through an edge turns to leave a plane it nearly lies on
/// (radians: 10 degrees, beyond map2dif's 8.1-degree merge).
const TURN: f64 = 10.0 * std::f64::consts::PI / 180.0;

/// How far other hidden sides move (file units; 1 in the integer profile).
const SHIFT: f64 = 0.05;

/// Times a hidden side in conflict may be changed.
const TWEAKS: u32 = 3;

/// The sum and count of a face's corners, and a lower bound of its width ([`width_of`]
/// its first 8), in one pass.
fn sum_count_width(face: impl Iterator<Item = DVec3>) -> (DVec3, f64, f64) {
    let mut pts = [DVec3::ZERO; 8];
    let (mut sum, mut count, mut n) = (DVec3::ZERO, 0.0, 0);
    for p in face {
        if n < 8 {
            pts[n] = p;
            n += 1;
        }
        sum += p;
        count += 1.0;
    }
    (sum, count, width_of(&pts[..n]))
}

/// A lower bound of a face's width: twice the area of three of its corners over the
/// largest distance between corners.
fn width_of(pts: &[DVec3]) -> f64 {
    let n = pts.len();
    if n < 3 {
        return 0.0;
    }
    let mut diam2: f64 = 0.0;
    for i in 0..n {
        for j in i + 1..n {
            diam2 = diam2.max(pts[i].distance_squared(pts[j]));
        }
    }
    (pts[1] - pts[0]).cross(pts[2] - pts[0]).length() / diam2.sqrt().max(1e-12)
}

/// What a side meets among the planes already placed.
struct Verdict {
    /// The entry map2dif merges it into, when that is the same plane.
    merged: Option<u32>,
    /// An entry to take the points of (merged nearby, or the same plane in another bucket).
    snap: Option<u32>,
    /// The side owning the entry map2dif merges it into, when that is a nearby plane to
    /// snap onto: a conflict unless the snap is made.
    merge_owner: Option<u32>,
    /// Sides it may not share a piece with.
    conflicts: Vec<u32>,
    /// The side's face as judged.
    shape: Shape,
}

/// The sides map2dif merges into each plane of the table as the same plane (they are
/// not entries of their own). In a piece without the plane's owner, the first of them
/// writes the plane instead, with its own face: a side is judged against those faces too.
struct Merges {
    /// Per entry pair (entries `2i`, `2i + 1`): the last side merged into it.
    head: Vec<u32>,
    /// Per side: the side merged into the same pair before it.
    next: Vec<u32>,
}

impl Merges {
    fn new(sides: usize) -> Merges {
        Merges { head: Vec::new(), next: vec![u32::MAX; sides] }
    }

    /// Side `s` is merged into entry `j`.
    fn add(&mut self, j: u32, s: u32) {
        let pair = (j / 2) as usize;
        if self.head.len() <= pair {
            self.head.resize(pair + 1, u32::MAX);
        }
        self.next[s as usize] = self.head[pair];
        self.head[pair] = s;
    }

    /// The sides merged into entry `j`'s pair.
    fn of(&self, j: u32) -> impl Iterator<Item = u32> + '_ {
        let mut i = self.head.get((j / 2) as usize).copied().unwrap_or(u32::MAX);
        std::iter::from_fn(move || {
            if i == u32::MAX {
                return None;
            }
            let cur = i;
            i = self.next[i as usize];
            Some(cur)
        })
    }
}

/// Judge side `s` against the table (`buckets`: scratch).
fn judge(
    m: &Model,
    table: &Table,
    merges: &Merges,
    s: usize,
    buckets: &mut Vec<u32>,
    snap_max: f64,
) -> Verdict {
    let e = m.eqs[s];
    let mut v =
        Verdict { merged: None, snap: None, merge_owner: None, conflicts: Vec::new(), shape: Shape::NONE };
    let face = m.corners_of(s);
    let (sum, count, w) = face.sum_count_width(m);
    v.shape = Shape { sum, count, width: w, range: m.crange[m.brush_of[s] as usize] };
    let centre = sum / count;
    // A face within ON_PLANE of another plane at every corner: normals within
    // 2 ON_PLANE / width, so offsets within ON_PLANE + that * |centre|.
    let reach = rules::ON_PLANE + 2.0 * rules::ON_PLANE / w.max(1e-6) * centre.length();
    rules::buckets_near(&e, reach.max(rules::PLANE_DIST), buckets);
    let merged = table.lookup(&e);
    let eb = rules::bucket(&e);
    let sure = !rules::bucket_uncertain(&e);
    for &b in buckets.iter() {
        for j in table.chain(b) {
            let q = table.eq(j);
            if e.n.dot(q.n) <= rules::PLANE_DOT {
                continue;
            }
            let (o, _) = table.owner(j);
            let o = o as usize;
            let dd = (e.d - q.d).abs();
            let mergeable = dd < rules::PLANE_DIST;
            if !mergeable && dd > reach + rules::ON_PLANE + (e.n - q.n).length() * m.radius {
                continue;
            }
            let off_s = face.off(m, &q);
            let off_o = m.off(o, &e);
            let same = off_s <= rules::SAME_PLANE && off_o <= rules::SAME_PLANE;
            if Some(j) == merged {
                if same {
                    v.merged = Some(j);
                } else if off_s > rules::IDENTICAL && (rules::SNAP_MIN..=snap_max).contains(&off_s) {
                    v.snap.get_or_insert(j);
                    v.merge_owner = Some(o as u32);
                } else {
                    v.conflicts.push(o as u32);
                }
            } else if same {
                if merged.is_none() && off_s > rules::IDENTICAL {
                    v.snap.get_or_insert(j);
                }
            } else {
                let qb_sure = sure && !rules::bucket_uncertain(&q);
                let may_merge = mergeable && (eb == rules::bucket(&q) || !qb_sure);
                if may_merge || off_s <= rules::ON_PLANE || off_o <= rules::ON_PLANE {
                    v.conflicts.push(o as u32);
                }
            }
            // The sides merged into this plane: where one writes it (its owner in
            // another piece), `s` meets that side's face and plane instead.
            for t in merges.of(j) {
                let qt = m.eqs[t as usize];
                let off_st = face.off(m, &qt);
                let off_ts = m.off(t as usize, &e);
                if off_st <= rules::SAME_PLANE && off_ts <= rules::SAME_PLANE {
                    continue;
                }
                let may_merge = Some(j) == merged
                    || (mergeable && (eb == rules::bucket(&q) || !sure || rules::bucket_uncertain(&q)));
                if may_merge || off_st <= rules::ON_PLANE || off_ts <= rules::ON_PLANE {
                    v.conflicts.push(t);
                }
            }
        }
    }
    v
}

/// Place every side in file order: a side map2dif merges into a slightly different
/// plane, or the same plane map2dif keeps apart, is written with the earlier side's
/// points; a hidden side in conflict turns or moves; the rest are conflicts, returned
/// as brush pairs `(a, b)`, `a < b`, that may not share a piece.
fn place(m: &mut Model) -> Vec<(u32, u32)> {
    let snap_max = rules::SNAP * m.q.resolution.min_element();
    let mut table = Table::default();
    let mut merges = Merges::new(m.points.len());
    let mut buckets = Vec::new();
    let mut pairs = Vec::new();
    for k in 0..m.flaws.len() {
        if m.flaws[k].is_some() {
            continue;
        }
        for s in m.start[k]..m.start[k + 1] {
            let mut tweaks = 0;
            let mut snaps = 0;
            // The side as the level has it: snaps move it by at most `snap_max` in all.
            let first = m.eqs[s];
            loop {
                let mut v = judge(m, &table, &merges, s, &mut buckets, snap_max);
                m.shapes[s] = v.shape;
                // A snap onto another side of the same brush would give it one plane
                // twice (map2dif's disambiguate keeps one): a conflict instead.
                if let Some(j) = v.snap
                    && m.brush_of[table.owner(j).0 as usize] as usize == k
                {
                    v.snap = None;
                    v.conflicts.push(table.owner(j).0);
                }
                if let Some(j) = v.snap
                    && snaps < 2
                {
                    snaps += 1;
                    let (o, negated) = table.owner(j);
                    let p = m.points[o as usize];
                    let p = if negated { [p[0], p[2], p[1]] } else { p };
                    if m.set_side(s, p, Some(Within { plane: first, limit: snap_max, drawn: false })) {
                        continue;
                    }
                }
                // Not snapped: map2dif would still merge it into that nearby plane.
                if let Some(o) = v.merge_owner {
                    v.conflicts.push(o);
                }
                if !v.conflicts.is_empty() && m.hidden[s] && tweaks < TWEAKS {
                    tweaks += 1;
                    if m.tweak(s, tweaks - 1, Within { plane: first, limit: snap_max, drawn: true }) {
                        continue;
                    }
                }
                for &o in &v.conflicts {
                    let other = m.brush_of[o as usize];
                    if other as usize == k {
                        m.flaws[k].get_or_insert(Flaw::SelfConflict);
                    } else {
                        pairs.push((other.min(k as u32), other.max(k as u32)));
                    }
                }
                match v.merged {
                    Some(j) => merges.add(j, s as u32),
                    None => table.insert(m.eqs[s], s as u32),
                }
                break;
            }
        }
    }
    pairs.extend(on_plane_pairs(m));
    pairs.sort_unstable();
    pairs.dedup();
    pairs
}

/// Planes of a group binned by their normal (and its negation) in cubes of a fixed
/// size: per column of cubes (x, y), its sides by z cell (a counting sort, then each
/// column by z), so a query finds a column at once. The same bins at any thread count.
///
/// The column table is dense (`dim * dim`, 59,536 columns for the fine cells) but only
/// the columns a group touches are written, and they are cleared again when the grid
/// is given back ([`NormalGrid::release`]): the table is kept per thread, so building a
/// grid costs its sides, not its columns.
struct NormalGrid {
    cell: f64,
    /// Cells per axis; cell `c` of an axis is stored at `c + half`.
    dim: i64,
    half: i64,
    /// Per column `x * dim + y`: `begin << 32 | end` of its entries (0: none).
    spans: Vec<u64>,
    /// The columns with entries, in the order first met.
    touched: Vec<u32>,
    /// `z << 32 | side`, column by column, each by z (then side).
    entries: Vec<u64>,
}

thread_local! {
    /// Column tables of [`NormalGrid`]s given back, all zero, by cell count.
    static SPANS: std::cell::RefCell<Vec<Vec<u64>>> = const { std::cell::RefCell::new(Vec::new()) };
}

impl NormalGrid {
    fn new(m: &Model, sides: &[u32], cell: f64) -> NormalGrid {
        // Unit normals, and queries within MERGE_NORMAL of one, stay within +-1.2.
        let half = (NORMAL_SPAN / cell).ceil() as i64 + 2;
        let dim = 2 * half;
        let cols = (dim * dim) as usize;
        let spans = SPANS
            .with(|t| {
                let mut t = t.borrow_mut();
                let i = t.iter().position(|v| v.len() == cols)?;
                Some(t.swap_remove(i))
            })
            .unwrap_or_else(|| vec![0; cols]);
        let mut g =
            NormalGrid { cell, dim, half, spans, touched: Vec::new(), entries: vec![0; sides.len() * 2] };
        let mut keys = Vec::with_capacity(sides.len() * 2);
        for &s in sides {
            // n / cell once: (-n) / cell is its negation.
            let k = m.eqs[s as usize].n / cell;
            for k in [k, -k] {
                let [x, y, z] = g.stored([floor(k.x), floor(k.y), floor(k.z)]);
                let col = (x * dim + y) as usize;
                keys.push((col as u32, (z as u64) << 32 | u64::from(s)));
                if g.spans[col] == 0 {
                    g.touched.push(col as u32);
                }
                g.spans[col] += 1;
            }
        }
        // Counts to spans: `begin << 32 | begin`, the end filled in below.
        let mut at = 0u64;
        for &c in &g.touched {
            let count = g.spans[c as usize];
            g.spans[c as usize] = at << 32 | at;
            at += count;
        }
        for (col, e) in keys {
            let span = &mut g.spans[col as usize];
            g.entries[(*span & 0xffff_ffff) as usize] = e;
            *span += 1;
        }
        for &c in &g.touched {
            let span = g.spans[c as usize];
            let r = (span >> 32) as usize..(span & 0xffff_ffff) as usize;
            if r.len() > 1 {
                g.entries[r].sort_unstable();
            }
        }
        g
    }

    /// Clear the columns this grid wrote and keep its table for the thread's next grid.
    fn release(mut self) {
        for &c in &self.touched {
            self.spans[c as usize] = 0;
        }
        let spans = std::mem::take(&mut self.spans);
        SPANS.with(|t| t.borrow_mut().push(spans));
    }

    /// The stored cell of `n` along each axis, clamped to the grid.
    fn index(&self, n: DVec3) -> [i64; 3] {
        self.stored(cell_of(n, self.cell))
    }

    /// Where cell `c` is stored, clamped to the grid.
    fn stored(&self, c: [i64; 3]) -> [i64; 3] {
        c.map(|c| (c + self.half).clamp(0, self.dim - 1))
    }

    /// Every side binned within `r` (per component) of normal `n`, once a bin.
    fn near(&self, n: DVec3, r: f64, mut f: impl FnMut(u32)) {
        let lo = self.index(n - r);
        let hi = self.index(n + r);
        let (z0, z1) = (lo[2] as u64, hi[2] as u64);
        for x in lo[0]..=hi[0] {
            for y in lo[1]..=hi[1] {
                let span = self.spans[(x * self.dim + y) as usize];
                let column = &self.entries[(span >> 32) as usize..(span & 0xffff_ffff) as usize];
                let at = column.partition_point(|e| e >> 32 < z0);
                for e in column[at..].iter().take_while(|e| *e >> 32 <= z1) {
                    f(*e as u32);
                }
            }
        }
    }
}

fn cell_of(n: DVec3, cell: f64) -> [i64; 3] {
    let k = n / cell;
    [floor(k.x), floor(k.y), floor(k.z)]
}

/// `x.floor() as i64` without the call to libm's `floor`.
#[inline]
fn floor(x: f64) -> i64 {
    let t = x as i64;
    // Without a branch: half the normals' components are negative.
    t.saturating_sub(i64::from((t as f64) > x))
}

/// Components of the normals [`NormalGrid`] bins and is asked about stay within this
/// (unit normals, and queries within [`MERGE_NORMAL`] of one).
const NORMAL_SPAN: f64 = 1.2;

/// Normals closer than map2dif's 0.99 dot product differ by at most this.
const MERGE_NORMAL: f64 = 0.1415;

/// The brush pairs of a group with a face lying (within [`rules::ON_PLANE`]) on the
/// plane of another brush's side, whatever map2dif's hash: found by normal, not by
/// bucket, so that a face narrower than its neighbour, or a plane whose normal rounds
/// to another hundredth in `calcHash`, is met too. Sides on the same plane (within
/// [`rules::SAME_PLANE`] over both faces, as the placing leaves them) are not pairs.
fn on_plane_pairs(m: &Model) -> Vec<(u32, u32)> {
    let sides: Vec<u32> =
        (0..m.points.len() as u32).filter(|&s| m.flaws[m.brush_of[s as usize] as usize].is_none()).collect();
    // Fine bins for wide faces (which lie only on planes within a small angle), coarse
    // ones for narrow faces.
    let fine = NormalGrid::new(m, &sides, FINE_CELL);
    // Only faces narrower than about 0.04 units look in the coarse bins: few groups have one.
    let mut coarse: Option<NormalGrid> = None;
    let mut pairs = Vec::new();
    for &x in &sides {
        let xs = x as usize;
        let bx = m.brush_of[xs];
        let face = m.corners_of(xs);
        // The face as the placing judged it last, if its brush's corners are the same.
        let shape = m.shapes[xs];
        let (sum, count, w) = if shape.range == m.crange[bx as usize] {
            (shape.sum, shape.count, shape.width)
        } else {
            face.sum_count_width(m)
        };
        if count == 0.0 {
            continue;
        }
        let centre = sum / count;
        let e = m.eqs[xs];
        // All corners within ON_PLANE of a plane: its normal within 2 ON_PLANE / width.
        let r = (2.0 * rules::ON_PLANE / w.max(1e-9) * 1.05 + 1e-9).min(MERGE_NORMAL);
        let grid = if r <= FINE_CELL {
            &fine
        } else {
            &*coarse.get_or_insert_with(|| NormalGrid::new(m, &sides, COARSE_CELL))
        };
        grid.near(e.n, r, |y| {
            let ys = y as usize;
            let by = m.brush_of[ys];
            if by == bx {
                return;
            }
            let q = m.eqs[ys];
            let flip = if e.n.dot(q.n) < 0.0 { -1.0 } else { 1.0 };
            if (q.n * flip - e.n).length() > r * 1.75 || q.distance(centre).abs() > rules::ON_PLANE {
                return;
            }
            if q.n * flip == e.n && q.d * flip == e.d {
                return;
            }
            let off_x = face.off(m, &q);
            if off_x > rules::ON_PLANE || (m.off(ys, &e) <= rules::SAME_PLANE && off_x <= rules::SAME_PLANE) {
                return;
            }
            pairs.push((bx.min(by), bx.max(by)));
        });
    }
    fine.release();
    if let Some(c) = coarse {
        c.release();
    }
    pairs
}

/// Cell sizes of [`on_plane_pairs`]' normal bins.
const FINE_CELL: f64 = 0.02;
const COARSE_CELL: f64 = 0.16;

/// map2dif's plane of written points; a flaw when it has none or computes it badly
/// (out to `radius`).
fn plane(w: &[DVec3; 3], radius: f64, flaw: &mut Option<Flaw>) -> Eq {
    match rules::construct(w, radius) {
        Some((e, err)) => {
            if err > rules::PRECISION {
                flaw.get_or_insert(Flaw::Precision);
            }
            e
        }
        None => {
            flaw.get_or_insert(Flaw::Degenerate);
            Eq { n: DVec3::Z, d: 0.0 }
        }
    }
}

/// A piece made from a group.
#[derive(Clone, Debug)]
pub struct PieceText {
    /// The `.map` text, laid out.
    pub text: text::PieceText,
    /// Brushes in it.
    pub brushes: usize,
    /// Their sides.
    pub planes: usize,
    /// Its `light_geometry_scale`.
    pub light_scale: f64,
    /// Its layer within the group.
    pub layer: usize,
}

/// What a group becomes.
#[derive(Clone, Debug, Default)]
pub struct GroupOut {
    /// Its pieces, layer by layer.
    pub pieces: Vec<PieceText>,
    /// Brushes not written (level index, why).
    pub skipped: Vec<(usize, Flaw)>,
    /// The origin its pieces are written around (file units).
    pub origin: DVec3,
}

/// Shifts of the origin (file units, times the resolution) tried when the first one
/// makes map2dif merge distant planes by chance ([`chance_merges`]).
const SHIFTS: [[f64; 3]; 7] = [
    [23.0, -17.0, 7.0],
    [-31.0, 13.0, -11.0],
    [11.0, 29.0, -19.0],
    [-7.0, -23.0, 31.0],
    [37.0, 5.0, -29.0],
    [-19.0, 41.0, 3.0],
    [29.0, -37.0, -13.0],
];

/// The planes of a group's sides through their points (file units, before any origin
/// is taken off or any rounding), for [`chance_merges`]: `None` for collinear points.
fn level_planes(w: &Scaled) -> Vec<Option<Eq>> {
    w.points
        .iter()
        .map(|[a, b, c]| {
            let n = (*c - *a).cross(*b - *a).try_normalize()?;
            Some(Eq { n, d: -n.dot(*a) })
        })
        .collect()
}

/// How many pairs of sides of different brushes map2dif would merge by chance around
/// `origin` (file units), counted up to `bound`: planes of one hash bucket within dot
/// 0.99 and 0.01 units whose points lie more than 1e-3 off each other's plane. A quick
/// count on the sides' own planes (`eqs`, [`level_planes`]: no rounding, no corners),
/// to choose the origin before the group is placed; the placing still judges every
/// side. `chain`: scratch.
fn chance_merges(w: &Scaled, eqs: &[Option<Eq>], origin: DVec3, bound: usize, chain: &mut Chains) -> usize {
    // Sides chained by their bucket and their offset in hundredths: planes within 0.01
    // units have offsets (in magnitude) within one hundredth, so a side meets only the
    // chains of its bucket at its own hundredth and the two beside it, not its whole
    // bucket. The same pairs as a walk of the bucket, so the same count.
    let slots = (2 * eqs.len()).next_power_of_two().max(64);
    let shift = 64 - slots.trailing_zeros();
    let slot = |b: u32, k: u64| {
        ((u64::from(b).wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ k.wrapping_mul(0xc2b2_ae3d_27d4_eb4f))
            .wrapping_mul(0x1656_67b1_9e37_79f9)
            >> shift) as usize
    };
    if chain.heads.len() != slots {
        chain.heads.clear();
        chain.heads.resize(slots, u32::MAX);
    }
    chain.local.clear();
    if chain.muls.len() != eqs.len() {
        chain.muls.clear();
        chain.muls.extend(eqs.iter().map(|e| e.map_or(0.0, |e| rules::hash_mul(e.n))));
    }
    let far = |s: usize, e: &Eq| w.points[s].iter().any(|p| e.distance(*p).abs() > 1e-3);
    let mut count = 0;
    let mut inserted = Vec::with_capacity(eqs.len());
    'sides: for (s, e) in eqs.iter().enumerate() {
        // Around the origin, n . (x - o) + d' = 0 with d' = d + n . o.
        let Some(e) = e else {
            chain.local.push(Local {
                eq: Eq { n: DVec3::ZERO, d: f64::INFINITY },
                bucket: u32::MAX,
                next: u32::MAX,
                key: 0,
            });
            continue;
        };
        let ls = Eq { n: e.n, d: e.d + e.n.dot(origin) };
        let d100 = ls.d.abs() * 100.0;
        let b = rules::bucket_of(chain.muls[s], d100);
        let key = d100 as u64;
        chain.local.push(Local { eq: ls, bucket: b, next: u32::MAX, key });
        for k in key.saturating_sub(1)..=key.saturating_add(1) {
            let mut t = chain.heads[slot(b, k)];
            while t != u32::MAX {
                let tu = t as usize;
                let lt = chain.local[tu];
                t = lt.next;
                if lt.bucket != b || lt.key != k || w.brush_of[s] == w.brush_of[tu] {
                    continue;
                }
                let lt = lt.eq;
                let dot = ls.n.dot(lt.n);
                let merges = (dot > rules::PLANE_DOT && (ls.d - lt.d).abs() < rules::PLANE_DIST)
                    || (dot < -rules::PLANE_DOT && (ls.d + lt.d).abs() < rules::PLANE_DIST);
                if merges && eqs[tu].is_some_and(|et| far(s, &et) && far(tu, e)) {
                    count += 1;
                    if count >= bound {
                        break 'sides;
                    }
                }
            }
        }
        let h = slot(b, key);
        chain.local[s].next = chain.heads[h];
        chain.heads[h] = s as u32;
        inserted.push(h as u32);
    }
    // Leave the heads empty for the next origin.
    for h in inserted {
        chain.heads[h as usize] = u32::MAX;
    }
    count
}

/// Scratch of [`chance_merges`]: its sides by bucket and hundredth, and their planes
/// around the origin (each with its chain's next side, so a walk reads one place a side).
#[derive(Default)]
struct Chains {
    heads: Vec<u32>,
    local: Vec<Local>,
    /// Per side, the first factor of its bucket ([`rules::hash_mul`]), which no origin
    /// changes: computed at the first call for a group's `eqs`.
    muls: Vec<f64>,
}

/// A side's plane around the origin in [`chance_merges`], with its bucket, the next
/// side of its chain and its offset's magnitude in whole hundredths.
#[derive(Clone, Copy)]
struct Local {
    eq: Eq,
    bucket: u32,
    next: u32,
    key: u64,
}

/// Model the group, keep apart what map2dif would merge or clip, and write its pieces.
pub fn build(brushes: &[TBrush<'_>], group: &[u32], origin: DVec3, q: Quantum, texture: &str) -> GroupOut {
    let n = group.len();
    let scaled = Scaled::new(brushes, group, q);
    // Distant planes merged by chance depend on the origin: a small shift of it
    // (which moves no face) may leave none. The first origin without such merges is
    // taken, else the one with fewest; the group is placed once, around it.
    let eqs = level_planes(&scaled);
    let mut chains = Chains::default();
    let mut best = (usize::MAX, origin);
    for s in std::iter::once([0.0; 3]).chain(SHIFTS) {
        let at = origin + (DVec3::from_array(s) * q.resolution.min_element().max(1.0)).round();
        let chance = chance_merges(&scaled, &eqs, at, best.0, &mut chains);
        if chance < best.0 {
            best = (chance, at);
        }
        if chance == 0 {
            break;
        }
    }
    let origin = best.1;
    let mut model = Model::of(&scaled, scaled.written(origin));
    let pairs = place(&mut model);
    let skip: Vec<bool> = model.flaws.iter().map(Option::is_some).collect();
    let layer = rules::layers(n, &pairs, &skip);
    let layers = layer.iter().filter(|&&l| l != u32::MAX).max().map_or(0, |&l| l as usize + 1);

    let mut out = GroupOut { origin, ..GroupOut::default() };
    for (k, f) in model.flaws.iter().enumerate() {
        if let Some(f) = f {
            out.skipped.push((brushes[group[k] as usize].source, *f));
        }
    }
    let origin_map = origin / q.resolution;
    let tails = Tails::new(texture, origin_map, q.resolution);
    let lumel0 = WORLD_UNIT * q.resolution.min_element();
    for l in 0..layers {
        let members: Vec<usize> = (0..n).filter(|&k| layer[k] == l as u32).collect();
        // The smallest power-of-two lumel (from 32 map units) that fits every drawn face.
        let mut lumel = lumel0;
        for &k in &members {
            for s in model.start[k]..model.start[k + 1] {
                if model.hidden[s] {
                    continue;
                }
                let normal = model.eqs[s].n;
                while lumel < 1e6 && {
                    let size = rules::lightmap_size(model.face(s), normal, lumel);
                    size[0] > MAX_LIGHTMAP || size[1] > MAX_LIGHTMAP
                } {
                    lumel *= 2.0;
                }
            }
        }
        let sides_count: usize = members.iter().map(|&k| model.start[k + 1] - model.start[k]).sum();
        let head = worldspawn(WORLD_UNIT * q.resolution.min_element(), lumel);
        let mut text = text::PieceText::new(head, &tails, members.len(), sides_count);
        for &k in &members {
            text.brush();
            for s in model.start[k]..model.start[k + 1] {
                // The texture axes follow the side's normal in map space.
                let axis = if model.hidden[s] {
                    0
                } else {
                    base_axis((model.eqs[s].n * q.resolution).normalize_or_zero())
                };
                text.side(&model.points[s], model.hidden[s], axis);
            }
        }
        out.pieces.push(PieceText {
            text,
            brushes: members.len(),
            planes: sides_count,
            light_scale: lumel,
            layer: l,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solid::Side;
    use std::borrow::Cow;

    type Sides = &'static [([[f64; 3]; 3], bool)];

    /// Brushes 34 and 102 of piece 099 of the Surpac DTM (`mka_pd_stg4_202406_v1`),
    /// in that piece's file units: two nearly level drawn faces, the first a sliver.
    const SLIVER: Sides = &[
        (
            [[261.9719, -966.272, -536.2595], [226.544, -961.384, -533.0], [262.7479, -965.9312, -536.3439]],
            true,
        ),
        (
            [
                [261.9719, -966.272, -536.2595],
                [262.7479, -965.9312, -536.3439],
                [258.2908, -960.1453, -545.3545],
            ],
            false,
        ),
        (
            [[262.7479, -965.9312, -536.3439], [226.544, -961.384, -533.0], [259.2466, -966.9967, -572.8019]],
            false,
        ),
        (
            [[226.544, -961.384, -533.0], [261.9719, -966.272, -536.2595], [258.5404, -967.3162, -571.9916]],
            false,
        ),
        (
            [
                [260.8666, -966.6084, -547.7691],
                [261.6425, -966.2676, -547.8536],
                [225.4387, -961.7204, -544.5096],
            ],
            false,
        ),
    ];
    const WIDE: Sides = &[
        (
            [[266.1102, -964.4456, -536.7102], [226.544, -961.384, -533.0], [346.826, -928.7811, -545.504]],
            true,
        ),
        (
            [
                [266.1102, -964.4456, -536.7102],
                [346.826, -928.7811, -545.504],
                [257.6363, -967.0242, -624.9478],
            ],
            false,
        ),
        (
            [[346.826, -928.7811, -545.504], [226.544, -961.384, -533.0], [214.576, -965.026, -657.6217]],
            false,
        ),
        (
            [[226.544, -961.384, -533.0], [266.1102, -964.4456, -536.7102], [262.3016, -965.6045, -576.3684]],
            false,
        ),
        (
            [
                [264.9904, -964.7863, -548.3691],
                [345.7063, -929.1219, -557.1628],
                [225.4243, -961.7248, -544.6588],
            ],
            false,
        ),
    ];

    /// Brush 445 of piece 23 of the Surpac DTM (default options), in that piece's file
    /// units: a drawn side on three nearly collinear points (a sliver of 0.03 square
    /// units, 730 units from the origin).
    const NEAR_COLLINEAR: Sides = &[
        ([[412.692, -730.084, 300.78], [413.196, -729.24, 301.0], [413.128, -729.432, 301.0]], true),
        ([[412.692, -730.084, 300.78], [413.128, -729.432, 301.0], [416.7874, -731.5345, 296.9622]], false),
        ([[413.128, -729.432, 301.0], [413.196, -729.24, 301.0], [417.2234, -730.8825, 297.1822]], false),
        ([[413.196, -729.24, 301.0], [412.692, -730.084, 300.78], [416.9438, -731.6907, 297.2034]], false),
    ];

    fn tbrush(source: usize, sides: Sides) -> TBrush<'static> {
        let sides: Vec<Side> = sides
            .iter()
            .map(|(p, drawn)| Side {
                points: p.map(DVec3::from_array),
                surface: if *drawn { Surface::Visible } else { Surface::Hidden },
            })
            .collect();
        let (bounds, free) = super::super::pieces::shape(&sides, DVec3::ONE);
        TBrush { source, sides: Cow::Owned(sides), bounds, free }
    }

    #[test]
    fn a_face_on_a_plane_of_another_hash_bucket_keeps_its_brush_apart() {
        let brushes = [tbrush(0, SLIVER), tbrush(1, WIDE)];
        let q = Quantum { resolution: DVec3::ONE, integer: false };
        let mut m = Model::new(&brushes, &[0, 1], DVec3::ZERO, q);
        assert!(m.flaws.iter().all(Option::is_none));
        // The two drawn planes: 0.17 units apart at the origin, the largest normal
        // component rounding to 1.00 and 0.99 in calcHash: buckets 536 and 531.
        let (a, b) = (m.eqs[0], m.eqs[5]);
        assert_eq!((rules::bucket(&a), rules::bucket(&b)), (536, 531));
        assert!((a.d - b.d).abs() > 0.17 && a.n.dot(b.n) > 0.999_999);
        // Yet the sliver's face lies within 9.6e-5 of the wide face's plane, where
        // map2dif's BSP would clip it away: the two brushes may not share a piece.
        let off = m.off(0, &b);
        assert!(off > 9.5e-5 && off < 9.7e-5, "{off}");
        assert_eq!(on_plane_pairs(&m), vec![(0, 1)]);
        assert_eq!(place(&mut m), vec![(0, 1)]);
        let out = build(&brushes, &[0, 1], DVec3::ZERO, q, "rock");
        assert_eq!((out.pieces.len(), out.skipped.len()), (2, 0));
    }

    #[test]
    fn planes_are_judged_on_the_bits_map2dif_reads_from_the_text() {
        let brushes = [tbrush(0, NEAR_COLLINEAR)];
        let q = Quantum { resolution: DVec3::ONE, integer: false };
        let m = Model::new(&brushes, &[0], DVec3::ZERO, q);
        // The model's points are the text's numbers, bit for bit.
        let text = NEAR_COLLINEAR[0].0.map(DVec3::from_array);
        assert_eq!(m.points[0], text);
        // map2dif's determinant on them: 8.4e-7 off out to the brush's 730 units.
        let (_, err) = rules::construct(&text, m.radius).unwrap();
        assert!(err > 8.4e-7 && err < 8.5e-7, "{err}");
        // The same decimals one unit in the last place off (k * 1e-4 instead of k / 1e4,
        // as the model had them) gave 1.8e-7, under the writer's 5e-7: the brush was
        // written and map2dif's plane came out 1.3e-6 off its points in piece 23.
        let approx = text.map(|p| (p * 1e4).round() * 1e-4);
        assert_ne!(approx, text);
        let (_, err) = rules::construct(&approx, m.radius).unwrap();
        assert!(err < 1.8e-7, "{err}");
        // Now the brush is left out, as map2dif could not build it as written.
        assert_eq!(m.flaws, vec![Some(Flaw::Precision)]);
        let out = build(&brushes, &[0], DVec3::ZERO, q, "rock");
        assert_eq!((out.pieces.len(), out.skipped), (0, vec![(0, Flaw::Precision)]));
    }

    #[test]
    fn distant_planes_merged_by_chance_are_counted_and_a_shift_leaves_none() {
        // A level top at z = 100 near the origin, and a face tilted 5 degrees 1,000
        // units away whose plane has d = -100.005: one map2dif bucket (100), dot 0.996,
        // 0.005 apart, yet 0.39 units off each other at their points.
        let (sin, cos) = 5f64.to_radians().sin_cos();
        let b0 = DVec3::new(1000.0, 0.0, (100.005 - sin * 1000.0) / cos);
        let t = DVec3::new(cos, 0.0, -sin);
        let a0 = DVec3::new(0.0, 0.0, 100.0);
        let w = Scaled {
            points: vec![
                [a0, a0 + DVec3::Y * 32.0, a0 + DVec3::X * 32.0],
                [b0, b0 + DVec3::Y * 32.0, b0 + t * 32.0],
            ],
            brush_of: vec![0, 1],
            start: vec![0, 1, 2],
            free: vec![0, 0],
            hidden: vec![false, false],
            q: Quantum { resolution: DVec3::ONE, integer: false },
        };
        let eqs = level_planes(&w);
        let (ea, eb) = (eqs[0].unwrap(), eqs[1].unwrap());
        assert_eq!((ea.n, ea.d), (DVec3::Z, -100.0));
        assert!((eb.d + 100.005).abs() < 1e-9 && (eb.n.dot(ea.n) - cos).abs() < 1e-12);
        assert_eq!((rules::bucket(&ea), rules::bucket(&eb)), (100, 100));
        let mut chains = Chains::default();
        assert_eq!(chance_merges(&w, &eqs, DVec3::ZERO, usize::MAX, &mut chains), 1);
        // The first shift moves the planes 7 and 8.98 units: no merge.
        let shift = DVec3::from_array(SHIFTS[0]);
        assert_eq!(chance_merges(&w, &eqs, shift, usize::MAX, &mut chains), 0);
        // Sides of one brush are not counted (map2dif's disambiguate keeps them apart).
        let one = Scaled { brush_of: vec![0, 0], start: vec![0, 2], ..w };
        assert_eq!(chance_merges(&one, &eqs, DVec3::ZERO, usize::MAX, &mut chains), 0);
    }
}
