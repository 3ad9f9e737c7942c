//! The `.mis` mission: one `InteriorInstance` a piece, placed so the pieces meet
//! where the Quake III level's brushes do.
//!
//! Torque places an interior's point `p` (its `.dif` coordinates, which map2dif made
//! from the piece's file coordinates divided by `geometry_scale`) at
//! `position + rotation * (scale * p)` (`InteriorInstance`, `SceneObject::setTransform`).
//! A piece holds the level's points `q` (map units) as `file = r * (q - origin)` (`r`
//! its resolution per axis) and is written with `geometry_scale = 32 * min(r)`; the
//! mission gives it `position = origin / 32`, no rotation and `scale = min(r) / r`,
//! so every piece's point lands on `q / 32` ([`WORLD_UNIT`]) in the world: one world
//! unit is 32 map units (a metre at Quarry's default scale), and neighbouring pieces
//! meet without a gap or an overlap.

use super::{PieceInfo, WORLD_UNIT};
use crate::geom::{Aabb, DVec3};
use crate::solid::Level;
use crate::write::num::f64_string;
use std::fmt::Write as _;

/// A TorqueScript string literal's contents.
pub fn ts_escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '"' => o.push_str("\\\""),
            '\\' => o.push_str("\\\\"),
            '\n' | '\r' | '\t' => o.push(' '),
            c => o.push(c),
        }
    }
    o
}

/// Exact decimal of a number that is a binary fraction (origins are whole file units
/// and resolutions powers of two): Rust's shortest round-trip form, the same on every
/// target.
pub fn exact(v: f64) -> String {
    if v == 0.0 { "0".into() } else { format!("{v}") }
}

fn exact3(p: DVec3) -> String {
    format!("{} {} {}", exact(p.x), exact(p.y), exact(p.z))
}

/// `x y z` of an entity's `origin` key, in map units.
pub fn entity_origin(keys: &[(String, String)]) -> Option<DVec3> {
    let (_, v) = keys.iter().find(|(k, _)| k == "origin")?;
    let mut it = v.split_whitespace().map(str::parse::<f64>);
    let p = DVec3::new(it.next()?.ok()?, it.next()?.ok()?, it.next()?.ok()?);
    (it.next().is_none() && p.is_finite()).then_some(p)
}

/// World coordinates of a level point (map units).
pub fn world(q: DVec3) -> DVec3 {
    q / WORLD_UNIT
}

/// The `.mis` text: MissionInfo, MissionArea, Sky, Sun, the pieces, the player's
/// spawn sphere(s). No terrain: the pieces are the ground.
pub fn mission(level: &Level, name: &str, interior_path: &str, pieces: &[PieceInfo], bounds: Aabb) -> String {
    let bounds = if bounds.is_empty() || !bounds.min.is_finite() || !bounds.max.is_finite() {
        Aabb::from_points(&[DVec3::ZERO])
    } else {
        bounds
    };
    let wmin = world(bounds.min);
    let wmax = world(bounds.max);
    let margin = 16.0;
    let ax = (wmin.x - margin).floor();
    let ay = (wmin.y - margin).floor();
    let aw = (wmax.x + margin).ceil() - ax;
    let ah = (wmax.y + margin).ceil() - ay;
    let extent = (wmax - wmin).length();
    let visible = (extent * 1.5).clamp(500.0, 4000.0).round();
    let fog = (visible * 0.6).round();
    let ceiling = (wmax.z + margin).ceil();
    let interior_path = ts_escape(interior_path.trim_end_matches('/'));
    let brushes: usize = pieces.iter().map(|p| p.brushes).sum();

    let mut s = String::with_capacity(2048 + pieces.len() * 256);
    // `write!` into a String cannot fail.
    let _ = write!(
        s,
        "//--- OBJECT WRITE BEGIN ---\n\
         new SimGroup(MissionGroup) {{\n\
         \n   new ScriptObject(MissionInfo) {{\n\
         \x20     name = \"{name}\";\n\
         \x20     desc0 = \"Quarry level: {brushes} brushes in {p} interior pieces, made from survey data.\";\n\
         \x20  }};\n\
         \x20  new MissionArea(MissionArea) {{\n\
         \x20     area = \"{ax} {ay} {aw} {ah}\";\n\
         \x20     flightCeiling = \"{ceiling}\";\n\
         \x20     flightCeilingRange = \"20\";\n\
         \x20     locked = \"true\";\n\
         \x20  }};\n\
         \x20  new Sky(Sky) {{\n\
         \x20     position = \"0 0 0\";\n\
         \x20     rotation = \"1 0 0 0\";\n\
         \x20     scale = \"1 1 1\";\n\
         \x20     materialList = \"~/data/skies/sky_day.dml\";\n\
         \x20     cloudHeightPer[0] = \"0.349971\";\n\
         \x20     cloudHeightPer[1] = \"0.3\";\n\
         \x20     cloudHeightPer[2] = \"0.199973\";\n\
         \x20     cloudSpeed1 = \"0.0005\";\n\
         \x20     cloudSpeed2 = \"0.001\";\n\
         \x20     cloudSpeed3 = \"0.0003\";\n\
         \x20     visibleDistance = \"{visible}\";\n\
         \x20     fogDistance = \"{fog}\";\n\
         \x20     fogColor = \"0.6 0.6 0.6 1\";\n\
         \x20     fogStorm1 = \"0\";\n\
         \x20     fogStorm2 = \"0\";\n\
         \x20     fogStorm3 = \"0\";\n\
         \x20     fogVolume1 = \"0 0 0\";\n\
         \x20     fogVolume2 = \"0 0 0\";\n\
         \x20     fogVolume3 = \"0 0 0\";\n\
         \x20     windVelocity = \"1 0 0\";\n\
         \x20     SkySolidColor = \"0.6 0.6 0.6 1\";\n\
         \x20     useSkyTextures = \"1\";\n\
         \x20     renderBottomTexture = \"0\";\n\
         \x20     noRenderBans = \"0\";\n\
         \x20  }};\n\
         \x20  new Sun() {{\n\
         \x20     direction = \"0.57735 0.57735 -0.57735\";\n\
         \x20     color = \"0.7 0.7 0.7 1\";\n\
         \x20     ambient = \"0.4 0.4 0.4 1\";\n\
         \x20  }};\n",
        p = pieces.len(),
    );
    for info in pieces {
        let _ = write!(
            s,
            "   new InteriorInstance() {{\n\
             \x20     position = \"{}\";\n\
             \x20     rotation = \"1 0 0 0\";\n\
             \x20     scale = \"{}\";\n\
             \x20     interiorFile = \"{interior_path}/{name}/{}.dif\";\n\
             \x20     showTerrainInside = \"0\";\n\
             \x20  }};\n",
            exact3(DVec3::from_array(info.position)),
            exact3(DVec3::from_array(info.scale)),
            info.base,
        );
    }
    let spawns: Vec<DVec3> = level
        .entities
        .iter()
        .filter(|e| e.classname == "info_player_start")
        .filter_map(|e| entity_origin(&e.keys))
        .collect();
    if !spawns.is_empty() {
        s.push_str("   new SimGroup(PlayerDropPoints) {\n");
        for p in spawns {
            let w = world(p);
            let _ = write!(
                s,
                "      new SpawnSphere() {{\n\
                 \x20        position = \"{} {} {}\";\n\
                 \x20        rotation = \"1 0 0 0\";\n\
                 \x20        scale = \"1 1 1\";\n\
                 \x20        dataBlock = \"SpawnSphereMarker\";\n\
                 \x20        radius = \"1\";\n\
                 \x20        sphereWeight = \"1\";\n\
                 \x20        indoorWeight = \"1\";\n\
                 \x20        outdoorWeight = \"1\";\n\
                 \x20     }};\n",
                f64_string(w.x),
                f64_string(w.y),
                f64_string(w.z),
            );
        }
        s.push_str("   };\n");
    }
    let lights = level.entities.iter().filter(|e| e.classname == "light").count();
    if lights > 0 {
        let _ = writeln!(
            s,
            "   // The level's Quake III `light` entities ({lights}) are left out: the pieces \
             are lit by the Sun and the interiors' ambient colour."
        );
    }
    s.push_str("};\n//--- OBJECT WRITE END ---\n");
    s
}
