//! `demo`: the built-in benched pit as an ASCII point file, or LAS/LAZ when the output
//! is named so (fixtures, benchmarks); the surfaces that provoke offset overlap as OBJ
//! (a narrow channel, a sharp ridge); or a closed room, sealed or holed, for the leak
//! search; or the tunnel network (a closed underground surface) as `x y z` points with
//! its exact volume and area.

use crate::files::Output;
use crate::status::Status;
use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use quarry_core::demo::{self, ChannelOptions, PitOptions, RidgeOptions, RoomOptions, TunnelOptions};
use std::path::PathBuf;

/// Which demo to write.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    /// A benched open pit with a haul ramp, as `x y z` points.
    Pit,
    /// Two pits either side of a rock wall that thins to 0.4 m (OBJ surface): its
    /// prisms overlap at offsets over 0.4.
    Channel,
    /// A knife-edge ridge 20 m high and 4 m wide at its foot (OBJ surface).
    Ridge,
    /// A closed 40 x 32 x 16 m room (OBJ surface, faces out: `tss2map --extrude`).
    Room,
    /// The room with a 2 m square missing from its +x wall: it leaks.
    HoledRoom,
    /// An underground network, as `x y z` points: three levels of 4 m drifts, a shaft
    /// and two ramps (`--method closed` meshes it).
    Tunnels,
}

/// Write the built-in demo: a benched open pit with a haul ramp, as `x y z` points.
#[derive(Args, Debug, Clone)]
pub struct Demo {
    /// Which demo.
    #[arg(long, value_enum, default_value_t = Shape::Pit)]
    pub shape: Shape,
    /// Samples along each side of the survey area (grid x grid points; the pit).
    #[arg(long, value_name = "N", default_value_t = 120, value_parser = clap::value_parser!(u32).range(2..=4000))]
    pub grid: u32,
    /// Seed of the jitter (the pit).
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
    /// Tunnels: about this many points (e.g. 6813, 200000, 1000000); sets the spacing.
    #[arg(long, value_name = "N", conflicts_with = "spacing")]
    pub points: Option<usize>,
    /// Tunnels: distance between samples in metres (default 0.5, about 57,000 points).
    #[arg(long, value_name = "M")]
    pub spacing: Option<f64>,
    /// Tunnels: standard deviation of the noise added to each coordinate, in metres.
    #[arg(long, value_name = "M", default_value_t = 0.0)]
    pub noise: f64,
    /// The file to write (default: stdout). The pit: `x y z` text, or LAS / LAZ when it
    /// ends in `.las` / `.laz` (its ground points: the pit's floor and berms are class 2);
    /// the other shapes: OBJ.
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
        let mesh = match self.shape {
            Shape::Pit => return self.pit(&out, status),
            Shape::Tunnels => return self.tunnels(&out, status),
            Shape::Channel => demo::channel(&ChannelOptions::default()),
            Shape::Ridge => demo::ridge(&RidgeOptions::default()),
            Shape::Room => demo::room(&RoomOptions::default()),
            Shape::HoledRoom => demo::room(&RoomOptions::holed()),
        };
        let comment = format!("Quarry demo: {:?} (metres)", self.shape).to_lowercase();
        out.write(&quarry_core::write::obj::write_mesh(&mesh.vertices, &mesh.triangles, &comment))?;
        status.line(format_args!(
            "{} contains {} points, {} faces",
            out.name(),
            mesh.vertices.len(),
            mesh.triangles.len()
        ));
        Ok(())
    }

    /// The tunnel network's points, with its exact volume and area.
    fn tunnels(&self, out: &Output, status: &Status) -> Result<()> {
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
        Ok(())
    }

    /// The pit's points, as text or LAS / LAZ.
    fn pit(&self, out: &Output, status: &Status) -> Result<()> {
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
