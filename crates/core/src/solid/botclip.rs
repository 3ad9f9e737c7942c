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
//! - So the surface's brushes go in such an entity, and worldspawn gets this floor
//!   ([`bot_floor`]): the surface's plan on a grid ([`BOT_CELL`]), each cell the lowest
//!   ground over it rounded down to whole Quake III steps ([`STEP`]), cells of one height
//!   merged into rectangles, one axial box of `common/botclip` each (only bspc sees it:
//!   players and shots pass through). Every plane is axial and shared by all the boxes
//!   on it, so bspc's split tests are cheap and no sloped sliver is left for its face
//!   merging; the floor is never above the ground the player walks on, neighbours on
//!   walkable ground are a step apart at most, and steep faces become walls.
//! - Measured (docs/benchmarks.md, 2026-12-17 02:00-02:40): the simplified sloped floor
//!   of before took bspc 38 s and 4 warnings on kirra's pit shell; this one 3 s and none
//!   (1,870 boxes, 3,414 areas), the demo pit 3 s (over 400 s with its prisms), the bot
//!   spawned on both. Underground workings (extruded) get [`super::botlayers`]: a
//!   floor for each level of drifts over a cell, the rock between filled.
//!
//! bspc also gives up on any .bsp with more than 65,536 brush sides (a fixed array in
//! `l_bsp_q3.c` `Q3_FindVisibleBrushSides`: it crashed on pdal_4_6_crop's 13,191
//! brushes), whatever entity holds them: that limit is the engine profile's, not this.

use super::{Brush, Surface, box_brush};
use crate::geom::{Aabb, DVec3, Plane, Polygon};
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

/// The most boxes the floor may have: the cell doubles until it has no more. bspc
/// crashes past 65,536 brush sides in the .bsp (q3map2 gives a prism about 23 with its
/// bevels, a box 6), a noisy terrain on coarse cells gets a box a cell, and bspc's time
/// grows faster than the boxes (1,870: 3 s of CPU; 2,171: 6 s; 4,019: 20 s).
pub const BOT_MAX_BOXES: usize = 2_500;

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
    /// For levels of more than [`AUTO_MIN_BRUSHES`] surface brushes: the default. Seen
    /// from above (intruded) the floor is [`bot_floor`], seen from inside (extruded)
    /// [`super::botlayers::bot_layers`].
    #[default]
    Auto,
    /// For every level.
    On,
    /// Never: bspc reads the surface's brushes (over 400 s of CPU on the demo pit's 535).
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
    /// The most floors one cell has (1 for this height field; more for
    /// [`super::botlayers`] under drifts over drifts).
    pub layers: usize,
}

/// One cell's ground: the lowest point of the surface over the cell, and the surface's
/// height at the cell's centre (NaN while the centre is over no triangle).
#[derive(Clone, Copy)]
struct Ground {
    low: f64,
    centre: f64,
}

/// The lowest height of the part of triangle `tri` over the plan rectangle `lo..hi`
/// (infinite when none of it is).
fn lowest_over_cell(tri: [DVec3; 3], lo: [f64; 2], hi: [f64; 2]) -> f64 {
    let mut poly = Polygon::triangle(tri);
    for (normal, dist) in
        [(DVec3::NEG_X, -lo[0]), (DVec3::X, hi[0]), (DVec3::NEG_Y, -lo[1]), (DVec3::Y, hi[1])]
    {
        poly.clip(&Plane { normal, dist }, 0.0);
    }
    poly.points().iter().fold(f64::INFINITY, |low, p| low.min(p.z))
}

/// The height of the triangle's plane at plan point `p` if `p` is over the triangle
/// (edges included).
pub(super) fn height_at(tri: [DVec3; 3], p: [f64; 2]) -> Option<f64> {
    let [a, b, c] = tri;
    let det = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    let u = ((p[0] - a.x) * (c.y - a.y) - (p[1] - a.y) * (c.x - a.x)) / det;
    let v = ((b.x - a.x) * (p[1] - a.y) - (b.y - a.y) * (p[0] - a.x)) / det;
    let eps = -1e-12;
    (u >= eps && v >= eps && 1.0 - u - v >= eps).then_some(a.z + (b.z - a.z) * u + (c.z - a.z) * v)
}

/// The bots' floor of `mesh` (map units, visible side up: an intruded open surface)
/// inside the hull's inner box `inside`: the surface's plan on a grid of [`BOT_CELL`]
/// (doubled until the plan has at most [`BOT_MAX_CELLS`] and the floor at most
/// [`BOT_MAX_BOXES`] boxes), aligned to multiples of the cell; each cell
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
    while span(plan.min.x, plan.max.x, cell) * span(plan.min.y, plan.max.y, cell) > BOT_MAX_CELLS {
        cell *= 2.0;
    }
    loop {
        let floor = floor_on_grid(&up, &plan, inside, cell);
        if floor.brushes.len() <= BOT_MAX_BOXES {
            return floor;
        }
        cell *= 2.0;
    }
}

/// Cells of `cell` from `lo` to `hi` (at least one).
pub(super) fn span(lo: f64, hi: f64, cell: f64) -> usize {
    ((hi / cell).ceil() - (lo / cell).floor()).max(1.0) as usize
}

/// [`bot_floor`] on one grid: the upward-facing triangles `up`, their plan `plan`.
fn floor_on_grid(up: &[[DVec3; 3]], plan: &Aabb, inside: &Aabb, cell: f64) -> BotFloor {
    let (x0, y0) = ((plan.min.x / cell).floor() * cell, (plan.min.y / cell).floor() * cell);
    let (nx, ny) = (span(plan.min.x, plan.max.x, cell), span(plan.min.y, plan.max.y, cell));
    let mut ground = vec![Ground { low: f64::INFINITY, centre: f64::NAN }; nx * ny];
    let index = |v: f64, v0: f64, n: usize| (((v - v0) / cell).floor().max(0.0) as usize).min(n - 1);
    for &t in up {
        let (lo, hi) =
            t.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
        for j in index(lo.y, y0, ny)..=index(hi.y, y0, ny) {
            for i in index(lo.x, x0, nx)..=index(hi.x, x0, nx) {
                let cl = [x0 + i as f64 * cell, y0 + j as f64 * cell];
                let ch = [cl[0] + cell, cl[1] + cell];
                let g = &mut ground[j * nx + i];
                g.low = g.low.min(lowest_over_cell(t, cl, ch));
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
        floor.layers = 1;
    }
    // Greedy rectangles of one height each.
    let mut used = vec![0; nx * ny];
    let starts = (0..nx * ny).filter(|&c| level[c].is_some());
    for [i, j, w, h] in rectangles(nx, starts, &mut used, 1, |s, c| level[c] == level[s]) {
        let Some(k) = level[j * nx + i] else { continue };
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
    floor
}

/// Greedy rectangles over a grid `nx` cells wide, `[i, j, w, h]` each: from each cell of
/// `starts` (in order) not yet `used` (tagged `id`), the run along its row of cells that
/// `fits(start, cell)` and are not used, then down while every cell of the next row's
/// run does too; the rectangle's cells are then tagged used. The bots' floor merges its
/// equal cells with it, one height ([`bot_floor`]) or one box of a column
/// ([`super::botlayers`]) at a time.
pub(super) fn rectangles(
    nx: usize,
    starts: impl IntoIterator<Item = usize>,
    used: &mut [usize],
    id: usize,
    fits: impl Fn(usize, usize) -> bool,
) -> Vec<[usize; 4]> {
    let ny = used.len() / nx.max(1);
    let mut out = Vec::new();
    for start in starts {
        if used[start] == id {
            continue;
        }
        let (i, j) = (start % nx, start / nx);
        let same = |used: &[usize], i: usize, j: usize| fits(start, j * nx + i) && used[j * nx + i] != id;
        let mut w = 1;
        while i + w < nx && same(used, i + w, j) {
            w += 1;
        }
        let mut h = 1;
        while j + h < ny && (i..i + w).all(|ii| same(used, ii, j + h)) {
            h += 1;
        }
        for jj in j..j + h {
            used[jj * nx + i..jj * nx + i + w].iter_mut().for_each(|u| *u = id);
        }
        out.push([i, j, w, h]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solid::brush_vertices;

    /// A 1,024 x 512 unit grid of 64-unit squares (two triangles each, counter-clockwise
    /// seen from above) at height `h(x)`.
    fn grid(h: impl Fn(f64) -> f64) -> Mesh {
        let (nx, ny) = (16u32, 8u32);
        let mut v = Vec::new();
        for j in 0..=ny {
            for i in 0..=nx {
                let x = f64::from(i) * 64.0;
                v.push(DVec3::new(x, f64::from(j) * 64.0, h(x)));
            }
        }
        let id = |i: u32, j: u32| j * (nx + 1) + i;
        let mut t = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                t.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                t.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        Mesh::new(v, t)
    }

    /// The hull's inside around the grid, its floor at z = 0.
    fn hull() -> Aabb {
        Aabb { min: DVec3::new(-256.0, -256.0, 0.0), max: DVec3::new(1280.0, 768.0, 2048.0) }
    }

    /// (x from, x to, top) of each box, and checks every box is axial (six sides, each on
    /// a plane x, y or z = a whole number), botclip, detail, standing on the hull's floor,
    /// and never above the surface `h` anywhere over it.
    fn boxes(f: &BotFloor, h: impl Fn(f64) -> f64) -> Vec<(f64, f64, f64)> {
        f.brushes
            .iter()
            .map(|b| {
                assert_eq!(b.sides.len(), 6);
                assert!(b.detail && b.sides.iter().all(|s| s.surface == Surface::BotClip));
                let v = brush_vertices(b);
                let lo = v.iter().fold(DVec3::INFINITY, |a, p| a.min(*p));
                let hi = v.iter().fold(DVec3::NEG_INFINITY, |a, p| a.max(*p));
                assert!(v.iter().all(|p| p.cmpeq(lo).any() || p.cmpeq(hi).any()));
                assert!(v.iter().all(|p| p.to_array().iter().all(|c| c.fract() == 0.0)), "{v:?}");
                assert_eq!(lo.z, 0.0);
                let mut x = lo.x;
                while x <= hi.x {
                    assert!(hi.z <= h(x), "box top {} above the surface {} at x {x}", hi.z, h(x));
                    x += 1.0;
                }
                (lo.x, hi.x, hi.z)
            })
            .collect()
    }

    #[test]
    fn flat_ground_is_one_box_a_whole_step_under_it() {
        let f = bot_floor(&grid(|_| 100.0), &hull());
        assert_eq!((f.cell, f.cells), (64.0, 16 * 8));
        assert_eq!(boxes(&f, |_| 100.0), [(0.0, 1024.0, 90.0)]);
        assert_eq!((f.deepest, f.mean_depth), (10.0, 10.0));
    }

    /// A 1-in-8 ramp: 8 units a cell, so the floor climbs in whole steps of 18, one box a
    /// step across the whole width, and neighbours are never more than a step apart.
    #[test]
    fn a_ramp_becomes_stairs_of_one_step() {
        let h = |x: f64| 100.0 + x / 8.0;
        let f = bot_floor(&grid(h), &hull());
        let b = boxes(&f, h);
        // Cell i's lowest point is 100 + 8 i: whole steps 5, 6, 6, 6, 7, 7, 8, 8, 9, 9,
        // 10, 10, 10, 11, 11, 12.
        let want = [
            (0.0, 64.0, 90.0),
            (64.0, 256.0, 108.0),
            (256.0, 384.0, 126.0),
            (384.0, 512.0, 144.0),
            (512.0, 640.0, 162.0),
            (640.0, 832.0, 180.0),
            (832.0, 960.0, 198.0),
            (960.0, 1024.0, 216.0),
        ];
        assert_eq!(b, want);
        for w in b.windows(2) {
            assert_eq!(w[0].1, w[1].0);
            assert_eq!(w[1].2 - w[0].2, STEP);
        }
        // At a cell's centre the ramp is at most a step and half a cell's rise (4) over it.
        assert!(f.deepest <= STEP + 4.0 + 1e-9 && f.deepest > 0.0, "{}", f.deepest);
    }

    /// A bench face of 200 units over one cell (72 degrees): a wall of 198 between two
    /// floors; the cell the face crosses takes the lower bench.
    #[test]
    fn steep_ground_becomes_a_wall() {
        let h = |x: f64| 100.0 + (x - 512.0).clamp(0.0, 64.0) / 64.0 * 200.0;
        let f = bot_floor(&grid(h), &hull());
        let b = boxes(&f, h);
        assert_eq!(b, [(0.0, 576.0, 90.0), (576.0, 1024.0, 288.0)]);
        assert!(b[1].2 - b[0].2 > STEP);
    }

    /// The hull's inside narrower than the surface: boxes end at its walls.
    #[test]
    fn the_floor_stays_inside_the_hull() {
        let inside = Aabb { min: DVec3::new(100.0, 0.0, 0.0), max: DVec3::new(900.0, 512.0, 2048.0) };
        let f = bot_floor(&grid(|_| 100.0), &inside);
        assert_eq!(boxes(&f, |_| 100.0), [(100.0, 900.0, 90.0)]);
    }

    /// A surface too wide for [`BOT_MAX_CELLS`] cells of 64 gets coarser cells.
    #[test]
    fn wide_levels_get_coarser_cells() {
        let mut m = grid(|_| 100.0);
        m.vertices.iter_mut().for_each(|v| *v *= DVec3::new(16.0, 16.0, 1.0));
        let inside = Aabb { min: DVec3::new(0.0, 0.0, 0.0), max: DVec3::new(16_384.0, 8_192.0, 2048.0) };
        let f = bot_floor(&m, &inside);
        // 16,384 x 8,192: 32,768 cells of 64 would fit, but not at 64 (256 x 128 = 32,768
        // is under 40,000); so 64 it is. Four times wider in y needs 128.
        assert_eq!(f.cell, 64.0);
        m.vertices.iter_mut().for_each(|v| v.y *= 4.0);
        let inside = Aabb { max: DVec3::new(16_384.0, 32_768.0, 2048.0), ..inside };
        let f = bot_floor(&m, &inside);
        assert_eq!((f.cell, f.cells, f.brushes.len()), (128.0, 128 * 256, 1));
    }

    #[test]
    fn auto_is_for_levels_of_many_brushes() {
        assert!(!BotClip::Auto.wanted(AUTO_MIN_BRUSHES));
        assert!(BotClip::Auto.wanted(AUTO_MIN_BRUSHES + 1));
        assert!(BotClip::On.wanted(1));
        assert!(!BotClip::Off.wanted(100_000));
    }
}
