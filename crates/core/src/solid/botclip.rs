//! The bots' own floor (issue 6): a coarse copy of the surface in `common/botclip`
//! brushes, for bspc, while the surface's brushes go in an entity bspc does not read.
//!
//! Why (bspc's source, github TTimo/bspc, and its runs on the corpus, docs/benchmarks.md):
//! - bspc `-bsp2aas` reads every brush of worldspawn (and of `func_static`, `func_door`,
//!   `func_wall`, triggers: `aas_map.c` `AAS_ValidEntity`), makes detail brushes
//!   structural (`AAS_CreateMapBrushes` clears `CONTENTS_DETAIL`), copies each one per
//!   bot bounding box (two in Quake III: standing and crouched) and expands it by the box,
//!   then builds one brush BSP of all of them (`brushbsp.c` `BrushBSP`). Choosing each
//!   split (`SelectSplitSide`) tests every side plane of the node's brushes against every
//!   brush of the node (`TestBrushToPlanenum`, 84 % of its time on the demo pit); a
//!   prism's planes are its own (sloped, and q3map2 adds bevels: about 25 sides a
//!   brush), so the cost grows faster than the square of the prisms: 546 expanded pit
//!   prisms took 100 s of CPU, 1,070 over 400.
//! - Its AAS face merging warns ("MergeWindings: front to back found twice") on the
//!   slivers the expanded sloped prisms cut each other into.
//! - The player collides with brushes of `CONTENTS_SOLID` or `CONTENTS_PLAYERCLIP` in the
//!   world and with the brushes of any solid entity (a mover's `r.contents` is -1);
//!   bspc makes playerclip solid too, so nothing in worldspawn is solid to the player and
//!   not to bspc. An entity bspc skips is: `func_pendulum` with `speed 0` (amplitude 0:
//!   it never moves; `dmg 0`) is solid, drawn and lit like the world (`_cs 1`: it casts
//!   shadows as worldspawn does), and the bot library gives it no special move type (only
//!   `func_bobbing`, `func_plat`, `func_door` and `func_static` have one,
//!   `BotSetBrushModelTypes`; on a `func_bobbing` without a reachability a bot is
//!   "blocked").
//! - So the surface's brushes go in such an entity, and worldspawn gets this floor:
//!   the surface simplified to [`BOT_TOLERANCE`] (quadric edge collapse, `mesh::simplify`;
//!   the tolerance doubles until at most [`BOT_MAX_BRUSHES`] triangles are left), moved
//!   back behind the surface by the largest deviation measured, so the bots' floor is
//!   never in front of the one the player stands on (a bot stands at most twice the
//!   deviation above the floor its navigation knows), and extruded into prisms of
//!   `common/botclip`, which only bspc sees (players and shots pass through).
//! - Measured (docs/benchmarks.md, 2026-12-16 22:30-23:15): kirra's pit shell, 267
//!   prisms, took bspc 100-156 s of CPU with 50 warnings; in a pendulum with no floor
//!   0.05 s (3 areas: the bots stand in the hull's air), with a floor of 127 prisms
//!   38 s and 4 warnings (6,121 areas). Still over the 30 s budget: off by default.
//!
//! bspc also gives up on any .bsp with more than 65,536 brush sides (a fixed array in
//! `l_bsp_q3.c` `Q3_FindVisibleBrushSides`: it crashed on pdal_4_6_crop's 13,191
//! brushes), whatever entity holds them: that limit is the engine profile's, not this.

use super::{Brush, Surface, box_brush};
use crate::geom::{Aabb, DVec3};
use crate::mesh::Mesh;
use serde::{Deserialize, Serialize};

/// Quake III's step (map units; `bg_pmove`'s `STEPSIZE`, under bspc's `phys_maxstep` of
/// 19): the floor's heights are whole multiples of it above the hull's floor, so two
/// cells whose ground differs by less than a step are at most one step apart.
pub const STEP: f64 = 18.0;

/// The grid's cell (map units) before coarsening: two bot widths (a bot is 30 units
/// wide), so a bench or a ramp of a few metres keeps its cells.
pub const BOT_CELL: f64 = 64.0;

/// The most cells the grid may have: the cell doubles from [`BOT_CELL`] until the
/// surface's plan fits (a 30,000-unit level gets 128-unit cells).
pub const BOT_MAX_CELLS: usize = 40_000;

/// `auto` makes the bots' floor for levels of more than this many surface brushes:
/// under it bspc builds the navigation of the brushes themselves in seconds (326 prisms
/// of jscad_pyramid: 1.8 s of CPU, no warning).
pub const AUTO_MIN_BRUSHES: usize = 128;
/// The classname of the entity that holds the surface's brushes when the bots get
/// their own floor.
pub const SURFACE_ENTITY: &str = "func_pendulum";

/// The keys of [`SURFACE_ENTITY`] after its classname: amplitude 0 (it never moves),
/// no crush damage, and it casts shadows as worldspawn does.
pub const SURFACE_ENTITY_KEYS: [(&str, &str); 3] = [("speed", "0"), ("dmg", "0"), ("_cs", "1")];

/// Whether the bots get their own floor (`bot_clip`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BotClip {
    /// For levels of more than [`AUTO_MIN_BRUSHES`] surface brushes.
    Auto,
    /// Always.
    On,
    /// Never (the default until the floor's bot navigation is proven in the engine run):
    /// bspc reads the surface's brushes (slow on big sloped levels).
    #[default]
    Off,
}

impl BotClip {
    /// Whether a level of `surface_brushes` gets the floor.
    pub fn wanted(self, surface_brushes: usize) -> bool {
        match self {
            BotClip::Auto => surface_brushes > AUTO_MIN_BRUSHES,
            BotClip::On => true,
            BotClip::Off => false,
        }
    }
}

/// The bots' floor and how it was made.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BotFloor {
    /// Axial `common/botclip` boxes (every side [`Surface::BotClip`]), map units, from
    /// the hull's floor up to their cells' ground, whole steps high.
    pub brushes: Vec<Brush>,
    /// The grid's cell (map units).
    pub cell: f64,
    /// Cells with floor (those whose centre is over the surface).
    pub cells: usize,
    /// The largest height of the surface over its cell's floor at the cell's centre (map
    /// units): how far above the floor its navigation knows a bot may stand.
    pub deepest: f64,
    /// The mean of those heights (map units).
    pub mean_depth: f64,
}

/// One cell's ground: the lowest point of the surface over the cell, and the surface's
/// height at the cell's centre (NaN while the centre is over no triangle).
#[derive(Clone, Copy)]
struct Ground {
    low: f64,
    centre: f64,
}

/// The part of a triangle (corners with their heights) over the plan rectangle
/// `lo..hi`: Sutherland-Hodgman on the rectangle's four sides, heights interpolated.
fn clip_to_cell(tri: [DVec3; 3], lo: [f64; 2], hi: [f64; 2]) -> Vec<DVec3> {
    let mut poly: Vec<DVec3> = tri.to_vec();
    // (axis, bound, keep the side >= bound)
    for (axis, bound, above) in [(0, lo[0], true), (0, hi[0], false), (1, lo[1], true), (1, hi[1], false)] {
        if poly.is_empty() {
            break;
        }
        let inside = |p: &DVec3| if above { p[axis] >= bound } else { p[axis] <= bound };
        let mut out = Vec::with_capacity(poly.len() + 2);
        for k in 0..poly.len() {
            let (p, q) = (poly[k], poly[(k + 1) % poly.len()]);
            let (pin, qin) = (inside(&p), inside(&q));
            if pin {
                out.push(p);
            }
            if pin != qin {
                let t = (bound - p[axis]) / (q[axis] - p[axis]);
                let mut x = p + (q - p) * t;
                x[axis] = bound;
                out.push(x);
            }
        }
        poly = out;
    }
    poly
}

/// The height of the triangle's plane at plan point `p` if `p` is over the triangle
/// (edges included).
fn height_at(tri: [DVec3; 3], p: [f64; 2]) -> Option<f64> {
    let [a, b, c] = tri;
    let det = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    let u = ((p[0] - a.x) * (c.y - a.y) - (p[1] - a.y) * (c.x - a.x)) / det;
    let v = ((b.x - a.x) * (p[1] - a.y) - (b.y - a.y) * (p[0] - a.x)) / det;
    let eps = -1e-12;
    (u >= eps && v >= eps && 1.0 - u - v >= eps).then(|| a.z + (b.z - a.z) * u + (c.z - a.z) * v)
}

/// The bots' floor of `mesh` (map units, visible side up: an intruded open surface)
/// inside the hull's inner box `inside`: the surface's plan on a grid of [`BOT_CELL`]
/// (doubled until at most [`BOT_MAX_CELLS`]), aligned to multiples of the cell; each cell
/// whose centre is over an upward-facing triangle gets the lowest point of the surface
/// over it, rounded down to a whole number of [`STEP`]s above the hull's floor, so the
/// floor is never above the surface and neighbours on walkable ground are at most a step
/// apart (steeper ground becomes a wall); cells of one height are merged greedily into
/// rectangles (rows first), one axial box each from the hull's floor up. Every plane is
/// axial and shared by every box on it.
pub fn bot_floor(mesh: &Mesh, inside: &Aabb) -> BotFloor {
    let up: Vec<[DVec3; 3]> = (0..mesh.triangles.len())
        .map(|t| mesh.corners(t))
        .filter(|[a, b, c]| (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x) > 1e-9)
        .collect();
    let mut plan = Aabb::EMPTY;
    for t in &up {
        t.iter().for_each(|p| plan.extend(*p));
    }
    if up.is_empty() || !inside.max.z.is_finite() || !inside.min.z.is_finite() {
        return BotFloor { cell: BOT_CELL, ..BotFloor::default() };
    }
    let mut cell = BOT_CELL;
    let span = |lo: f64, hi: f64, cell: f64| ((hi / cell).ceil() - (lo / cell).floor()).max(1.0) as usize;
    while span(plan.min.x, plan.max.x, cell) * span(plan.min.y, plan.max.y, cell) > BOT_MAX_CELLS {
        cell *= 2.0;
    }
    let (x0, y0) = ((plan.min.x / cell).floor() * cell, (plan.min.y / cell).floor() * cell);
    let (nx, ny) = (span(plan.min.x, plan.max.x, cell), span(plan.min.y, plan.max.y, cell));
    let mut ground = vec![Ground { low: f64::INFINITY, centre: f64::NAN }; nx * ny];
    let index = |v: f64, v0: f64, n: usize| (((v - v0) / cell).floor().max(0.0) as usize).min(n - 1);
    for &t in &up {
        let (lo, hi) = t.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
        for j in index(lo.y, y0, ny)..=index(hi.y, y0, ny) {
            for i in index(lo.x, x0, nx)..=index(hi.x, x0, nx) {
                let cl = [x0 + i as f64 * cell, y0 + j as f64 * cell];
                let ch = [cl[0] + cell, cl[1] + cell];
                let g = &mut ground[j * nx + i];
                for p in clip_to_cell(t, cl, ch) {
                    g.low = g.low.min(p.z);
                }
                if let Some(z) = height_at(t, [cl[0] + cell / 2.0, cl[1] + cell / 2.0]) {
                    g.centre = if g.centre.is_nan() { z } else { g.centre.max(z) };
                }
            }
        }
    }
    // Whole steps above the hull's floor, rounded down (never above the ground).
    let z0 = inside.min.z;
    let level: Vec<Option<i64>> = ground
        .iter()
        .map(|g| {
            if g.centre.is_nan() || !g.low.is_finite() {
                return None;
            }
            let mut k = ((g.low - z0) / STEP).floor() as i64;
            if z0 + k as f64 * STEP > g.low {
                k -= 1;
            }
            (k >= 1).then_some(k)
        })
        .collect();
    let mut floor = BotFloor { cell, ..BotFloor::default() };
    let mut sum = 0.0;
    for (g, k) in ground.iter().zip(&level) {
        if let Some(k) = k {
            let d = g.centre - (z0 + *k as f64 * STEP);
            floor.cells += 1;
            floor.deepest = floor.deepest.max(d);
            sum += d;
        }
    }
    if floor.cells > 0 {
        floor.mean_depth = sum / floor.cells as f64;
    }
    // Greedy rectangles: along the row while the height holds, then down while every
    // cell of the next row's run has it.
    let mut used = vec![false; nx * ny];
    for j in 0..ny {
        for i in 0..nx {
            let Some(k) = level[j * nx + i] else { continue };
            if used[j * nx + i] {
                continue;
            }
            let same = |i: usize, j: usize| level[j * nx + i] == Some(k) && !used[j * nx + i];
            let mut w = 1;
            while i + w < nx && same(i + w, j) {
                w += 1;
            }
            let mut h = 1;
            while j + h < ny && (i..i + w).all(|ii| same(ii, j + h)) {
                h += 1;
            }
            for jj in j..j + h {
                used[jj * nx + i..jj * nx + i + w].iter_mut().for_each(|u| *u = true);
            }
            let lo = DVec3::new(
                (x0 + i as f64 * cell).max(inside.min.x),
                (y0 + j as f64 * cell).max(inside.min.y),
                z0,
            );
            let hi = DVec3::new(
                (x0 + (i + w) as f64 * cell).min(inside.max.x),
                (y0 + (j + h) as f64 * cell).min(inside.max.y),
                (z0 + k as f64 * STEP).min(inside.max.z),
            );
            if hi.x - lo.x >= 1.0 && hi.y - lo.y >= 1.0 {
                floor.brushes.push(box_brush(lo, hi, [Surface::BotClip; 6], true));
            }
        }
    }
    floor
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_is_for_levels_of_many_brushes() {
        assert!(!BotClip::Auto.wanted(AUTO_MIN_BRUSHES));
        assert!(BotClip::Auto.wanted(AUTO_MIN_BRUSHES + 1));
        assert!(BotClip::On.wanted(1));
        assert!(!BotClip::Off.wanted(100_000));
    }
}
