//! `demo`: the built-in benched pit as an ASCII point file, or LAS/LAZ when the output
//! is named so (fixtures, benchmarks).

use crate::files::Output;
use crate::status::Status;
use anyhow::{Context, Result};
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
    /// The point file to write (default: stdout): `x y z` text, or LAS / LAZ when it
    /// ends in `.las` / `.laz` (its ground points: the pit's floor and berms are class 2).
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
        let ext = out.path().and_then(|p| p.extension()).map(|e| e.to_ascii_lowercase());
        match ext.as_ref().and_then(|e| e.to_str()) {
            Some(kind @ ("las" | "laz")) => {
                let pts = demo::pit_points(&opts);
                // Level ground (floor and berms: a flat neighbourhood) is class 2.
                let z0 = opts.origin[2];
                let class: Vec<u8> = pts
                    .iter()
                    .map(|p| {
                        let z = p.z - z0;
                        let on_level = (z / opts.bench_height - (z / opts.bench_height).round()).abs() < 0.02;
                        if on_level { 2 } else { 1 }
                    })
                    .collect();
                let bytes = demo::las(&pts, &class, kind == "laz").context("cannot compress the points")?;
                out.write(&bytes)?;
            }
            _ => out.write(&demo::pit(&opts))?,
        }
        status.line(format_args!("{} contains {} points", out.name(), opts.grid * opts.grid));
        Ok(())
    }
}
