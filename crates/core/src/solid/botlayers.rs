//! The bots' floor of a level seen from inside (extruded: underground workings, a closed
//! surface, or an open one the player is under), issue 6: where [`super::botclip`]'s
//! height field has one floor a cell, this one gives each cell one floor a level of
//! drifts over it, and fills the rock between them.
//!
//! Along the vertical line through a cell's centre the surface's crossings, lowest
//! first, alternate between rock and air: the visible side of each faces the air (the
//! mesh is flipped so it is the front), so an upward-facing crossing is a floor under
//! air and a downward-facing one a roof over it. Each stretch of air at the centre is a
//! layer; its floor is the lowest point over the cell of the upward-facing surface
//! between the roof below and its own roof (and at most a cell under the floor at the
//! centre: a drift beside and under this one is not its floor), rounded down to whole
//! [`STEP`]s above the hull's floor, and its roof the highest point over the cell of the
//! downward-facing surface between its floor and the next floor (at most a cell over the
//! roof at the centre), rounded up to whole steps, at least [`PLAYER_HEIGHT`] over the
//! floor. Everything else in the column (the rock under the
//! lowest floor down to the hull's floor, between one roof and the next floor, over the
//! highest roof up to the hull's top; the whole column where its centre is in rock) is
//! `common/botclip`. A crossing whose rock side is air too (two crossings facing the same
//! way in a row: a surface of stacked plates, or one whose orientation is not consistent)
//! still has its prism behind it, solid in the game: that prism (the brush depth along the
//! crossing's normal, as a vertical thickness, no farther than the next crossing) splits
//! the air, its top a floor or its bottom a roof, so a plate over air is ground for the bots
//! as it is for a player. So a floor box reaches down only to the roof of the drift under it,
//! never into that drift, bspc's air holds all the player's air of the cell (floors
//! rounded down, roofs up) and the drifts' walls are walls for the bots too. Slabs of the
//! same bottom and top are merged greedily into rectangles as [`super::botclip`] does;
//! every plane is axial, on whole-number coordinates, and shared.
//!
//! Measured in docs/benchmarks.md ("The bots' floor in layers").

use super::botclip::{BOT_CELL, BOT_MAX_BOXES, BOT_MAX_CELLS, BotFloor, STEP, height_at, rectangles, span};
use super::{Surface, box_brush};
use crate::geom::{Aabb, DVec3, Plane, Polygon};
use crate::mesh::Mesh;
use std::collections::BTreeMap;

/// The height a standing player needs (map units; Quake III's box is 56 high, bspc's
/// standing bot box the same): a layer's roof is at least this over its floor.
pub const PLAYER_HEIGHT: f64 = 56.0;

/// A slab's top that is the hull's top.
const TOP: i64 = i64::MAX;

/// A triangle: its corners, whether it faces up, its prism's vertical thickness.
type Tri = ([DVec3; 3], bool, f64);

/// One stretch of air over a cell's centre: its floor and roof at the centre (None: the
/// hull's floor or top), and over the whole cell the lowest floor and highest roof.
#[derive(Clone, Copy)]
struct Layer {
    floor: Option<f64>,
    roof: Option<f64>,
    lowest: f64,
    highest: f64,
}

/// The bots' floor in layers of `mesh` (map units, visible side in front, seen from
/// inside) inside the hull's inner box `inside`. `closed`: the surface has no border, so
/// a column its centre line does not cross is rock (filled); otherwise it is open air
/// (left empty). The grid is [`BOT_CELL`], doubled until it has at most
/// [`BOT_MAX_CELLS`] cells and the floor at most [`BOT_MAX_BOXES`] boxes; a closed
/// surface's grid covers `inside`, an open one's the surface's plan.
/// `depth`: the brush depth behind the surface (map units), the prisms' thickness.
pub fn bot_layers(mesh: &Mesh, inside: &Aabb, closed: bool, depth: f64) -> BotFloor {
    let tris: Vec<Tri> = (0..mesh.triangles.len())
        .map(|t| mesh.corners(t))
        .filter_map(|t @ [a, b, c]| {
            let det = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
            // The prism's vertical thickness: the depth over the normal's vertical share.
            let nz = ((b - a).cross(c - a).normalize_or_zero().z).abs();
            (det.abs() > 1e-9).then_some((t, det > 0.0, depth / nz.max(1e-9)))
        })
        .collect();
    if tris.is_empty() || !inside.min.is_finite() || !inside.max.is_finite() {
        return BotFloor { cell: BOT_CELL, ..BotFloor::default() };
    }
    let plan = if closed {
        *inside
    } else {
        let mut plan = Aabb::EMPTY;
        tris.iter().for_each(|(t, ..)| t.iter().for_each(|p| plan.extend(*p)));
        plan
    };
    let mut cell = BOT_CELL;
    while span(plan.min.x, plan.max.x, cell) * span(plan.min.y, plan.max.y, cell) > BOT_MAX_CELLS {
        cell *= 2.0;
    }
    loop {
        let floor = layers_on_grid(&tris, &plan, inside, cell, closed);
        if floor.brushes.len() <= BOT_MAX_BOXES {
            return floor;
        }
        cell *= 2.0;
    }
}

/// Whole steps above `z0` at or under `z`.
fn steps_down(z: f64, z0: f64) -> i64 {
    let mut k = ((z - z0) / STEP).floor() as i64;
    if z0 + k as f64 * STEP > z {
        k -= 1;
    }
    k
}

/// Whole steps above `z0` at or over `z`.
fn steps_up(z: f64, z0: f64) -> i64 {
    let mut k = ((z - z0) / STEP).ceil() as i64;
    if z0 + (k as f64) * STEP < z {
        k += 1;
    }
    k
}

/// The part of polygon `poly` between heights `lo` and `hi` (either may be infinite).
fn between(mut poly: Polygon, lo: f64, hi: f64) -> Polygon {
    if lo.is_finite() {
        poly.clip(&Plane { normal: DVec3::NEG_Z, dist: -lo }, 0.0);
    }
    if hi.is_finite() {
        poly.clip(&Plane { normal: DVec3::Z, dist: hi }, 0.0);
    }
    poly
}

/// The air over one cell's centre from the surface's crossings there (height, whether
/// it faces up, its prism's vertical thickness), in layers lowest first.
fn air(mut crossings: Vec<(f64, bool, f64)>, closed: bool) -> Vec<Layer> {
    crossings.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    // A centre on a shared edge meets both triangles: one crossing.
    crossings.dedup_by(|b, a| a.1 == b.1 && (b.0 - a.0).abs() < 1e-6);
    let m = crossings.len();
    if m == 0 {
        return if closed {
            Vec::new()
        } else {
            vec![Layer { floor: None, roof: None, lowest: f64::NAN, highest: f64::NAN }]
        };
    }
    // The solid stretches: the rock the crossings' facing gives (a gap neither faces), and
    // each crossing's prism behind it, no farther than the next crossing that way.
    let mut solid: Vec<(f64, f64)> = Vec::with_capacity(2 * m + 1);
    for g in 0..=m {
        let is_air = (g > 0 && crossings[g - 1].1) || (g < m && !crossings[g].1);
        if !is_air {
            let lo = if g > 0 { crossings[g - 1].0 } else { f64::NEG_INFINITY };
            let hi = if g < m { crossings[g].0 } else { f64::INFINITY };
            solid.push((lo, hi));
        }
    }
    for (g, &(z, up, thick)) in crossings.iter().enumerate() {
        if up {
            let below = if g > 0 { crossings[g - 1].0 } else { f64::NEG_INFINITY };
            solid.push(((z - thick).max(below), z));
        } else {
            let above = crossings.get(g + 1).map_or(f64::INFINITY, |c| c.0);
            solid.push((z, (z + thick).min(above)));
        }
    }
    solid.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    // Air is what the merged solid stretches leave.
    let mut layers: Vec<Layer> = Vec::new();
    let mut top = f64::NEG_INFINITY;
    let mut push = |lo: f64, hi: f64| {
        let floor = lo.is_finite().then_some(lo);
        let roof = hi.is_finite().then_some(hi);
        layers.push(Layer {
            floor,
            roof,
            lowest: floor.unwrap_or(f64::NAN),
            highest: roof.unwrap_or(f64::NAN),
        });
    };
    for (lo, hi) in solid {
        // Air from the top of the solid so far (the hull's floor at first) to this stretch.
        if lo > top {
            push(top, lo);
        }
        top = top.max(hi);
    }
    if top < f64::INFINITY {
        push(top, f64::INFINITY);
    }
    layers
}

/// [`bot_layers`] on one grid: the triangles `tris` (corners, whether they face up),
/// the grid over `plan`.
fn layers_on_grid(tris: &[Tri], plan: &Aabb, inside: &Aabb, cell: f64, closed: bool) -> BotFloor {
    let (x0, y0) = ((plan.min.x / cell).floor() * cell, (plan.min.y / cell).floor() * cell);
    let (nx, ny) = (span(plan.min.x, plan.max.x, cell), span(plan.min.y, plan.max.y, cell));
    let index = |v: f64, v0: f64, n: usize| (((v - v0) / cell).floor().max(0.0) as usize).min(n - 1);
    let cells_of = |t: &[DVec3; 3]| {
        let (lo, hi) =
            t.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
        (index(lo.x, x0, nx)..=index(hi.x, x0, nx), index(lo.y, y0, ny)..=index(hi.y, y0, ny))
    };
    let corner = |i: usize, j: usize| [x0 + i as f64 * cell, y0 + j as f64 * cell];
    // The crossings of each cell's centre line.
    let mut crossings: Vec<Vec<(f64, bool, f64)>> = vec![Vec::new(); nx * ny];
    for (t, up, thick) in tris {
        let (is, js) = cells_of(t);
        for j in js {
            for i in is.clone() {
                let c = corner(i, j);
                if let Some(z) = height_at(*t, [c[0] + cell / 2.0, c[1] + cell / 2.0]) {
                    crossings[j * nx + i].push((z, *up, *thick));
                }
            }
        }
    }
    let mut layers: Vec<Vec<Layer>> = crossings.into_iter().map(|c| air(c, closed)).collect();
    // Over the whole cell: each floor's lowest point between the roof under it and its
    // own roof, each roof's highest point between its floor and the next floor.
    for (t, up, _) in tris {
        let (is, js) = cells_of(t);
        for j in js {
            for i in is.clone() {
                let ls = &mut layers[j * nx + i];
                if ls.is_empty() {
                    continue;
                }
                let (lo, hi) = (corner(i, j), corner(i + 1, j + 1));
                let mut poly = Polygon::triangle(*t);
                for (normal, dist) in
                    [(DVec3::NEG_X, -lo[0]), (DVec3::X, hi[0]), (DVec3::NEG_Y, -lo[1]), (DVec3::Y, hi[1])]
                {
                    poly.clip(&Plane { normal, dist }, 0.0);
                }
                if poly.points().is_empty() {
                    continue;
                }
                for k in 0..ls.len() {
                    let l = ls[k];
                    if *up && let Some(f) = l.floor {
                        let under = if k > 0 { ls[k - 1].roof.unwrap_or(f) } else { f64::NEG_INFINITY };
                        let under = under.max(f - cell);
                        let part = between(poly, under, l.roof.unwrap_or(f64::INFINITY));
                        let low = part.points().iter().fold(f64::INFINITY, |a, p| a.min(p.z));
                        ls[k].lowest = ls[k].lowest.min(low);
                    }
                    if !*up && let Some(r) = l.roof {
                        let next = ls.get(k + 1).and_then(|n| n.floor).unwrap_or(f64::INFINITY).min(r + cell);
                        let part = between(poly, l.floor.unwrap_or(r), next);
                        let high = part.points().iter().fold(f64::NEG_INFINITY, |a, p| a.max(p.z));
                        ls[k].highest = ls[k].highest.max(high);
                    }
                }
            }
        }
    }
    let (z0, z1) = (inside.min.z, inside.max.z);
    let head = (PLAYER_HEIGHT / STEP).ceil() as i64;
    let mut floor = BotFloor { cell, ..BotFloor::default() };
    let mut sum = 0.0;
    // Each cell's solid slabs (bottom, top) in whole steps over the hull's floor.
    let mut slabs: BTreeMap<(i64, i64), Vec<usize>> = BTreeMap::new();
    for (c, ls) in layers.iter().enumerate() {
        if ls.is_empty() {
            if closed {
                slabs.entry((0, TOP)).or_default().push(c);
            }
            continue;
        }
        floor.layers = floor.layers.max(ls.iter().filter(|l| l.floor.is_some()).count());
        let mut bottom = Some(0);
        for l in ls {
            let f = l.floor.map_or(0, |_| steps_down(l.lowest, z0).max(0));
            if let Some(centre) = l.floor {
                let d = centre - (z0 + f as f64 * STEP);
                floor.cells += 1;
                floor.deepest = floor.deepest.max(d);
                sum += d;
            }
            if let Some(b) = bottom
                && f > b
            {
                slabs.entry((b, f)).or_default().push(c);
            }
            bottom = l.roof.map(|_| steps_up(l.highest, z0).max(f + head));
        }
        if let Some(b) = bottom
            && z0 + (b as f64) * STEP < z1
        {
            slabs.entry((b, TOP)).or_default().push(c);
        }
    }
    if floor.cells > 0 {
        floor.mean_depth = sum / floor.cells as f64;
    }
    // Greedy rectangles of each slab.
    let mut mark = vec![0usize; nx * ny];
    let mut used = vec![0usize; nx * ny];
    for (id, ((b, t), cells)) in slabs.iter().enumerate() {
        let id = id + 1;
        cells.iter().for_each(|&c| mark[c] = id);
        for [i, j, w, h] in rectangles(nx, cells.iter().copied(), &mut used, id, |_, c| mark[c] == id) {
            let (lo, hi) = (corner(i, j), corner(i + w, j + h));
            let lo = DVec3::new(lo[0].max(inside.min.x), lo[1].max(inside.min.y), z0 + *b as f64 * STEP);
            let top = if *t == TOP { z1 } else { (z0 + *t as f64 * STEP).min(z1) };
            let hi = DVec3::new(hi[0].min(inside.max.x), hi[1].min(inside.max.y), top);
            if hi.x - lo.x >= 1.0 && hi.y - lo.y >= 1.0 && hi.z - lo.z >= 1.0 {
                floor.brushes.push(box_brush(lo, hi, [Surface::BotClip; 6], true));
            }
        }
    }
    floor
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solid::brush_vertices;

    /// A closed box seen from inside (every triangle faces into it), as the pipeline
    /// hands an extruded drift over: two triangles a side.
    fn drift(v: &mut Vec<DVec3>, t: &mut Vec<[u32; 3]>, lo: DVec3, hi: DVec3) {
        let b = v.len() as u32;
        for k in 0..8 {
            v.push(DVec3::new(
                if k & 1 == 0 { lo.x } else { hi.x },
                if k & 2 == 0 { lo.y } else { hi.y },
                if k & 4 == 0 { lo.z } else { hi.z },
            ));
        }
        // Outward-wound quads of the unit cube's corners, reversed to face inwards.
        for q in [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]] {
            t.push([b + q[0], b + q[2], b + q[1]]);
            t.push([b + q[0], b + q[3], b + q[2]]);
        }
    }

    /// Two drifts 128 units wide and high, the upper one 300 units over the lower and
    /// over half of it, and a hull around them (floor at 0, top at 700).
    fn two_levels() -> (Mesh, Aabb, [Aabb; 2]) {
        let a = Aabb { min: DVec3::new(0.0, 0.0, 100.0), max: DVec3::new(512.0, 128.0, 228.0) };
        let b = Aabb { min: DVec3::new(256.0, 0.0, 400.0), max: DVec3::new(768.0, 128.0, 528.0) };
        let (mut v, mut t) = (Vec::new(), Vec::new());
        drift(&mut v, &mut t, a.min, a.max);
        drift(&mut v, &mut t, b.min, b.max);
        let inside = Aabb { min: DVec3::new(-128.0, -128.0, 0.0), max: DVec3::new(896.0, 256.0, 700.0) };
        (Mesh::new(v, t), inside, [a, b])
    }

    /// Each box's (min, max), checking it is axial on whole numbers, botclip and detail.
    fn bounds(f: &BotFloor) -> Vec<(DVec3, DVec3)> {
        f.brushes
            .iter()
            .map(|b| {
                assert_eq!(b.sides.len(), 6);
                assert!(b.detail && b.sides.iter().all(|s| s.surface == Surface::BotClip));
                let v = brush_vertices(b);
                assert!(v.iter().all(|p| p.to_array().iter().all(|c| c.fract() == 0.0)), "{v:?}");
                let lo = v.iter().fold(DVec3::INFINITY, |a, p| a.min(*p));
                let hi = v.iter().fold(DVec3::NEG_INFINITY, |a, p| a.max(*p));
                (lo, hi)
            })
            .collect()
    }

    #[test]
    fn drifts_over_drifts_get_a_floor_each_and_the_rock_between_is_filled() {
        let (mesh, inside, [a, b]) = two_levels();
        let f = bot_layers(&mesh, &inside, true, 32.0);
        assert_eq!((f.cell, f.layers), (64.0, 2));
        // 8 cells of each drift's floor (two rows of four... of eight), at 100 and 400:
        // whole steps 90 and 396 under them.
        assert_eq!(f.cells, 32);
        assert_eq!((f.deepest, f.mean_depth), (10.0, 7.0));
        let boxes = bounds(&f);
        // Rock columns around the drifts: 4 boxes; under the lower drift to the hull's
        // floor; between the lower drift's roof (228, up to 234) and the upper floor
        // (396) where they overlap; under the upper drift beyond the lower; over the
        // lower drift beyond the upper; over the upper drift (540) to the hull's top.
        assert_eq!(boxes.len(), 9, "{boxes:?}");
        let has =
            |lo: [f64; 3], hi: [f64; 3]| boxes.contains(&(DVec3::from_array(lo), DVec3::from_array(hi)));
        assert!(has([0.0, 0.0, 0.0], [512.0, 128.0, 90.0]));
        assert!(has([256.0, 0.0, 234.0], [512.0, 128.0, 396.0]));
        assert!(has([512.0, 0.0, 0.0], [768.0, 128.0, 396.0]));
        assert!(has([0.0, 0.0, 234.0], [256.0, 128.0, 700.0]));
        assert!(has([256.0, 0.0, 540.0], [768.0, 128.0, 700.0]));
        // No box in either drift's air, and a player's height clear over each floor box
        // under a drift.
        for (lo, hi) in &boxes {
            for d in [a, b] {
                let apart = (0..3).any(|k| hi[k] <= d.min[k] || lo[k] >= d.max[k]);
                assert!(apart, "box {lo} {hi} in the drift {:?}", d);
            }
            if hi.z < 700.0 {
                let over = (
                    *lo + DVec3::new(1.0, 1.0, 0.0),
                    DVec3::new(hi.x - 1.0, hi.y - 1.0, hi.z + PLAYER_HEIGHT),
                );
                let blocked = boxes
                    .iter()
                    .any(|(l, h)| (0..3).all(|k| l[k] < over.1[k] && h[k] > over.0[k]) && (l.z >= hi.z));
                assert!(!blocked, "no headroom over {lo} {hi}");
            }
        }
        // The whole hull's inside that is not air is filled: volumes add up.
        let vol = |l: DVec3, h: DVec3| (h - l).element_product();
        let solid: f64 = boxes.iter().map(|(l, h)| vol(*l, *h)).sum();
        let air = 512.0 * 128.0 * (234.0 - 90.0) + 512.0 * 128.0 * (540.0 - 396.0);
        assert_eq!(solid, vol(inside.min, inside.max) - air);
    }

    /// A surface open at its rim with the player under it (an extruded pit): the air under
    /// it reaches the hull's floor (no floor box), the rock over it is filled up to the
    /// hull's top, and the columns beyond its rim are left open.
    #[test]
    fn an_open_roof_is_filled_over_and_open_under() {
        let v = vec![
            DVec3::new(0.0, 0.0, 300.0),
            DVec3::new(256.0, 0.0, 300.0),
            DVec3::new(256.0, 256.0, 300.0),
            DVec3::new(0.0, 256.0, 300.0),
        ];
        // Facing down (clockwise seen from above).
        let mesh = Mesh::new(v, vec![[0, 2, 1], [0, 3, 2]]);
        let inside = Aabb { min: DVec3::new(-64.0, -64.0, 0.0), max: DVec3::new(320.0, 320.0, 500.0) };
        let f = bot_layers(&mesh, &inside, false, 32.0);
        assert_eq!((f.cells, f.layers), (0, 0));
        // Roof at 300 rounded up to 306 (17 steps).
        assert_eq!(bounds(&f), [(DVec3::new(0.0, 0.0, 306.0), DVec3::new(256.0, 256.0, 500.0))]);
    }

    /// Two plates over one another, both facing down (as jscad_pyramid-base's stacked
    /// plates do): the air under the upper one is over the lower one's prism, so the top
    /// of that prism (the plate at 100 and the brush depth 50 behind it) is a floor.
    #[test]
    fn a_plate_over_air_is_a_floor_at_its_prism_top() {
        let v: Vec<DVec3> = [100.0, 400.0]
            .iter()
            .flat_map(|&z| {
                [[0.0, 0.0], [256.0, 0.0], [256.0, 256.0], [0.0, 256.0]].map(|[x, y]| DVec3::new(x, y, z))
            })
            .collect();
        let mesh = Mesh::new(v, vec![[0, 2, 1], [0, 3, 2], [4, 6, 5], [4, 7, 6]]);
        let inside = Aabb { min: DVec3::new(-64.0, -64.0, 0.0), max: DVec3::new(320.0, 320.0, 500.0) };
        let f = bot_layers(&mesh, &inside, false, 50.0);
        // One floor a cell, 16 cells: the prism's top at 150, 144 in whole steps.
        assert_eq!((f.cells, f.layers, f.deepest), (16, 1, 6.0));
        // The prism's top rounded down (144) up to the lower plate rounded up (108), and
        // the rock over the upper plate (400 up to 414) to the hull's top.
        assert_eq!(
            bounds(&f),
            [
                (DVec3::new(0.0, 0.0, 108.0), DVec3::new(256.0, 256.0, 144.0)),
                (DVec3::new(0.0, 0.0, 414.0), DVec3::new(256.0, 256.0, 500.0)),
            ]
        );
    }

    #[test]
    fn steps_round_away_from_the_air() {
        assert_eq!((steps_down(100.0, 0.0), steps_up(228.0, 0.0)), (5, 13));
        assert_eq!((steps_down(90.0, 0.0), steps_up(90.0, 0.0)), (5, 5));
        assert_eq!((steps_down(-1.0, 0.0), steps_up(-1.0, 0.0)), (-1, 0));
    }
}
