//! `demo`: the built-in benched pit as an ASCII point file (fixtures, benchmarks), or
//! the surfaces that provoke offset overlap as OBJ (a narrow channel, a sharp ridge),
//! or a closed room, sealed or holed, for the leak search.

use crate::files::Output;
use crate::status::Status;
use anyhow::Result;
use clap::{Args, ValueEnum};
use quarry_core::demo::{self, ChannelOptions, PitOptions, RidgeOptions, RoomOptions};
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
    /// The file to write (default: stdout).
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
            Shape::Pit => {
                let opts = PitOptions { grid: self.grid as usize, seed: self.seed, ..PitOptions::default() };
                out.write(&demo::pit(&opts))?;
                status.line(format_args!("{} contains {} points", out.name(), opts.grid * opts.grid));
                return Ok(());
            }
            Shape::Channel => demo::channel(&ChannelOptions::default()),
            Shape::Ridge => demo::ridge(&RidgeOptions::default()),
            Shape::Room => demo::room(&RoomOptions::default()),
            Shape::HoledRoom => demo::room(&RoomOptions::holed()),
        };
        let comment = format!("Quarry demo: {:?} (metres)", self.shape).to_lowercase();
        out.write(&crate::obj::write_mesh(&mesh.vertices, &mesh.triangles, &comment))?;
        status.line(format_args!(
            "{} contains {} points, {} faces",
            out.name(),
            mesh.vertices.len(),
            mesh.triangles.len()
        ));
        Ok(())
    }
}
