//! The level handed to the writers: brushes in map units, entities, the unit transform.

use crate::geom::{Aabb, DVec3};
use serde::Serialize;

/// What a brush side shows; each writer maps it to its engine's texture names.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub enum Surface {
    /// The surveyed surface, drawn with the level's visible texture.
    Visible,
    /// Never seen: `common/caulk` in Quake III, `NULL` in Torque.
    Hidden,
    /// The inside of the hull's ceiling over an open pit.
    Sky,
    /// The bots' floor (`solid::botclip`): `common/botclip`, seen by bspc only.
    BotClip,
}

/// One brush side: the plane through three points, listed clockwise seen from
/// outside the brush (q3map2: normal = normalize((p2-p0) x (p1-p0)) points out).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Side {
    /// Three points on the plane, in map units.
    pub points: [DVec3; 3],
    /// What the side shows.
    pub surface: Surface,
}

/// Where a brush came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum BrushSource {
    /// The prism of this triangle of the oriented mesh.
    Triangle(u32),
    /// The brush of a polygon of coplanar triangles (`solid::merge`), by its first
    /// (lowest) triangle of the oriented mesh.
    Polygon(u32),
    /// A slab of the sealing hull.
    Hull,
    /// A hidden prism of bspc's plane reserve (`solid::reserve`), inside the hull's floor.
    Reserve,
}

impl BrushSource {
    /// A brush of the surface (a prism or a polygon), not of the hull.
    pub fn is_surface(self) -> bool {
        matches!(self, BrushSource::Triangle(_) | BrushSource::Polygon(_))
    }
}

/// A convex brush.
#[derive(Clone, Debug, PartialEq)]
pub struct Brush {
    /// Four or more sides.
    pub sides: Vec<Side>,
    /// Detail brushes take no part in vis; the hull is structural.
    pub detail: bool,
    /// Where it came from.
    pub source: BrushSource,
}

/// A point entity (`info_player_start`, `light`, ...). Keys keep their order;
/// `classname` is always written first.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Entity {
    /// The entity's class.
    pub classname: String,
    /// Other keys in order, e.g. `("origin", "0 0 64")`.
    pub keys: Vec<(String, String)>,
}

/// How file coordinates (metres) become map units: `map = (file - origin) * scale`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MapUnits {
    /// File point that lands on the map's origin.
    pub origin: [f64; 3],
    /// Map units per file unit.
    pub scale: f64,
}

impl MapUnits {
    /// File coordinates to map units.
    pub fn to_map(&self, p: DVec3) -> DVec3 {
        (p - DVec3::from_array(self.origin)) * self.scale
    }
}

/// Everything the writers need.
#[derive(Clone, Debug, PartialEq)]
pub struct Level {
    /// The surface's brushes first (prisms and polygons, in the order of their first
    /// triangle), then the hull.
    pub brushes: Vec<Brush>,
    /// Extra worldspawn keys (after `classname`), in order.
    pub worldspawn: Vec<(String, String)>,
    /// Point entities.
    pub entities: Vec<Entity>,
    /// The unit transform used.
    pub units: MapUnits,
    /// Box around every brush, in map units.
    pub bounds: Aabb,
    /// The bots' own floor (`solid::botclip`, every side [`Surface::BotClip`]); when
    /// there is one, the Quake III writer puts the surface's brushes in a
    /// `func_pendulum` that bspc does not read and these in worldspawn.
    pub bot_clip: Vec<Brush>,
}
