//! `tss2map` (thesis 4.4): a surface -> brushes -> a Quake III `.map` or a Torque package.

use super::{
    Engine, ReadArgs, RepairArgs, SolidArgs, TorqueArgs, failed, level_name, load, report_altered,
    report_leak, report_level, report_overlap, report_repair, report_times,
};
use crate::files::Output;
use crate::status::Status;
use anyhow::Result;
use clap::Args;
use quarry_core::Stage;
use quarry_core::pipeline::{self, ConvertOptions, MeshSource};
use std::path::PathBuf;

/// Turn a surface into a level: every face becomes a prism brush, the level is sealed.
#[derive(Args, Debug, Clone)]
pub struct Tss2Map {
    #[command(flatten)]
    pub repair: RepairArgs,
    #[command(flatten)]
    pub solid: SolidArgs,
    #[command(flatten)]
    pub torque_args: TorqueArgs,
    #[command(flatten)]
    pub read: ReadArgs,
    /// Game engine to write for: a Quake III `.map` for a compiler (quake3 is q3map2;
    /// q3map and q3map2-gtk refuse a level past their limits with the figure) or a
    /// Torque package.
    #[arg(long, value_enum, default_value_t = Engine::Quake3)]
    pub engine: Engine,
    /// The `.map` (quake3) or `.zip` (torque) to write (default: stdout).
    #[arg(short, long, value_name = "F")]
    pub output: Option<PathBuf>,
    /// The surface: `.tss`, PLY, OBJ, STL, DXF faces or a Surpac DTM (default or `-`:
    /// stdin).
    #[arg(value_name = "INPUT")]
    pub input: Option<PathBuf>,
}

impl Tss2Map {
    /// Run the command.
    ///
    /// # Errors
    /// A file cannot be read or written, it has no faces, or no level can be built.
    pub fn run(&self, status: &mut Status) -> Result<()> {
        let out = Output::new(self.output.as_deref());
        let torque = self.engine == Engine::Torque;
        if torque {
            out.check_binary("a Torque .zip")?;
        }
        let inputs = load(status, &[self.input.as_deref()], &self.read)?;
        let name = inputs[0].name.clone();
        status.line(format_args!("Reading {name}..."));

        let mut opts = ConvertOptions::default();
        opts.mesh = MeshSource::Keep;
        opts.torque = torque;
        opts.name = level_name(out.stem(), &name);
        self.repair.apply(&mut opts);
        self.solid.apply(&mut opts);
        opts.engine = self.engine.profile();
        self.torque_args.apply(&mut opts);
        self.solid.announce(status);
        self.read.apply(&mut opts);
        let mut clock = status.clock(&Stage::ALL);
        let run = pipeline::convert(&inputs, &opts, &mut clock);
        status.done();
        let products = run.map_err(|e| failed(e, status.tool(), &name, &inputs))?;
        let stats = &products.stats;
        status.line(format_args!("{name} contains {} faces", stats.faces_read));
        report_repair(status, &stats.repair);
        status.warnings(&products.warnings);
        // Simplifying, or merging across a channel, changes the faces: count those then
        // extruded.
        let faces = if stats.overlap.altered_surface() || stats.simplified.is_some() {
            stats.faces
        } else {
            stats.faces_read
        };
        report_level(status, stats, &products.level, faces);
        report_overlap(status, stats, self.solid.overlap.0);
        match (torque, &products.torque_zip) {
            (true, Some(zip)) => {
                status.line(format_args!("Torque package of {} pieces", stats.torque_pieces));
                out.write(zip)?;
            }
            _ => out.write(&products.map)?,
        }
        // A leaking level is written (to look at with its .lin) but not reported complete.
        report_leak(status, &products, &out)?;
        status.line(format_args!("{} is complete", out.name()));
        report_altered(status, stats, &out.name());
        report_times(status, &clock, 1);
        status.verbose(3, format_args!("{stats:?}"));
        Ok(())
    }
}
