//! Writers: [`Level`](crate::solid::Level) -> Quake III `.map`, Torque pieces and mission
//! (one `.zip`), PLY for the intermediate `.points` and `.tss` files, and q3map2's
//! `.lin` leak point file.
//!
//! Output is deterministic: floats are formatted by [`num`] with fixed rules, so the
//! same level gives the same bytes on every target and thread count.

pub mod hints;
pub mod lin;
pub mod num;
pub mod ply;
pub mod quake3;
pub mod rmat;
pub mod tets;
pub mod torque;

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
        // Both ship with Quake III (baseq3): a plain dirt image and a sky shader with a sun.
        MapOptions { texture: "organics/dirt".into(), sky: "skies/toxicsky".into() }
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
    /// The integer profile's resolution is not usable.
    #[error(
        "the Torque integer resolution {0} must be a power of two from 1/64 to 1024 file units a map unit"
    )]
    Resolution(f64),
    /// The zip archive could not be built.
    #[error("could not build the Torque archive: {0}; please report this")]
    Archive(String),
}
