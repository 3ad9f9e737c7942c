//! The level's brushes as a searchable solid (thesis 2.7): point-in-solid, box and
//! swept-box (collision) queries, and a leak search that floods the empty space from
//! the player start.
//!
//! A full BSP of every prism (q3map2's structure) would take minutes on a scanned pit
//! of 155,000 brushes; this module answers the same questions from two lighter
//! structures. [`BrushTree`] is a bounding-volume tree over the brushes whose leaves
//! hold each brush's planes: a query descends to the few brushes near it and tests
//! planes only, as a BSP leaf's brush list is tested (2.7.3). [`find_leak`] floods an
//! adaptive octree of the empty space, an axis-aligned BSP whose cells are classified
//! exactly against those planes, refined near the places a gap can open.

pub mod aas;
mod leak;
mod level;
pub mod walk;

pub use leak::{Leak, LeakError, LeakOptions, LeakQuery, LeakSearch, Outside, Refine, find_leak};
pub use level::{player_start, search_level};

use crate::geom::{Aabb, DVec3, Plane};
use crate::solid::Brush;
use crate::spatial::Bvh;
use std::ops::ControlFlow;

/// How far inside every plane a point must be to be in a brush, and how far a box may
/// rest on a brush's face without touching it, relative to the coordinates' size.
const EPS: f64 = 1e-7;

/// Where a trace stopped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// The brush hit.
    pub brush: u32,
    /// Fraction of the move made before the contact (0 = it started in contact).
    pub fraction: f64,
    /// Outward normal of the face hit (zero when it started inside the brush).
    pub normal: DVec3,
}

/// The brushes of a level with a tree over them, for point, box and trace queries.
/// Brush `i` is `brushes[i]` of the slice it was built from. Queries never allocate.
///
/// # Examples
/// ```
/// use quarry_core::DVec3;
/// use quarry_core::bsp::BrushTree;
/// use quarry_core::solid::{Surface, box_brush};
/// let floor = box_brush(DVec3::new(0.0, 0.0, -16.0), DVec3::new(256.0, 256.0, 0.0), [Surface::Hidden; 6], false);
/// let tree = BrushTree::new(&[floor]);
/// assert_eq!(tree.solid_at(DVec3::new(10.0, 10.0, -1.0)), Some(0));
/// assert_eq!(tree.solid_at(DVec3::new(10.0, 10.0, 1.0)), None);
/// // A player-sized box falling from z = 100 lands on the floor.
/// let half = DVec3::new(15.0, 15.0, 28.0);
/// let hit = tree.trace(DVec3::new(128.0, 128.0, 100.0), DVec3::new(128.0, 128.0, 0.0), half).unwrap();
/// assert!((100.0 - 100.0 * hit.fraction - 28.0).abs() < 1e-6 && hit.normal == DVec3::Z);
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BrushTree {
    planes: Vec<Plane>,
    /// Brush `i`'s planes are `planes[start[i]..start[i + 1]]` (none for a brush with a
    /// degenerate side: it is never found).
    start: Vec<u32>,
    boxes: Vec<Aabb>,
    bvh: Bvh,
}

/// Corners of the convex polytope of `planes` (points where three meet and which are
/// inside all), into `out`.
fn corners(planes: &[Plane], out: &mut Vec<DVec3>) {
    out.clear();
    let n = planes.len();
    for i in 0..n {
        for j in i + 1..n {
            for k in j + 1..n {
                let Some(p) = Plane::intersect3(&planes[i], &planes[j], &planes[k]) else { continue };
                let tol = 1e-6 * (1.0 + p.abs().max_element());
                if planes.iter().all(|q| q.distance(p) <= tol) {
                    out.push(p);
                }
            }
        }
    }
}

/// Signed distance range of a box (centre `c`, half extents `h`) from a plane.
fn box_range(p: &Plane, c: DVec3, h: DVec3) -> (f64, f64) {
    let d = p.distance(c);
    let r = p.normal.abs().dot(h);
    (d - r, d + r)
}

/// How a box lies against one brush.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Contact {
    /// No shared interior (they may rest on each other).
    Apart,
    /// The box is inside the brush.
    Inside,
    /// They may overlap (the test uses the brush's planes and box only: a box past
    /// an edge of the brush but inside every plane is counted here).
    Overlap,
}

impl BrushTree {
    /// Build over `brushes` (the level's, hull included).
    pub fn new(brushes: &[Brush]) -> BrushTree {
        Self::from_sides(brushes.iter().map(|b| b.sides.iter().map(|s| s.points)))
    }

    /// Build over brushes given as their sides' three map points each (as a .map file
    /// writes them: normal = (p2 - p0) x (p1 - p0), out of the brush): the same tree
    /// [`BrushTree::new`] builds from those brushes.
    pub fn from_sides<B, S>(brushes: B) -> BrushTree
    where
        B: IntoIterator<Item = S>,
        S: IntoIterator<Item = [DVec3; 3]>,
    {
        let brushes = brushes.into_iter();
        let n = brushes.size_hint().0;
        let mut planes = Vec::with_capacity(n * 5);
        let mut start = Vec::with_capacity(n + 1);
        let mut boxes = Vec::with_capacity(n);
        let mut own = Vec::with_capacity(8);
        let mut pts = Vec::with_capacity(16);
        start.push(0u32);
        for sides in brushes {
            own.clear();
            let mut ok = true;
            for points in sides {
                match Plane::from_map_points(&points) {
                    Some(p) => own.push(p),
                    None => ok = false,
                }
            }
            corners(&own, &mut pts);
            if ok && own.len() >= 4 && pts.len() >= 4 {
                planes.extend_from_slice(&own);
                boxes.push(Aabb::from_points(&pts));
            } else {
                boxes.push(Aabb::EMPTY);
            }
            start.push(planes.len() as u32);
        }
        let bvh = Bvh::new(&boxes);
        BrushTree { planes, start, boxes, bvh }
    }

    /// Number of brushes.
    pub fn len(&self) -> usize {
        self.boxes.len()
    }

    /// True when built over nothing.
    pub fn is_empty(&self) -> bool {
        self.boxes.is_empty()
    }

    /// The planes of brush `i` (outward normals).
    pub fn planes(&self, i: u32) -> &[Plane] {
        &self.planes[self.start[i as usize] as usize..self.start[i as usize + 1] as usize]
    }

    /// The box around brush `i` (empty for a degenerate brush).
    pub fn brush_box(&self, i: u32) -> Aabb {
        self.boxes[i as usize]
    }

    /// The box around every brush.
    pub fn bounds(&self) -> Aabb {
        self.bvh.bounds()
    }

    /// The lowest-numbered brush holding `p` (on its faces counts), or `None` in empty space.
    pub fn solid_at(&self, p: DVec3) -> Option<u32> {
        let tol = EPS * (1.0 + p.abs().max_element());
        let mut found: Option<u32> = None;
        let _ = self.bvh.query_point(p, |i| {
            if found.is_none_or(|f| i < f) && self.planes(i).iter().all(|q| q.distance(p) <= tol) {
                found = Some(i);
            }
            ControlFlow::Continue(())
        });
        found
    }

    /// How box `b` lies against brush `i`.
    pub(crate) fn contact(&self, i: u32, b: &Aabb) -> Contact {
        let (c, h) = (b.center(), (b.max - b.min) * 0.5);
        let tol = EPS * (1.0 + c.abs().max_element() + h.max_element());
        let mut inside = true;
        for p in self.planes(i) {
            let (lo, hi) = box_range(p, c, h);
            if lo >= -tol {
                return Contact::Apart;
            }
            inside &= hi <= tol;
        }
        if inside { Contact::Inside } else { Contact::Overlap }
    }

    /// Call `visit` with every brush that box `b` may overlap (see [`BrushTree::boxes_touching`]'s
    /// caveat), with how it lies against it, until `visit` returns `Break`.
    pub(crate) fn contacts<F>(&self, b: &Aabb, mut visit: F) -> ControlFlow<()>
    where
        F: FnMut(u32, Contact) -> ControlFlow<()>,
    {
        self.bvh.query_box(b, |i| match self.contact(i, b) {
            Contact::Apart => ControlFlow::Continue(()),
            c => visit(i, c),
        })
    }

    /// Call `visit` with every brush box `b` overlaps (sharing interior, not merely
    /// resting on a face), until it returns `Break`. Conservative past a brush's
    /// edges: a box outside the brush only across an edge (inside every plane) is
    /// reported too.
    pub fn boxes_touching<F>(&self, b: &Aabb, mut visit: F) -> ControlFlow<()>
    where
        F: FnMut(u32) -> ControlFlow<()>,
    {
        self.contacts(b, |i, _| visit(i))
    }

    /// Whether box `b` is free of every brush (it may rest on their faces).
    pub fn box_is_clear(&self, b: &Aabb) -> bool {
        self.contacts(b, |_, _| ControlFlow::Break(())).is_continue()
    }

    /// Move a box of half extents `half` from `from` to `to` (centres): the first brush
    /// it meets, Quake-style (each brush's planes pushed out by the box, plus the six
    /// planes of the brush's own box as bevels). `None` when the move is free.
    pub fn trace(&self, from: DVec3, to: DVec3, half: DVec3) -> Option<Hit> {
        let d = to - from;
        let mut best: Option<Hit> = None;
        let _ = self.bvh.sweep(from, d, 1.0, half, |i, limit| {
            let hit = self.clip(i, from, to, half)?;
            if hit.fraction <= limit && best.is_none_or(|b| hit.fraction < b.fraction) {
                best = Some(hit);
                Some(hit.fraction)
            } else {
                None
            }
        });
        best
    }

    /// A ray from `origin` along `dir` for at most `length` (in `dir`'s units): the
    /// first brush met and the distance (fraction times `length`).
    pub fn ray(&self, origin: DVec3, dir: DVec3, length: f64) -> Option<Hit> {
        self.trace(origin, origin + dir * length, DVec3::ZERO)
    }

    /// Where the box moving from `from` to `to` first touches brush `i`.
    fn clip(&self, i: u32, from: DVec3, to: DVec3, half: DVec3) -> Option<Hit> {
        let b = self.boxes[i as usize];
        let bevels = [
            Plane { normal: -DVec3::X, dist: -b.min.x },
            Plane { normal: DVec3::X, dist: b.max.x },
            Plane { normal: -DVec3::Y, dist: -b.min.y },
            Plane { normal: DVec3::Y, dist: b.max.y },
            Plane { normal: -DVec3::Z, dist: -b.min.z },
            Plane { normal: DVec3::Z, dist: b.max.z },
        ];
        let (mut enter, mut leave) = (-1.0f64, 1.0f64);
        let mut normal = DVec3::ZERO;
        let mut starts_out = false;
        let tol = EPS * (1.0 + from.abs().max_element() + to.abs().max_element() + half.max_element());
        for p in self.planes(i).iter().chain(bevels.iter()) {
            let grow = p.normal.abs().dot(half);
            let d1 = p.distance(from) - grow;
            let d2 = p.distance(to) - grow;
            // Beyond this plane all along (resting on it counts): no contact.
            if d1 >= -tol && d2 >= -tol {
                return None;
            }
            if d1 > 0.0 {
                starts_out = true;
            }
            if d1 > 0.0 && d2 >= d1 {
                return None;
            }
            if d1 <= 0.0 && d2 <= 0.0 {
                continue;
            }
            let f = d1 / (d1 - d2);
            if d1 > d2 {
                if f > enter {
                    enter = f;
                    normal = p.normal;
                }
            } else if f < leave {
                leave = f;
            }
        }
        if !starts_out {
            return Some(Hit { brush: i, fraction: 0.0, normal: DVec3::ZERO });
        }
        (enter >= 0.0 && enter < leave).then_some(Hit { brush: i, fraction: enter, normal })
    }
}

#[cfg(test)]
mod tests;
