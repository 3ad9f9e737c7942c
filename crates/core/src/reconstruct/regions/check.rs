//! One leaf: mesh its points, keep the faces it owns, check every face around its own
//! points against what its border covers, and say how to widen the border when a check
//! fails.

use super::{Frame, Mesher, RegionInput, Space, expand, unbound_beyond, unbounded};
use crate::geom::{Aabb, DVec3};
use crate::reconstruct::ReconstructError;

/// The region of a mesher's [`Space`] that must hold no other point of the whole cloud
/// for a face to be one of the whole cloud's faces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Witness {
    /// A ball (in plan view a disc; z ignored): a Delaunay face's empty circle.
    Ball {
        /// Centre.
        centre: DVec3,
        /// Radius.
        radius: f64,
    },
    /// A box (in plan view z is ignored): for thin regions such as the cap a hull edge
    /// cuts off a circle, where a ball would be far too big.
    Box(Aabb),
}

impl Witness {
    /// A ball.
    pub fn ball(centre: DVec3, radius: f64) -> Witness {
        Witness::Ball { centre, radius }
    }

    pub(super) fn is_finite(&self, space: Space) -> bool {
        match self {
            Witness::Ball { centre, radius } => {
                radius.is_finite() && space.axes().iter().all(|&a| centre[a].is_finite())
            }
            Witness::Box(b) => space.axes().iter().all(|&a| b.min[a].is_finite() && b.max[a].is_finite()),
        }
    }

    /// The witness's box, grown by `reach` on every side, clipped to `bounds`.
    pub(super) fn reach_box(&self, bounds: &Aabb, space: Space, reach: f64) -> Aabb {
        let mut b = Aabb { min: DVec3::NEG_INFINITY, max: DVec3::INFINITY };
        for &a in space.axes() {
            let (lo, hi) = if self.is_finite(space) {
                match self {
                    Witness::Ball { centre, radius } => {
                        (centre[a] - radius - reach, centre[a] + radius + reach)
                    }
                    Witness::Box(w) => (w.min[a] - reach, w.max[a] + reach),
                }
            } else {
                (f64::NEG_INFINITY, f64::INFINITY)
            };
            b.min[a] = lo.max(bounds.min[a]);
            b.max[a] = hi.min(bounds.max[a]);
        }
        b
    }
}

/// The faces one leaf keeps (or, for a volume mesher, its cells: `N` corners each).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RegionFaces<const N: usize = 3> {
    /// Which leaf.
    pub leaf: usize,
    /// Faces (indices in the whole cloud), each starting at its lowest corner, in the
    /// mesher's order.
    pub triangles: Vec<[u32; N]>,
    /// Owned points the mesher left out on purpose.
    pub dropped: Vec<u32>,
    /// Border points meshed with the leaf's own.
    pub border: usize,
}

/// What meshing one leaf gave.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome<const N: usize = 3> {
    /// Every face around the leaf's points passed the checks.
    Done(RegionFaces<N>),
    /// The border must hold every point in these boxes: gather again and re-mesh.
    Wider(Vec<Aabb>),
}

/// Most boxes a leaf's border is made of; past it they are joined into one.
const MAX_BOXES: usize = 256;

/// Mesh one leaf and check it (see the module notes).
///
/// # Errors
/// The mesher's, or a mesher that breaks its contract (a witness per triangle, indices
/// in range).
pub fn mesh_region(
    input: &RegionInput,
    frame: &Frame,
    mesher: &dyn Mesher,
) -> Result<Outcome, ReconstructError> {
    let space = frame.space;
    let local = |g: u32| input.ids.binary_search(&g).ok().map(|i| i as u32);
    let mut boundary: Vec<[u32; 2]> = Vec::new();
    for e in &frame.boundary {
        if let (Some(a), Some(b)) = (local(e[0]), local(e[1])) {
            boundary.push([a, b]);
        }
    }
    boundary.sort_unstable();
    let meshed = mesher.mesh(&input.points, &boundary, frame)?;
    if meshed.witnesses.len() != meshed.triangles.len() {
        return Err(ReconstructError::Triangulator(format!(
            "the mesher gave {} witnesses for {} triangles (one each is needed)",
            meshed.witnesses.len(),
            meshed.triangles.len()
        )));
    }
    let n = input.points.len();
    if meshed.triangles.iter().flatten().chain(meshed.dropped.iter()).any(|&v| v as usize >= n) {
        return Err(ReconstructError::Triangulator("the mesher gave an index past its points".into()));
    }

    if !input.covered.iter().any(|c| unbounded(c, space)) {
        let tol = 1e-9 * max_side(&frame.bounds, space);
        let mut failing: Vec<Aabb> = Vec::new();
        let mut widen = false;
        let mut used = vec![false; n];
        for (t, w) in meshed.triangles.iter().zip(&meshed.witnesses) {
            for &v in t {
                used[v as usize] = true;
            }
            if t.iter().any(|&v| input.owned[v as usize])
                && !covers(&input.covered, &frame.bounds, w, space, tol)
            {
                failing.push(w.reach_box(&frame.bounds, space, room(input, frame)));
            }
        }
        for &d in &meshed.dropped {
            used[d as usize] = true;
        }
        for e in &meshed.boundary {
            let owned_end = input.owned[e[0] as usize] || input.owned[e[1] as usize];
            if owned_end && boundary.binary_search(e).is_err() {
                widen = true;
            }
        }
        if (0..n).any(|v| input.owned[v] && !used[v]) {
            widen = true;
        }
        if widen || !failing.is_empty() {
            return Ok(Outcome::Wider(wider(input, frame, failing, widen)));
        }
    }

    let mut triangles: Vec<[u32; 3]> = Vec::with_capacity(meshed.triangles.len());
    for t in &meshed.triangles {
        let m = (0..3).min_by_key(|&k| t[k]).unwrap_or(0);
        if input.owned[t[m] as usize] {
            let mut g = t.map(|v| input.ids[v as usize]);
            g.rotate_left(m);
            triangles.push(g);
        }
    }
    let dropped =
        meshed.dropped.iter().filter(|&&d| input.owned[d as usize]).map(|&d| input.ids[d as usize]).collect();
    Ok(Outcome::Done(RegionFaces { leaf: input.leaf, triangles, dropped, border: input.border() }))
}

pub(super) fn max_side(b: &Aabb, space: Space) -> f64 {
    let s = b.size();
    space.axes().iter().map(|&a| s[a]).fold(0.0, f64::max)
}

/// The first border width of the leaf (its main box's largest offset from the cell).
fn margin(input: &RegionInput, space: Space) -> f64 {
    let (cell, main) = (input.cell, input.covered.first().copied().unwrap_or(input.cell));
    let mut m: f64 = 0.0;
    for &a in space.axes() {
        for d in [cell.min[a] - main.min[a], main.max[a] - cell.max[a]] {
            if d.is_finite() {
                m = m.max(d);
            }
        }
    }
    m
}

/// Room added around a failing witness: a quarter of the border, at least a millionth
/// of the cloud.
pub(super) fn room(input: &RegionInput, frame: &Frame) -> f64 {
    (0.25 * margin(input, frame.space)).max(1e-6 * max_side(&frame.bounds, frame.space))
}

/// Whether every point of the cloud that could lie in `w` lies in one of the boxes.
pub(super) fn covers(covered: &[Aabb], bounds: &Aabb, w: &Witness, space: Space, tol: f64) -> bool {
    if !w.is_finite(space) {
        return false;
    }
    covered.iter().any(|c| covered_by(c, bounds, w, space, tol))
}

/// `w` misses every slab of the cloud's box outside `covered`.
fn covered_by(covered: &Aabb, bounds: &Aabb, w: &Witness, space: Space, tol: f64) -> bool {
    let (centre, reach, half) = match *w {
        Witness::Ball { centre, radius } => (centre, radius * (1.0 + 1e-9) + tol, DVec3::ZERO),
        Witness::Box(b) => (b.center(), tol, b.size() * 0.5),
    };
    // Most witnesses lie well inside the box.
    if space.axes().iter().all(|&a| {
        centre[a] - half[a] - reach > covered.min[a] && centre[a] + half[a] + reach < covered.max[a]
    }) {
        return true;
    }
    for &a in space.axes() {
        for low in [true, false] {
            let mut slab = *bounds;
            if low {
                if covered.min[a] <= bounds.min[a] {
                    continue;
                }
                slab.max[a] = covered.min[a];
            } else {
                if covered.max[a] >= bounds.max[a] {
                    continue;
                }
                slab.min[a] = covered.max[a];
            }
            let hit = match *w {
                Witness::Ball { .. } => {
                    let d2: f64 = space
                        .axes()
                        .iter()
                        .map(|&k| {
                            let c = centre[k];
                            let d = (slab.min[k] - c).max(c - slab.max[k]).max(0.0);
                            d * d
                        })
                        .sum();
                    d2 <= reach * reach
                }
                Witness::Box(b) => space
                    .axes()
                    .iter()
                    .all(|&k| b.min[k] - reach <= slab.max[k] && slab.min[k] <= b.max[k] + reach),
            };
            if hit {
                return false;
            }
        }
    }
    true
}

/// The next border: the old boxes, a box around each failing witness, and, where a fan
/// stayed open or a point went unused, the main box at twice the old margin.
pub(super) fn wider(input: &RegionInput, frame: &Frame, failing: Vec<Aabb>, double: bool) -> Vec<Aabb> {
    let space = frame.space;
    let mut boxes = input.covered.clone();
    let before = boxes.clone();
    for mut f in failing {
        unbound_beyond(&mut f, &frame.bounds, space);
        if !boxes.iter().any(|b| contains(b, &f, space)) {
            // Boxes the new one holds go (never the main box, the first).
            let mut kept = vec![boxes[0]];
            kept.extend(boxes[1..].iter().filter(|b| !contains(&f, b, space)).copied());
            kept.push(f);
            boxes = kept;
        }
    }
    if double || boxes == before {
        let grown =
            expand(input.cell, 2.0 * margin(input, space).max(room(input, frame)), &frame.bounds, space);
        boxes[0] = join(&boxes[0], &grown, space);
    }
    if boxes.len() > MAX_BOXES {
        let all = boxes.iter().fold(boxes[0], |acc, b| join(&acc, b, space));
        boxes = vec![all];
    }
    boxes
}

pub(super) fn contains(outer: &Aabb, inner: &Aabb, space: Space) -> bool {
    space.axes().iter().all(|&a| outer.min[a] <= inner.min[a] && inner.max[a] <= outer.max[a])
}

fn join(a: &Aabb, b: &Aabb, space: Space) -> Aabb {
    let mut c = *a;
    for &k in space.axes() {
        c.min[k] = a.min[k].min(b.min[k]);
        c.max[k] = a.max[k].max(b.max[k]);
    }
    c
}
