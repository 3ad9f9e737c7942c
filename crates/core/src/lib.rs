//! # quarry-core
//!
//! Turns survey data of mines, pits, caves and terrain into game-engine levels.
//! Pure Rust, `f64` throughout, no I/O of its own: callers hand it bytes and a
//! progress sink, so the same code runs in the CLI, the browser worker and the tests.
//!
//! ```text
//!  bytes ──read──▶ Survey ──cloud::combine──▶ Cloud ──reconstruct──▶ Mesh
//!                                                                      │
//!                                         mesh::orient (interior/exterior)
//!                                                                      ▼
//!   .map / .zip ◀──write── Level ◀──solid::build_level (extrude, seal, entities)
//! ```
//!
//! [`pipeline::convert`] runs every stage with one [`pipeline::ConvertOptions`].

pub mod analyse;
pub mod bsp;
pub mod cloud;
pub mod demo;
pub mod digest;
pub mod geom;
pub mod mesh;
pub mod pipeline;
pub mod progress;
pub mod read;
pub mod reconstruct;
pub mod register;
pub mod solid;
pub mod spatial;
pub mod survey;
pub mod write;

pub use geom::DVec3;
pub use mesh::Mesh;
pub use progress::{NoProgress, Progress, Stage, StageTimes};
pub use survey::{Survey, SurveyCounts, Warning};
