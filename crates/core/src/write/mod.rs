//! Writers: [`Level`](crate::solid::Level) -> Quake III `.map`, Torque pieces and mission
//! (one `.zip`), PLY for the intermediate `.points` and `.tss` files, OBJ and binary
//! glTF of a surface for other tools, and q3map2's `.lin` leak point file.
//!
//! Output is deterministic: floats are formatted by [`num`] with fixed rules, so the
//! same level gives the same bytes on every target and thread count.

pub mod glb;
pub mod hints;
pub mod lin;
pub mod num;
pub mod obj;
pub mod ply;
pub mod profile;
pub mod quake3;
pub mod rmat;
pub mod tets;
pub mod torque;

/// How the Quake III `.map`'s brush sides are written (`format`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MapFormat {
    /// Quake III (q3map2, NetRadiant, GtkRadiant): axial texture projection.
    #[default]
    Quake3,
    /// Valve 220 (TrenchBroom, ericw-tools, J.A.C.K.; q3map2 reads it too): texture
    /// axes on every side, `"mapversion" "220"` in worldspawn.
    Valve220,
}

/// Options shared by the map writers.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
#[non_exhaustive]
pub struct MapOptions {
    /// Texture of the surveyed surface (Quake III shader name without `textures/`).
    pub texture: String,
    /// Texture of the hull's ceiling over an open pit.
    pub sky: String,
}

impl Default for MapOptions {
    fn default() -> Self {
        // Both are in stock Quake III and in OpenArena (checked in tests/q3map2_engine.rs):
        // a plain dirt image and q3dm4's sky, a shader with a sun. OpenArena has no
        // `skies/toxicsky`.
        MapOptions { texture: "organics/dirt".into(), sky: "skies/xtoxicsky_dm9".into() }
    }
}

/// A level that cannot be written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WriteError {
    /// One brush alone has more sides than the engine takes.
    #[error("brush {brush} has {planes} planes; Torque takes at most {max} a brush")]
    BrushTooLarge {
        /// Index of the brush in the level.
        brush: usize,
        /// Its plane count.
        planes: usize,
        /// The engine's limit.
        max: usize,
    },
    /// The level passes a limit of the compiler it is written for (the setting
    /// `engine`: use `larger`).
    #[error(
        "{} {what}, over the limit of {} of {compiler} by {}",
        profile::thousands(*.count),
        profile::thousands(*.limit),
        profile::thousands(.count - .limit)
    )]
    OverLimit {
        /// What is counted: `brushes`, `planes`, `brush sides`.
        what: &'static str,
        /// The level's count.
        count: usize,
        /// The compiler's limit.
        limit: usize,
        /// The profile written for.
        engine: profile::Engine,
        /// Its compiler, in words.
        compiler: &'static str,
        /// The profile that takes more.
        larger: profile::Engine,
    },
    /// One brush has more sides than the Quake III compiler takes.
    #[error("brush {brush} has {sides} sides; {compiler} takes at most {max} a brush")]
    BrushSides {
        /// Index of the brush in the level.
        brush: usize,
        /// Its side count.
        sides: usize,
        /// The compiler's limit.
        max: usize,
        /// The compiler, in words.
        compiler: &'static str,
    },
    /// The integer profile's resolution is not usable.
    #[error(
        "the Torque integer resolution {0} must be a power of two from 1/64 to 1024 file units a map unit"
    )]
    Resolution(f64),
    /// The zip archive could not be built.
    #[error("could not build the Torque archive: {0}; please report this")]
    Archive(String),
}
