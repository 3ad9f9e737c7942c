//! bspc's plane reserve: hidden brushes that give a small level's `.bsp` enough planes for
//! the bot navigation bspc builds from it.
//!
//! bspc (id's Quake III tool, github TTimo/bspc) sizes its table of bot-navigation planes
//! to the number of planes it read from the `.bsp` (`aas_store.c`, `AAS_InitMaxAAS`:
//! `max_planes = nummapplanes`) and stops with "ERROR: AAS_MAX_PLANES" when the table is
//! full. Each plane goes into the table once, as a pair (the plane and its flip), looked
//! up by a hash (`AAS_GetPlane`), except one kind: an axial plane asked for facing
//! negative first (normal -x or -y) is stored with the positive one first and *never
//! hashed*, so every later face on it takes a new pair, until the positive one is asked
//! for. Such planes come from the gravitational subdivision (`aas_gsubdiv.c`): bspc cuts
//! each air area that holds both ground and a drop by a vertical plane along the edge of
//! the ground face, and on an edge that runs along x or y that plane is axial, half of
//! them facing negative. A level of few brushes (few planes in the `.bsp`) whose ground
//! has many such edges (flat plates along the axes, the bots' floor's boxes over drops)
//! then needs more than its `.bsp` gives: ezdxf_3dface_r2018's 34 brushes gave 350, its
//! bot navigation needed 708 (bspc stored 708 with the reserve, 2026-12-17).
//!
//! The reserve counts the ledges along the axes in the ground bspc reads and, where they
//! outnumber the level's distinct planes ([`LEDGES_PER_PLANE`]), adds small 16-sided
//! detail prisms inside the hull's floor slab until the distinct planes are
//! [`PLANES_PER_EDGE`] per such ledge, each side a plane of its own (never axial, never
//! another's): solid inside solid, no drawn face, no bot area, only planes in the `.bsp`.
//!
//! Measured (bspc on the levels of main 466098c, 2026-12-17; ledges and planes as
//! [`axial_ledges`] and [`distinct_planes`] count them): ezdxf_3dface_r2018 94 ledges on
//! 68 planes, no `.aas` (table 350); ezdxf_uncommon_mesh_polyface_r2018 36 on 61 (bspc
//! stored 226 planes), dxfrs_diamond-bin 8 on 26 (118), ezdxf_minimal_r10_3dface 6 on 22
//! (72), every other level without a bots' floor none. A reserve where it is not needed
//! is no help and changes bspc's areas (ezdxf_uncommon_mesh with 6 prisms: 8 warnings), so
//! only the first gets one: 20 prisms, bspc stores 708 planes with no warning.

use super::{Brush, BrushSource, Side, Surface, brush_faces, brush_vertices};
use crate::geom::{Aabb, DVec3};
use crate::spatial::Bvh;
use std::collections::BTreeSet;
use std::ops::ControlFlow;

/// Distinct planes a level with a reserve gets per axial ledge of the ground bspc reads.
/// bspc's table holds about 5 entries per distinct plane of the `.bsp` (350 for
/// ezdxf_3dface's 68: each plane and its flip, and the planes bspc adds when it expands the
/// brushes by the bots' boxes), and ezdxf_3dface's navigation needed 708 for its 94 ledges
/// (7.5 a ledge): 4 planes a ledge (20 prisms, 388 planes) leave a margin of about 2.5.
pub const PLANES_PER_EDGE: usize = 4;

/// A level gets a reserve only when its axial ledges are more than this many per distinct
/// plane: ezdxf_3dface_r2018 (1.38, no `.aas` without one) does, ezdxf_uncommon_mesh (0.59,
/// bspc builds it with room to spare) does not.
pub const LEDGES_PER_PLANE: usize = 1;

/// Sides of a reserve prism's plan (each a plane), and its radius and height in map units.
const SIDES: usize = 16;
const RADIUS: f64 = 32.0;
const SPACING: f64 = 80.0;

/// bspc's ground: an upward face steeper than this is a wall (`phys_maxsteepness`).
const GROUND_NZ: f64 = 0.7;

/// A normal bspc snaps to an axis: a component within this of +-1 (map.c `SnapVector`,
/// `NORMAL_EPSILON` 0.0001; a little wider here).
const AXIAL: f64 = 1e-3;

/// What [`reserve`] found and added.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Reserve {
    /// Axial ledges of the ground bspc reads ([`axial_ledges`]).
    pub axial_edges: usize,
    /// Distinct planes of the level before the reserve.
    pub planes: usize,
    /// The reserve's prisms (each [`SIDES`] + 2 sides, `SIDES` planes of their own).
    pub brushes: Vec<Brush>,
}

/// The distinct planes of `brushes` (a plane and its flip count once; normals within
/// 1e-5, distances within 0.01 are one, as q3map2 welds them).
pub fn distinct_planes<'a>(brushes: impl IntoIterator<Item = &'a Brush>) -> usize {
    let mut set = BTreeSet::new();
    for b in brushes {
        for s in &b.sides {
            let [p0, p1, p2] = s.points;
            let Some(mut n) = (p2 - p0).cross(p1 - p0).try_normalize() else { continue };
            let mut d = n.dot(p0);
            // One orientation: the first clear component positive.
            let first = [n.x, n.y, n.z].into_iter().find(|c| c.abs() > 1e-9).unwrap_or(0.0);
            if first < 0.0 {
                n = -n;
                d = -d;
            }
            let q = |v: f64, step: f64| (v / step).round() as i64;
            set.insert((q(n.x, 1e-5), q(n.y, 1e-5), q(n.z, 1e-5), q(d, 0.01)));
        }
    }
    set.len()
}

/// Ledges along the axes: edges of the ground faces (outward normal up past
/// [`GROUND_NZ`]) of `ground` that run along x or y with no brush of `ground` or `walls`
/// just past them (2 units out, 2 down: air, a drop), where bspc's gravitational
/// subdivision would cut by an axial plane. An edge against a neighbour's side (the next
/// box of a floor one step up, the hull's wall) is no ledge.
pub fn axial_ledges(ground: &[&Brush], walls: &[&Brush]) -> usize {
    let solids: Vec<Vec<(DVec3, f64)>> = ground.iter().chain(walls).map(|b| planes(b)).collect();
    let boxes: Vec<Aabb> =
        ground.iter().chain(walls).map(|b| Aabb::from_points(&brush_vertices(b))).collect();
    let bvh = Bvh::new(&boxes);
    let inside = |q: DVec3| {
        bvh.query_point(q, |i| {
            if solids[i as usize].iter().all(|(n, d)| n.dot(q) <= *d + 1e-6) {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        })
        .is_break()
    };
    let mut n = 0;
    for b in ground {
        for (_, corners) in brush_faces(b) {
            if corners.len() < 3 {
                continue;
            }
            let normal = (corners[1] - corners[0]).cross(corners[2] - corners[0]).normalize_or_zero();
            if normal.z <= GROUND_NZ {
                continue;
            }
            let centre = corners.iter().fold(DVec3::ZERO, |a, p| a + *p) / corners.len() as f64;
            for (k, a) in corners.iter().enumerate() {
                let d = corners[(k + 1) % corners.len()] - *a;
                let h = (d.x * d.x + d.y * d.y).sqrt();
                if !(h > 0.0 && (d.x.abs() / h > 1.0 - AXIAL || d.y.abs() / h > 1.0 - AXIAL)) {
                    continue;
                }
                let mid = *a + d * 0.5;
                let mut out = DVec3::new(d.y, -d.x, 0.0) / h;
                if out.dot(mid - centre) < 0.0 {
                    out = -out;
                }
                if !inside(mid + out * 2.0 - DVec3::Z * 2.0) {
                    n += 1;
                }
            }
        }
    }
    n
}

/// A brush's planes as (outward unit normal, distance).
fn planes(b: &Brush) -> Vec<(DVec3, f64)> {
    b.sides
        .iter()
        .filter_map(|s| {
            let [p0, p1, p2] = s.points;
            let n = (p2 - p0).cross(p1 - p0).try_normalize()?;
            Some((n, n.dot(p0)))
        })
        .collect()
}

/// The reserve a level needs: `all` every brush it writes (all their planes go into the
/// `.bsp`), `ground` the ones bspc builds the bot navigation from other than the hull
/// (the surface's, or the bots' floor's), `walls` the hull, `floor` the hull's floor
/// slab (its corners) the prisms go in.
pub fn reserve<'a>(
    all: impl IntoIterator<Item = &'a Brush>,
    ground: &[&Brush],
    walls: &[&Brush],
    floor: (DVec3, DVec3),
) -> Reserve {
    let planes = distinct_planes(all);
    let axial_edges = axial_ledges(ground, walls);
    let want = axial_edges * PLANES_PER_EDGE;
    let mut out = Reserve { axial_edges, planes, brushes: Vec::new() };
    if axial_edges <= LEDGES_PER_PLANE * planes || want <= planes {
        return out;
    }
    let count = (want - planes).div_ceil(SIDES);
    let (lo, hi) = floor;
    // Rows of prisms along x inside the slab, a sixth of its height clear of its faces.
    let margin = RADIUS + 2.0;
    let per_row = (((hi.x - lo.x - 2.0 * margin) / SPACING).floor() as usize + 1).max(1);
    let rows = (((hi.y - lo.y - 2.0 * margin) / SPACING).floor() as usize + 1).max(1);
    let count = count.min(per_row * rows);
    let clear = (hi.z - lo.z) / 6.0;
    let (z0, z1) = (lo.z + clear, hi.z - clear);
    for i in 0..count {
        let c = DVec3::new(
            lo.x + margin + SPACING * (i % per_row) as f64,
            lo.y + margin + SPACING * (i / per_row) as f64,
            0.0,
        );
        // Each prism turned by its own share of a side's angle, in [0.25, 0.75) of it: no
        // two prisms share a normal, and no side's normal is within 5.6 degrees of an axis.
        let turn = 0.25 + 0.5 * i as f64 / count as f64;
        out.brushes.push(prism(c, z0, z1, turn));
    }
    out
}

/// A detail prism of [`SIDES`] sides round `c` between `z0` and `z1`, its sides' normals
/// at `k + turn` sides' angles from +x.
fn prism(c: DVec3, z0: f64, z1: f64, turn: f64) -> Brush {
    let step = std::f64::consts::TAU / SIDES as f64;
    // Corners rounded to 1/16 unit, written exactly, so the sides are exactly these planes.
    let round = |v: f64| (v * 16.0).round() / 16.0;
    let corner = |k: usize| {
        let a = step * (k as f64 - 0.5 + turn);
        DVec3::new(round(c.x + RADIUS * a.cos()), round(c.y + RADIUS * a.sin()), 0.0)
    };
    let at = |p: DVec3, z: f64| DVec3::new(p.x, p.y, z);
    let hidden = Surface::Hidden;
    let mut sides: Vec<Side> = (0..SIDES)
        .map(|k| {
            let (a, b) = (corner(k), corner((k + 1) % SIDES));
            // (p2 - p0) x (p1 - p0) points out: p0 = a up, p1 = b up, p2 = a down.
            Side { points: [at(a, z1), at(b, z1), at(a, z0)], surface: hidden }
        })
        .collect();
    let o = DVec3::new(c.x.round(), c.y.round(), 0.0);
    sides.push(Side { points: [at(o, z1), at(o + DVec3::Y, z1), at(o + DVec3::X, z1)], surface: hidden });
    sides.push(Side { points: [at(o, z0), at(o + DVec3::X, z0), at(o + DVec3::Y, z0)], surface: hidden });
    Brush { sides, detail: true, source: BrushSource::Reserve }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solid::{box_brush, check_brush};

    #[test]
    fn a_reserve_prism_is_a_sane_brush_of_sixteen_planes_of_its_own() {
        let b = prism(DVec3::new(100.0, -40.0, 0.0), -8188.0, -8176.0, 0.25);
        assert_eq!(b.sides.len(), 18);
        assert!(check_brush(&b).is_empty(), "{:?}", check_brush(&b));
        assert_eq!(distinct_planes([&b]), 18);
        // No side axial: the plan's sides are 5.6 degrees or more off any axis.
        assert_eq!(axial_ledges(&[&b], &[]), 0);
    }

    #[test]
    fn a_plate_along_the_axes_has_four_axial_ground_edges_and_needs_a_reserve() {
        let h = [Surface::Hidden; 6];
        let plates: Vec<Brush> = (0..3)
            .map(|i| {
                let x = 1000.0 * i as f64;
                box_brush(DVec3::new(x, 0.0, 0.0), DVec3::new(x + 500.0, 500.0, 64.0), h, true)
            })
            .collect();
        // Three boxes: 3 x planes each (x0, x1), shared y and z planes: 6 + 2 + 2.
        assert_eq!(distinct_planes(&plates), 10);
        let refs: Vec<&Brush> = plates.iter().collect();
        assert_eq!(axial_ledges(&refs, &[]), 12);
        let floor = (DVec3::new(-64.0, -64.0, -80.0), DVec3::new(3000.0, 600.0, -64.0));
        let r = reserve(&plates, &refs, &[], floor);
        assert_eq!((r.axial_edges, r.planes), (12, 10));
        // 48 planes wanted, 38 missing: 3 prisms of 16.
        assert_eq!(r.brushes.len(), 3);
        let mut all = plates.clone();
        all.extend(r.brushes.iter().cloned());
        assert_eq!(distinct_planes(&all), 10 + 3 * 16 + 2);
        for b in &r.brushes {
            assert!(check_brush(b).is_empty());
            assert!(b.sides.iter().flat_map(|s| s.points).all(|p| p.z > -80.0 && p.z < -64.0));
        }
    }

    #[test]
    fn a_plate_with_fewer_ledges_than_planes_gets_no_reserve() {
        let h = [Surface::Hidden; 6];
        let plate = box_brush(DVec3::ZERO, DVec3::new(500.0, 500.0, 64.0), h, true);
        let floor = (DVec3::new(-64.0, -64.0, -80.0), DVec3::new(600.0, 600.0, -64.0));
        // 4 ledges on 6 planes: 16 planes would be 4 a ledge, but bspc has room (ledges
        // no more than the planes).
        let r = reserve([&plate], &[&plate], &[], floor);
        assert_eq!(r, Reserve { axial_edges: 4, planes: 6, brushes: Vec::new() });
    }

    #[test]
    fn steps_up_against_a_neighbour_or_a_wall_are_no_ledges() {
        let h = [Surface::Hidden; 6];
        // Two boxes side by side, the second a step (18) higher, against a wall at x = 200.
        let low = box_brush(DVec3::new(0.0, 0.0, 0.0), DVec3::new(100.0, 100.0, 18.0), h, true);
        let high = box_brush(DVec3::new(100.0, 0.0, 0.0), DVec3::new(200.0, 100.0, 36.0), h, true);
        let wall = box_brush(DVec3::new(200.0, -16.0, -16.0), DVec3::new(216.0, 116.0, 500.0), h, false);
        // The low box: 3 ledges (its +x edge is against the high box's side); the high
        // box: 3 (its +x edge is against the wall).
        assert_eq!(axial_ledges(&[&low, &high], &[&wall]), 6);
        assert_eq!(axial_ledges(&[&low, &high], &[]), 7);
    }

    #[test]
    fn ground_off_the_axes_needs_no_reserve() {
        let b = prism(DVec3::ZERO, 0.0, 64.0, 0.2);
        let r = reserve([&b], &[&b], &[], (DVec3::splat(-100.0), DVec3::splat(100.0)));
        assert_eq!(r, Reserve { axial_edges: 0, planes: 18, brushes: Vec::new() });
    }
}
