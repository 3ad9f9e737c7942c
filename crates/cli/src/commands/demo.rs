//! `demo`: the built-in benched pit as an ASCII point file (fixtures, benchmarks).

use crate::files::Output;
use crate::status::Status;
use anyhow::Result;
use clap::Args;
use quarry_core::demo::{self, PitOptions};
use std::path::PathBuf;

/// Write the built-in demo: a benched open pit with a haul ramp, as `x y z` points.
#[derive(Args, Debug, Clone)]
pub struct Demo {
    /// Samples along each side of the survey area (grid x grid points).
    #[arg(long, value_name = "N", default_value_t = 120, value_parser = clap::value_parser!(u32).range(2..=4000))]
    pub grid: u32,
    /// Seed of the jitter.
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
    /// The point file to write (default: stdout).
    #[arg(short, long, value_name = "F")]
    pub output: Option<PathBuf>,
}

impl Demo {
    /// Run the command.
    ///
    /// # Errors
    /// The output cannot be written.
    pub fn run(&self, status: &mut Status) -> Result<()> {
        let out = Output::new(self.output.as_deref());
        let opts = PitOptions { grid: self.grid as usize, seed: self.seed, ..PitOptions::default() };
        out.write(&demo::pit(&opts))?;
        status.line(format_args!("{} contains {} points", out.name(), opts.grid * opts.grid));
        Ok(())
    }
}
