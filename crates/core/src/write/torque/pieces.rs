//! Which brushes go into which piece, and where each piece's origin is.
//!
//! Torque takes only the prisms (the Quake III hull would seal them into a zone with no
//! portal, whose faces map2dif drops). Brushes wider than a piece are cut by axis
//! planes; then a recursive median split of the brush centres, along the longest axis,
//! makes groups that keep the piece's budget (brushes, planes) and span at most
//! [`GROUP_SPAN`] file units, so that with the origin's offset and the side points'
//! reach every local coordinate stays within +-4,000 file units.

use super::rules::MAX_BRUSH_PLANES;
use crate::geom::{Aabb, DVec3, Plane};
use crate::solid::{Brush, Level, Side, Surface};
use rayon::prelude::*;
use std::borrow::Cow;

/// Local coordinates of a piece stay within this many file units of its origin
/// (the early profile's +-4096, with room for rounding).
pub const HALF_EXTENT: f64 = 4000.0;

/// A group's brushes span at most this many file units along each axis.
pub const GROUP_SPAN: f64 = 6200.0;

/// The origin sits this fraction of the group's size off its centre (a symmetric
/// level, e.g. a sphere around the centre, would otherwise give all its planes one
/// distance from the origin, and map2dif would merge them).
const ORIGIN_OFFSET: [f64; 3] = [0.0731, 0.0917, 0.0543];

/// Side points that are not corners of their brush are pulled to within this many
/// file units of the side's other two points (they only fix the plane's direction).
pub const REACH: f64 = 256.0;

/// Brushes wider than this (file units) are cut, so every brush fits a piece.
const MAX_BRUSH_WIDTH: f64 = 6000.0;

/// A brush as Torque gets it: the level's own, or a part of a cut one.
#[derive(Clone, Debug)]
pub struct TBrush<'a> {
    /// Index of the brush in the level.
    pub source: usize,
    /// Its sides, in map units.
    pub sides: Cow<'a, [Side]>,
    /// Box around its corners, in file units.
    pub bounds: Aabb,
    /// Bit `3 * side + k`: the side's point `k` is not a corner of the brush.
    pub free: u64,
}

/// The corners of a convex brush given by planes (map units): every triple
/// intersection no plane has in front, and for each plane how many lie on it.
fn corners(planes: &[Plane]) -> (Vec<DVec3>, Vec<usize>) {
    let mut pts: Vec<DVec3> = Vec::new();
    let mut on = vec![0usize; planes.len()];
    let n = planes.len();
    for i in 0..n {
        for j in i + 1..n {
            for k in j + 1..n {
                let Some(p) = Plane::intersect3(&planes[i], &planes[j], &planes[k]) else { continue };
                let eps = 1e-7 * (1.0 + p.abs().max_element());
                if planes.iter().all(|pl| pl.distance(p) <= eps) && !pts.iter().any(|q| q.distance(p) <= eps)
                {
                    pts.push(p);
                }
            }
        }
    }
    for p in &pts {
        let eps = 1e-7 * (1.0 + p.abs().max_element());
        for (c, pl) in on.iter_mut().zip(planes) {
            if pl.distance(*p).abs() <= eps {
                *c += 1;
            }
        }
    }
    (pts, on)
}

/// Which side points are not corners of their brush (bit `3 * side + k` for point `k`;
/// a corner lies on at least two other sides' planes), and the box of the points as
/// they are written ([`pull_in`]), in file units (`file = map * resolution`).
pub fn shape(sides: &[Side], resolution: DVec3) -> (Aabb, u64) {
    let mut planes = [Plane { normal: DVec3::Z, dist: 0.0 }; 24];
    let count = sides.len().min(24);
    for (pl, s) in planes.iter_mut().zip(sides) {
        if let Some(p) = Plane::from_map_points(&s.points) {
            *pl = p;
        }
    }
    let planes = &planes[..count];
    let mut free = 0u64;
    let mut bb = Aabb::EMPTY;
    let reach = REACH / resolution.max_element();
    for (si, s) in sides.iter().enumerate().take(21) {
        let mut side_free = 0u64;
        for (k, p) in s.points.iter().enumerate() {
            let eps = 1e-6 * (1.0 + p.abs().max_element());
            // Two other planes through the point are enough to know it is a corner.
            let on = planes
                .iter()
                .enumerate()
                .filter(|&(j, pl)| j != si && pl.distance(*p).abs() <= eps)
                .take(2)
                .count();
            if on < 2 {
                side_free |= 1 << k;
            }
        }
        free |= side_free << (3 * si);
        for p in pull_in(s.points, side_free, reach) {
            bb.extend(p);
        }
    }
    (Aabb { min: bb.min * resolution, max: bb.max * resolution }, free)
}

/// The points of a side as they are written: a single point that is not a corner of
/// its brush (`free`, a bit per point) only sets the plane's direction, so it is moved
/// along the plane to within `reach` of the other two. Two brushes sharing a side move
/// it alike (the rule is symmetric in the other two points).
#[inline]
pub fn pull_in(mut p: [DVec3; 3], free: u64, reach: f64) -> [DVec3; 3] {
    if free.count_ones() == 1 {
        let k = free.trailing_zeros() as usize;
        let m = (p[(k + 1) % 3] + p[(k + 2) % 3]) * 0.5;
        let d = p[k] - m;
        let len = d.length();
        if len > reach {
            p[k] = m + d * (reach / len);
        }
    }
    p
}

/// A side on the plane `x[axis] = at` (map units) facing `+axis` (`up`) or `-axis`,
/// its points clockwise seen from outside.
fn cut_side(axis: usize, at: f64, up: bool, centre: DVec3) -> Side {
    let (u, v) = match axis {
        0 => (DVec3::Y, DVec3::Z),
        1 => (DVec3::Z, DVec3::X),
        _ => (DVec3::X, DVec3::Y),
    };
    // u x v = +axis; q3map2's normal is (p2 - p0) x (p1 - p0).
    let mut p0 = centre;
    p0[axis] = at;
    let (a, b) = if up { (u, v) } else { (v, u) };
    Side { points: [p0, p0 + b * 8.0, p0 + a * 8.0], surface: Surface::Hidden }
}

/// The part of `sides` on one side of `x[axis] = at` (`below`: the lower part), with
/// the sides that no longer touch it left out. `None` when nothing is left.
fn cut(sides: &[Side], axis: usize, at: f64, below: bool, centre: DVec3) -> Option<Vec<Side>> {
    let mut all: Vec<Side> = sides.to_vec();
    all.push(cut_side(axis, at, below, centre));
    let planes: Vec<Option<Plane>> = all.iter().map(|s| Plane::from_map_points(&s.points)).collect();
    let valid: Vec<Plane> = planes.iter().flatten().copied().collect();
    let (pts, _) = corners(&valid);
    if pts.len() < 4 {
        return None;
    }
    let kept: Vec<Side> = all
        .into_iter()
        .zip(&planes)
        .filter(|(_, p)| {
            p.is_some_and(|p| {
                pts.iter().filter(|q| p.distance(**q).abs() <= 1e-7 * (1.0 + q.abs().max_element())).count()
                    >= 3
            })
        })
        .map(|(s, _)| s)
        .collect();
    (kept.len() >= 4).then_some(kept)
}

/// Each side written through three of its own corners (the largest triangle), so a
/// part of a cut brush has no point outside it.
fn through_corners(sides: &mut [Side]) {
    let planes: Vec<Plane> = sides.iter().filter_map(|s| Plane::from_map_points(&s.points)).collect();
    if planes.len() != sides.len() {
        return;
    }
    let (pts, _) = corners(&planes);
    for (s, pl) in sides.iter_mut().zip(&planes) {
        if let Some(t) = largest_triangle(&on_plane(&pts, pl), pl) {
            s.points = t;
        }
    }
}

/// The corners `pts` lying on plane `pl`.
fn on_plane(pts: &[DVec3], pl: &Plane) -> Vec<DVec3> {
    pts.iter().copied().filter(|q| pl.distance(*q).abs() <= 1e-7 * (1.0 + q.abs().max_element())).collect()
}

/// The largest triangle of the points `on` (corners of a side on `pl`), oriented as the
/// side: `(p2 - p0) x (p1 - p0)` along its normal.
fn largest_triangle(on: &[DVec3], pl: &Plane) -> Option<[DVec3; 3]> {
    let mut best = (0.0, [0, 0, 0]);
    for i in 0..on.len() {
        for j in i + 1..on.len() {
            for k in j + 1..on.len() {
                let c = (on[k] - on[i]).cross(on[j] - on[i]);
                let area = c.length();
                if area > best.0 {
                    best = (area, if c.dot(pl.normal) > 0.0 { [i, j, k] } else { [i, k, j] });
                }
            }
        }
    }
    (best.0 > 0.0).then(|| best.1.map(|i| on[i]))
}

/// How far a plane through `p` moves at `x` (on it) when each point moves by one unit
/// across it: the sum of `x`'s barycentric coordinates' magnitudes (1 inside the
/// triangle, large far from a thin one).
fn lever(p: &[DVec3; 3], x: DVec3) -> f64 {
    let n = (p[1] - p[0]).cross(p[2] - p[0]);
    let a = n.length_squared();
    if a <= 0.0 {
        return f64::INFINITY;
    }
    let l0 = (p[1] - x).cross(p[2] - x).dot(n) / a;
    let l1 = (p[2] - x).cross(p[0] - x).dot(n) / a;
    l0.abs() + l1.abs() + (1.0 - l0 - l1).abs()
}

/// A written side's plane may move by at most this many map units at its corners from
/// the rounding of its points: far less than a snap ([`super::rules::SNAP`]).
const ROUNDING_MOVE: f64 = 1.0 / 512.0;

/// The sides of a brush whose written points, rounded by up to `half` file units each,
/// would move the side's plane by more than [`ROUNDING_MOVE`] at one of its corners
/// (three nearly collinear points, as a merged polygon's fitted plane can have, tilt
/// it far from them), written through their largest triangle of corners instead.
/// `None` when every side is fine as it is.
fn well_pointed(sides: &[Side], bounds: &Aabb, resolution: DVec3, half: f64) -> Option<Vec<Side>> {
    let limit = ROUNDING_MOVE * resolution.min_element() / half;
    let reach = bounds.size().length();
    // A side's corners lie within the brush's box: the lever there is at most
    // 1 + 2 reach / (the triangle's smallest height).
    let suspect = |s: &Side| {
        let p = s.points.map(|q| q * resolution);
        let n = (p[1] - p[0]).cross(p[2] - p[0]).length();
        let edge = p[0].distance(p[1]).max(p[1].distance(p[2])).max(p[2].distance(p[0]));
        n <= 0.0 || 1.0 + 2.0 * reach * edge / n > limit
    };
    if !sides.iter().any(suspect) {
        return None;
    }
    let planes: Vec<Plane> = sides.iter().filter_map(|s| Plane::from_map_points(&s.points)).collect();
    if planes.len() != sides.len() {
        return None;
    }
    let (pts, _) = corners(&planes);
    let worst = |p: &[DVec3; 3], on: &[DVec3]| {
        let p = p.map(|q| q * resolution);
        on.iter().map(|q| lever(&p, *q * resolution)).fold(0.0, f64::max)
    };
    let mut out: Option<Vec<Side>> = None;
    for (i, (s, pl)) in sides.iter().zip(&planes).enumerate() {
        if !suspect(s) {
            continue;
        }
        let on = on_plane(&pts, pl);
        let own = worst(&s.points, &on);
        if own <= limit {
            continue;
        }
        if let Some(t) = largest_triangle(&on, pl)
            && worst(&t, &on) * 2.0 < own
        {
            out.get_or_insert_with(|| sides.to_vec())[i].points = t;
        }
    }
    out
}

/// Cut a brush until every part is at most [`MAX_BRUSH_WIDTH`] file units wide.
fn split_wide<'a>(source: usize, sides: Vec<Side>, resolution: DVec3, out: &mut Vec<TBrush<'a>>) {
    let planes: Vec<Plane> = sides.iter().filter_map(|s| Plane::from_map_points(&s.points)).collect();
    let (pts, _) = corners(&planes);
    let extent = Aabb::from_points(pts.iter());
    let bounds = Aabb { min: extent.min * resolution, max: extent.max * resolution };
    let size = bounds.size();
    let axis = if size.x >= size.y && size.x >= size.z {
        0
    } else if size.y >= size.z {
        1
    } else {
        2
    };
    if size[axis] <= MAX_BRUSH_WIDTH || sides.len() + 1 > MAX_BRUSH_PLANES {
        let mut sides = sides;
        through_corners(&mut sides);
        let (bounds, free) = shape(&sides, resolution);
        out.push(TBrush { source, sides: Cow::Owned(sides), bounds, free });
        return;
    }
    // Cut at a whole file unit near the middle.
    let at = ((bounds.min[axis] + bounds.max[axis]) * 0.5).round() / resolution[axis];
    let centre = bounds.center() / resolution;
    for below in [true, false] {
        if let Some(part) = cut(&sides, axis, at, below, centre) {
            split_wide(source, part, resolution, out);
        }
    }
}

/// The resolution (file units a map unit, a power of two from `lo` to `hi`) that
/// makes a piece of [`BRUSHES_ACROSS`] brushes of the level's median width fill
/// [`GROUP_SPAN`]: fine for small brushes (fewer chance merges), coarse for large
/// ones (fewer pieces).
pub fn resolution_for(widths: &mut [f64], lo: f64, hi: f64) -> f64 {
    if widths.is_empty() {
        return hi;
    }
    let mid = widths.len() / 2;
    let (_, median, _) = widths.select_nth_unstable_by(mid, f64::total_cmp);
    let want = GROUP_SPAN / (BRUSHES_ACROSS * median.max(1e-9));
    want.log2().floor().exp2().clamp(lo, hi)
}

/// Brushes along the side of a full piece (a surface of 1,024 brushes is about 32
/// across; a little more leaves room).
const BRUSHES_ACROSS: f64 = 40.0;

/// The prisms of `level` as Torque brushes (the hull left out), wide ones cut, at
/// `resolution`, or at [`resolution_for`] their widths between `lo` and `hi`; with
/// coordinates written rounded by up to `half` file units, sides [`well_pointed`].
pub fn torque_brushes(
    level: &Level,
    resolution: Option<DVec3>,
    lo: f64,
    hi: f64,
    half: Option<f64>,
) -> (Vec<TBrush<'_>>, DVec3) {
    let shapes: Vec<(usize, Aabb, u64)> = level
        .brushes
        .par_iter()
        .enumerate()
        .filter(|(_, b)| b.source.is_surface())
        .map(|(i, b): (usize, &Brush)| {
            let (bounds, free) = shape(&b.sides, DVec3::ONE);
            (i, bounds, free)
        })
        .collect();
    let resolution = resolution.unwrap_or_else(|| {
        let mut widths: Vec<f64> = shapes.iter().map(|(_, b, _)| b.size().max_element()).collect();
        DVec3::splat(resolution_for(&mut widths, lo, hi))
    });
    let parts: Vec<Vec<TBrush<'_>>> = shapes
        .into_par_iter()
        .map(|(i, bounds, free)| {
            let b = &level.brushes[i];
            let bounds = Aabb { min: bounds.min * resolution, max: bounds.max * resolution };
            if bounds.size().max_element() <= MAX_BRUSH_WIDTH {
                match half.and_then(|h| well_pointed(&b.sides, &bounds, resolution, h)) {
                    None => vec![TBrush { source: i, sides: Cow::Borrowed(&b.sides[..]), bounds, free }],
                    Some(sides) => {
                        let (bounds, free) = shape(&sides, resolution);
                        vec![TBrush { source: i, sides: Cow::Owned(sides), bounds, free }]
                    }
                }
            } else {
                let mut out = Vec::new();
                split_wide(i, b.sides.clone(), resolution, &mut out);
                out
            }
        })
        .collect();
    (parts.into_iter().flatten().collect(), resolution)
}

/// Budgets of one piece.
#[derive(Clone, Copy, Debug)]
pub struct Budget {
    /// Brushes.
    pub brushes: usize,
    /// Planes (brush sides).
    pub planes: usize,
}

/// Recursive median split of brush centres along the longest axis until every group
/// keeps the budget and spans at most `2 * HALF_EXTENT` file units. Groups come out
/// depth first (lower half first), each in brush order: deterministic.
pub fn groups(brushes: &[TBrush<'_>], budget: Budget) -> Vec<Vec<u32>> {
    let centres: Vec<DVec3> = brushes.par_iter().map(|b| b.bounds.center()).collect();
    let mut idx: Vec<u32> = (0..brushes.len() as u32).collect();
    let mut out = Vec::new();
    if !idx.is_empty() {
        split(&mut idx, brushes, &centres, budget, &mut out);
    }
    out
}

fn split(
    idx: &mut [u32],
    brushes: &[TBrush<'_>],
    centres: &[DVec3],
    budget: Budget,
    out: &mut Vec<Vec<u32>>,
) {
    let planes: usize = idx.iter().map(|&i| brushes[i as usize].sides.len()).sum();
    let mut bb = Aabb::EMPTY;
    for &i in idx.iter() {
        bb.extend(brushes[i as usize].bounds.min);
        bb.extend(brushes[i as usize].bounds.max);
    }
    let fits =
        idx.len() <= budget.brushes && planes <= budget.planes && bb.size().max_element() <= GROUP_SPAN;
    if fits || idx.len() <= 1 {
        let mut g = idx.to_vec();
        g.sort_unstable();
        out.push(g);
        return;
    }
    let cb = Aabb::from_points(idx.iter().map(|&i| &centres[i as usize]));
    let size = cb.size();
    let axis = if size.x >= size.y && size.x >= size.z {
        0
    } else if size.y >= size.z {
        1
    } else {
        2
    };
    let order =
        |a: &u32, b: &u32| centres[*a as usize][axis].total_cmp(&centres[*b as usize][axis]).then(a.cmp(b));
    let over_budget = idx.len() > budget.brushes || planes > budget.planes;
    // Over the budget: halve the count (median). Only too wide: halve the extent, so
    // large brushes do not make many small groups.
    let mid = if over_budget {
        idx.len() / 2
    } else {
        let middle = (cb.min[axis] + cb.max[axis]) * 0.5;
        idx.sort_unstable_by(order);
        idx.partition_point(|&i| centres[i as usize][axis] < middle).clamp(1, idx.len() - 1)
    };
    idx.select_nth_unstable_by(mid, order);
    let (lo, hi) = idx.split_at_mut(mid);
    if halves_in_parallel(lo.len() + hi.len()) {
        // The halves on two threads, the upper half's groups appended after the lower's.
        let mut upper = Vec::new();
        rayon::join(
            || split(lo, brushes, centres, budget, out),
            || split(hi, brushes, centres, budget, &mut upper),
        );
        out.append(&mut upper);
    } else {
        split(lo, brushes, centres, budget, out);
        split(hi, brushes, centres, budget, out);
    }
}

/// Whether a split of this many brushes is worth running its halves in parallel.
#[inline]
fn halves_in_parallel(len: usize) -> bool {
    len >= 8192
}

/// A group's origin in file units: off the centre of its brushes' box by
/// [`ORIGIN_OFFSET`] of its size, in whole units.
pub fn origin(brushes: &[TBrush<'_>], group: &[u32]) -> DVec3 {
    let mut bb = Aabb::EMPTY;
    for &i in group {
        bb.extend(brushes[i as usize].bounds.min);
        bb.extend(brushes[i as usize].bounds.max);
    }
    (bb.center() + bb.size() * DVec3::from_array(ORIGIN_OFFSET)).round()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solid::box_brush;

    #[test]
    fn a_wide_brush_is_cut_into_parts_that_fit() {
        let b = box_brush(
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(20_000.0, 64.0, 32.0),
            [Surface::Visible; 6],
            true,
        );
        let mut out = Vec::new();
        split_wide(7, b.sides.clone(), DVec3::ONE, &mut out);
        assert_eq!(out.len(), 4, "20000 wide -> 4 parts of 5000");
        let mut total = 0.0;
        for p in &out {
            assert_eq!(p.source, 7);
            assert_eq!(p.sides.len(), 6, "a box cut across stays a box");
            assert!(p.bounds.size().x <= MAX_BRUSH_WIDTH);
            total += p.bounds.size().x;
            // The cut faces are hidden; the box's own faces keep their surface.
            let hidden = p.sides.iter().filter(|s| s.surface == Surface::Hidden).count();
            assert!((1..=2).contains(&hidden), "{hidden}");
        }
        assert!((total - 20_000.0).abs() < 1e-6);
    }

    /// Polygon brush 983 of the Surpac DTM (`mka_pd_stg4_202406_v1`, default options),
    /// map units: its drawn side's points are nearly collinear and 2.6 units apart,
    /// its face reaches 420 units from them.
    const POLYGON_983: [([[f64; 3]; 3], bool); 6] = [
        (
            [
                [4555.389335455632, -19389.439843443964, -990.7817599931589],
                [4544.797335455453, -19368.255843458508, -1004.8617599931588],
                [4554.498664544636, -19387.136156561042, -992.0022400068402],
            ],
            true,
        ),
        (
            [
                [4555.392000000924, -19389.439999997616, -990.7839999999997],
                [4554.495999999344, -19387.13600000739, -992.0],
                [4590.402624602624, -19388.555973726263, -1021.1479894207573],
            ],
            false,
        ),
        (
            [
                [4554.495999999344, -19387.13600000739, -992.0],
                [4544.800000000745, -19368.25600001216, -1004.8639999999996],
                [4580.706624604025, -19369.67597373103, -1034.011989420757],
            ],
            false,
        ),
        (
            [
                [4544.800000000745, -19368.25600001216, -1004.8639999999996],
                [4283.679999999702, -19417.79199999571, -1312.0],
                [4594.2856981473815, -19436.592902891458, -1573.037580664954],
            ],
            false,
        ),
        (
            [
                [4283.679999999702, -19417.79199999571, -1312.0],
                [4555.392000000924, -19389.439999997616, -990.7839999999997],
                [4606.123800347028, -19436.885163465966, -1583.0653283450831],
            ],
            false,
        ),
        (
            [
                [4590.770976652055, -19391.518669124132, -1020.5260914375675],
                [4589.880305741059, -19389.21498224121, -1021.7465714512489],
                [4580.178976651876, -19370.334669138676, -1034.6060914375676],
            ],
            false,
        ),
    ];

    #[test]
    fn a_drawn_side_through_nearly_collinear_points_is_written_through_its_corners() {
        let sides: Vec<Side> = POLYGON_983
            .iter()
            .map(|(p, drawn)| Side {
                points: p.map(DVec3::from_array),
                surface: if *drawn { Surface::Visible } else { Surface::Hidden },
            })
            .collect();
        // The piece of that brush: 0.25 file units a map unit, 4 decimals.
        let (res, half) = (DVec3::splat(0.25), 0.5e-4);
        let (bounds, _) = shape(&sides, res);
        let far = DVec3::new(4283.68, -19417.792, -1312.0);
        // How far the written (rounded) plane of side 0 is from that corner, map units.
        let written_off = |p: [DVec3; 3]| {
            let w = p.map(|q| (q * res * 1e4).round() / 1e4 / res);
            Plane::from_map_points(&w).expect("a plane").distance(far).abs()
        };
        let before = written_off(sides[0].points);
        assert!(before > 0.05, "{before}");
        let fixed = well_pointed(&sides, &bounds, res, half).expect("side 0 re-pointed");
        // The drawn side and the bottom (as thin a triangle) change, to three of their
        // corners on the same plane; the other sides stay.
        assert_ne!(fixed[0].points, sides[0].points);
        assert_ne!(fixed[5].points, sides[5].points);
        assert_eq!(fixed[1..5], sides[1..5]);
        let bottom = Plane::from_map_points(&sides[5].points).expect("a plane");
        assert!(fixed[5].points.iter().all(|p| bottom.distance(*p).abs() < 1e-6));
        let level = Plane::from_map_points(&sides[0].points).expect("a plane");
        let new = Plane::from_map_points(&fixed[0].points).expect("a plane");
        assert!(new.normal.dot(level.normal) > 1.0 - 1e-12);
        for p in fixed[0].points {
            assert!(level.distance(p).abs() < 1e-6);
        }
        let after = written_off(fixed[0].points);
        // 0.0034 (from 0.19): well within what the test leaves beside a 1/16 snap.
        assert!(after < 0.005 && after * 50.0 < before, "{after} {before}");
        // Written through its corners, the brush is left as it is.
        assert!(well_pointed(&fixed, &bounds, res, half).is_none());
    }

    #[test]
    fn resolution_follows_the_brush_size() {
        // 40 brushes of 40 map units span 1,600: 6,200 / 1,600 = 3.9 -> 2.
        assert_eq!(resolution_for(&mut [40.0; 9], 1.0, 8.0), 2.0);
        assert_eq!(resolution_for(&mut [4.0, 5.0, 400.0], 1.0, 8.0), 8.0);
        assert_eq!(resolution_for(&mut [1000.0; 3], 0.125, 8.0), 0.125);
        assert_eq!(resolution_for(&mut [1000.0; 3], 1.0, 8.0), 1.0);
        assert_eq!(resolution_for(&mut [], 1.0, 8.0), 8.0);
    }

    #[test]
    fn groups_keep_their_budget_and_extent() {
        let brushes: Vec<TBrush<'_>> = (0..100)
            .map(|i| {
                let lo = DVec3::new(i as f64 * 300.0, 0.0, 0.0);
                let bounds = Aabb { min: lo, max: lo + DVec3::splat(100.0) };
                TBrush { source: i, sides: Cow::Owned(Vec::new()), bounds, free: 0 }
            })
            .collect();
        let g = groups(&brushes, Budget { brushes: 40, planes: usize::MAX });
        assert!(g.iter().all(|g| g.len() <= 40));
        for grp in &g {
            let o = origin(&brushes, grp);
            for &i in grp {
                let b = &brushes[i as usize].bounds;
                assert!((b.min - o).abs().max_element() <= HALF_EXTENT - REACH);
                assert!((b.max - o).abs().max_element() <= HALF_EXTENT - REACH);
            }
        }
        let mut all: Vec<u32> = g.concat();
        all.sort_unstable();
        assert_eq!(all, (0..100).collect::<Vec<u32>>());
        // 30,000 units long: at least 5 groups of at most 6,200.
        assert!(g.len() >= 5);
    }
}
