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
    /// Simplifying the surface to the tolerance (edge collapse).
    Simplify,
    /// Extruding or intruding triangles into brushes, sealing.
    Solid,
    /// The tree of brushes and the leak search.
    Bsp,
    /// Writing the Quake III map.
    Write,
    /// Writing the Torque package (pieces, mission, zip).
    Torque,
}

impl Stage {
    /// Every stage in pipeline order.
    pub const ALL: [Stage; 9] = [
        Stage::Read,
        Stage::Cloud,
        Stage::Reconstruct,
        Stage::Repair,
        Stage::Simplify,
        Stage::Solid,
        Stage::Bsp,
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
            Stage::Simplify => "simplify",
            Stage::Solid => "solid",
            Stage::Bsp => "bsp",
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

/// Times each stage from the caller's clock (the core reads none): the CLI, the web
/// worker and the examples feed it every progress report with their current time.
/// A stage ends when it reports 1, or when the next stage begins.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StageTimes {
    /// (stage, start, end) in the order the stages ran, in the caller's units.
    runs: Vec<(Stage, f64, Option<f64>)>,
}

impl StageTimes {
    /// Record a progress report made at time `now`.
    pub fn record(&mut self, stage: Stage, fraction: f64, now: f64) {
        match self.runs.last_mut() {
            Some(run) if run.0 == stage => {}
            last => {
                if let Some(run) = last {
                    run.2.get_or_insert(now);
                }
                self.runs.push((stage, now, None));
            }
        }
        if fraction >= 1.0
            && let Some(run) = self.runs.last_mut()
        {
            run.2 = Some(now);
        }
    }

    /// Time spent in each stage, in the order they ran (a stage still open ends at `now`).
    pub fn times(&self, now: f64) -> Vec<(Stage, f64)> {
        self.runs.iter().map(|&(stage, start, end)| (stage, end.unwrap_or(now) - start)).collect()
    }

    /// The stage reported last.
    pub fn last(&self) -> Option<Stage> {
        self.runs.last().map(|r| r.0)
    }

    /// Total time of `stage` over all its runs (0 when it did not run).
    pub fn of(&self, stage: Stage, now: f64) -> f64 {
        self.times(now).into_iter().filter(|(s, _)| *s == stage).map(|(_, t)| t).sum()
    }
}

/// A sink that ignores everything.
#[derive(Debug, Default, Clone, Copy)]
pub struct NoProgress;

impl Progress for NoProgress {
    fn report(&mut self, _stage: Stage, _fraction: f64) {}
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stages_end_at_one_or_when_the_next_begins() {
        let mut t = StageTimes::default();
        t.record(Stage::Read, 0.0, 1.0);
        t.record(Stage::Read, 1.0, 3.0);
        t.record(Stage::Cloud, 0.0, 4.0);
        t.record(Stage::Reconstruct, 0.5, 6.0);
        assert_eq!(t.times(10.0), vec![(Stage::Read, 2.0), (Stage::Cloud, 2.0), (Stage::Reconstruct, 4.0)]);
        assert_eq!(t.of(Stage::Cloud, 10.0), 2.0);
        assert_eq!(t.of(Stage::Torque, 10.0), 0.0);
        assert_eq!(t.last(), Some(Stage::Reconstruct));
    }
}
