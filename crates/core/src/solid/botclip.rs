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

use super::overlap::vertex_normals;
use super::units::{collapse_short_edges, drop_slivers};
use super::{Brush, Surface, check_brush, extrude};
use crate::mesh::{self, Adjacency, Mesh, SimplifyOptions};
use serde::{Deserialize, Serialize};

/// How far (map units) the bots' floor may stand off the surface before it is moved
/// behind it: under Quake III's 18-unit step, so a bot on the real floor is within a
/// step of its navigation's.
pub const BOT_TOLERANCE: f64 = 16.0;

/// The most prisms the floor should have: the tolerance is doubled from
/// [`BOT_TOLERANCE`] until it has (bspc's time grows faster than the square of its
/// brushes).
pub const BOT_MAX_BRUSHES: usize = 128;

/// The largest tolerance the doubling goes to (map units).
pub const BOT_MAX_TOLERANCE: f64 = 512.0;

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
    /// `common/botclip` prisms (every side [`Surface::BotClip`]), in map units.
    pub brushes: Vec<Brush>,
    /// Triangles of the simplified surface.
    pub triangles: usize,
    /// The tolerance it was simplified to (map units).
    pub tolerance: f64,
    /// The largest deviation measured between the surface and its simplification (map
    /// units): how far the floor was moved back.
    pub deviation: f64,
    /// Prisms left out because they failed the sanity check.
    pub dropped: usize,
}

/// The bots' floor of `mesh` (map units, visible side in front, as extruded): simplified
/// to [`BOT_TOLERANCE`], moved back by the deviation measured, extruded `depth` deep.
pub fn bot_floor(mesh: &Mesh, depth: f64, min_edge: f64, min_thickness: f64) -> BotFloor {
    // The tolerance doubles from BOT_TOLERANCE until the floor has at most
    // BOT_MAX_BRUSHES prisms (or the tolerance reaches BOT_MAX_TOLERANCE).
    let mut tolerance = BOT_TOLERANCE;
    let simple = loop {
        let (simple, _) = mesh::simplify(mesh, &SimplifyOptions::new(tolerance));
        if simple.triangles.len() <= BOT_MAX_BRUSHES || tolerance >= BOT_MAX_TOLERANCE {
            break simple;
        }
        tolerance *= 2.0;
    };
    let deviation = crate::spatial::deviation(mesh, &simple).max();
    let mut back = simple.clone();
    let normals = vertex_normals(&simple);
    for (v, n) in back.vertices.iter_mut().zip(&normals) {
        *v -= *n * deviation;
    }
    collapse_short_edges(&mut back, min_edge);
    drop_slivers(&mut back, min_edge);
    let adj = Adjacency::new(&back);
    let ex = extrude(&back, &adj, depth, min_thickness);
    let mut brushes = Vec::with_capacity(ex.brushes.len());
    let mut dropped = 0;
    for mut b in ex.brushes {
        b.sides.iter_mut().for_each(|s| s.surface = Surface::BotClip);
        b.detail = true;
        if check_brush(&b).is_empty() {
            brushes.push(b);
        } else {
            dropped += 1;
        }
    }
    BotFloor { brushes, triangles: back.triangles.len(), tolerance, deviation, dropped }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::DVec3;
    use crate::solid::brush_vertices;

    /// A 2,048-unit square of 32 x 32 cells, a gentle ridge along x (about 300 units high):
    /// 2,048 triangles, counter-clockwise seen from above.
    fn ridge() -> Mesh {
        let n = 32;
        let step = 64.0;
        let h = |x: f64| 300.0 * (x / 2048.0 * std::f64::consts::PI).sin();
        let mut v = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                let x = f64::from(i) * step;
                v.push(DVec3::new(x, f64::from(j) * step, h(x)));
            }
        }
        let id = |i: u32, j: u32| j * (n + 1) + i;
        let mut t = Vec::new();
        for j in 0..n {
            for i in 0..n {
                t.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                t.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        Mesh::new(v, t)
    }

    #[test]
    fn the_bots_floor_is_coarser_and_never_above_the_surface() {
        let m = ridge();
        let f = bot_floor(&m, 40.0, 1.0, 1.0);
        assert_eq!(f.dropped, 0);
        assert_eq!(f.brushes.len(), f.triangles);
        // 2,048 triangles of a smooth ridge: at most BOT_MAX_BRUSHES after the doubling.
        assert!(f.triangles <= BOT_MAX_BRUSHES, "{} triangles at {}", f.triangles, f.tolerance);
        assert!(
            f.deviation > 0.0 && f.deviation <= f.tolerance * 1.01,
            "{} over {}",
            f.deviation,
            f.tolerance
        );
        // Every brush corner is under the ridge's height there (the floor was moved back).
        let h = |x: f64| 300.0 * (x / 2048.0 * std::f64::consts::PI).sin();
        for b in &f.brushes {
            assert!(b.sides.iter().all(|s| s.surface == Surface::BotClip) && b.detail);
            for p in brush_vertices(b) {
                assert!(p.z <= h(p.x.clamp(0.0, 2048.0)) + 1e-6, "{p:?} above the surface");
            }
        }
    }

    #[test]
    fn auto_is_for_levels_of_many_brushes() {
        assert!(!BotClip::Auto.wanted(AUTO_MIN_BRUSHES));
        assert!(BotClip::Auto.wanted(AUTO_MIN_BRUSHES + 1));
        assert!(BotClip::On.wanted(1));
        assert!(!BotClip::Off.wanted(100_000));
    }
}
