//! `demo`: the built-in generators (fixtures, benchmarks): the benched pit as an ASCII
//! point file, or LAS/LAZ when the output is named so; or the tunnel network with its
//! exact volume and area.

use crate::files::Output;
use crate::status::Status;
use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use quarry_core::demo::{self, PitOptions, TunnelOptions};
use std::path::PathBuf;

/// Which demo.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum DemoKind {
    /// A benched open pit with a haul ramp (a height field).
    Pit,
    /// An underground network: three levels of 4 m drifts, a shaft and two ramps.
    Tunnels,
}

/// Write a built-in demo as `x y z` points: the benched pit, or the tunnel network.
#[derive(Args, Debug, Clone)]
pub struct Demo {
    /// What to generate.
    #[arg(value_enum, default_value_t = DemoKind::Pit)]
    pub kind: DemoKind,
    /// Pit: samples along each side of the survey area (grid x grid points).
    #[arg(long, value_name = "N", default_value_t = 120, value_parser = clap::value_parser!(u32).range(2..=4000))]
    pub grid: u32,
    /// Tunnels: about this many points (e.g. 6813, 200000, 1000000); sets the spacing.
    #[arg(long, value_name = "N", conflicts_with = "spacing")]
    pub points: Option<usize>,
    /// Tunnels: distance between samples in metres (default 0.5, about 57,000 points).
    #[arg(long, value_name = "M")]
    pub spacing: Option<f64>,
    /// Tunnels: standard deviation of the noise added to each coordinate, in metres.
    #[arg(long, value_name = "M", default_value_t = 0.0)]
    pub noise: f64,
    /// Seed of the jitter (and noise).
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
    /// A setting out of range, or the output cannot be written.
    pub fn run(&self, status: &mut Status) -> Result<()> {
        let out = Output::new(self.output.as_deref());
        match self.kind {
            DemoKind::Pit => {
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
                                let on_level =
                                    (z / opts.bench_height - (z / opts.bench_height).round()).abs() < 0.02;
                                if on_level { 2 } else { 1 }
                            })
                            .collect();
                        let bytes =
                            demo::las(&pts, &class, kind == "laz").context("cannot compress the points")?;
                        out.write(&bytes)?;
                    }
                    _ => out.write(&demo::pit(&opts))?,
                }
                status.line(format_args!("{} contains {} points", out.name(), opts.grid * opts.grid));
            }
            DemoKind::Tunnels => {
                let mut opts = match self.points {
                    Some(0) => bail!("--points must be at least 1"),
                    Some(n) => TunnelOptions::with_points(n),
                    None => TunnelOptions::default(),
                };
                if let Some(s) = self.spacing {
                    if !(s.is_finite() && s >= 0.01) {
                        bail!("--spacing must be a distance of at least 0.01 m, not {s}");
                    }
                    opts.spacing = s;
                }
                if !(self.noise.is_finite() && self.noise >= 0.0) {
                    bail!("--noise must be zero or a positive distance, not {}", self.noise);
                }
                opts.noise = self.noise;
                opts.seed = self.seed;
                let t = demo::tunnel_points(&opts);
                status.verbose(
                    1,
                    format_args!(
                        "{} nodes, {} segments, {:.1} m of tunnel, spacing {:.4} m",
                        t.layout.nodes.len(),
                        t.layout.segments.len(),
                        t.layout.length(),
                        opts.spacing
                    ),
                );
                out.write(&t.to_xyz())?;
                status.line(format_args!(
                    "{} contains {} points; the solid encloses {:.3} cubic units, area {:.3} square units",
                    out.name(),
                    t.points.len(),
                    t.volume,
                    t.area
                ));
            }
        }
        Ok(())
    }
}
