//! Progress reporting and cancellation: a sink handed in by the caller.

use serde::Serialize;

/// The pipeline's stages, in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Stage {
    /// Parsing input files.
    Read,
    /// Combining, de-duplicating and ordering points.
    Cloud,
    /// Building the thin-surface solid.
    Reconstruct,
    /// Orienting and cleaning the mesh.
    Repair,
    /// Extruding or intruding triangles into brushes, sealing.
    Solid,
    /// Writing the Quake III map.
    Write,
    /// Writing the Torque package (pieces, mission, zip).
    Torque,
}

impl Stage {
    /// Every stage in pipeline order.
    pub const ALL: [Stage; 7] = [
        Stage::Read,
        Stage::Cloud,
        Stage::Reconstruct,
        Stage::Repair,
        Stage::Solid,
        Stage::Write,
        Stage::Torque,
    ];

    /// Lower-case name, as shown to users.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Read => "read",
            Stage::Cloud => "cloud",
            Stage::Reconstruct => "reconstruct",
            Stage::Repair => "repair",
            Stage::Solid => "solid",
            Stage::Write => "write",
            Stage::Torque => "torque",
        }
    }
}

/// Receives progress. `fraction` runs from 0 to 1 within a stage.
/// Returning `false` from [`Progress::keep_going`] cancels the run.
pub trait Progress {
    /// A stage advanced.
    fn report(&mut self, stage: Stage, fraction: f64);
    /// Asked between units of work; `false` stops the pipeline with `Cancelled`.
    fn keep_going(&mut self) -> bool {
        true
    }
}

/// A sink that ignores everything.
#[derive(Debug, Default, Clone, Copy)]
pub struct NoProgress;

impl Progress for NoProgress {
    fn report(&mut self, _stage: Stage, _fraction: f64) {}
}
