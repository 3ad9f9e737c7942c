//! `convert`: the whole path, survey files -> level, with the figures and the time
//! each stage took.

use super::{
    MeshArgs, MeshChoice, ReadArgs, RepairArgs, SolidArgs, TorqueArgs, contents, failed, load,
    registration_line, report_altered, report_leak, report_level, report_method, report_overlap,
    report_repair, report_times,
};
use crate::files::Output;
use crate::status::Status;
use anyhow::{Result, bail};
use clap::Args;
use quarry_core::Stage;
use quarry_core::pipeline::{self, ConvertOptions};
use quarry_core::write::profile::Engine as QuakeEngine;
use std::path::{Path, PathBuf};

/// Survey files to a level in one go (dxf2points + points2tss + tss2map).
#[derive(Args, Debug, Clone)]
pub struct Convert {
    /// How the surface is made.
    #[arg(long, value_enum, default_value_t = MeshChoice::Auto)]
    pub mesh: MeshChoice,
    #[command(flatten)]
    pub mesh_args: MeshArgs,
    #[command(flatten)]
    pub repair: RepairArgs,
    #[command(flatten)]
    pub solid: SolidArgs,
    #[command(flatten)]
    pub torque_args: TorqueArgs,
    #[command(flatten)]
    pub read: ReadArgs,
    /// The Quake III compiler the map is for: q3map (id's: 32,768 brushes), q3map2-gtk
    /// (GtkRadiant 1.5's: 65,536) or q3map2 (2.5.17n: no fixed limit); a level past its
    /// limits is refused with the figure.
    #[arg(long, value_name = "q3map|q3map2-gtk|q3map2", default_value_t = QuakeEngine::default(),
          value_parser = parse_engine)]
    pub engine: QuakeEngine,
    /// Level name (file names inside the Torque package; default: the first input's name).
    #[arg(long, value_name = "NAME")]
    pub name: Option<String>,
    /// Another data set to combine with the inputs (repeatable; the same as another INPUT).
    #[arg(long, value_name = "F")]
    pub combine: Vec<PathBuf>,
    /// The Quake III `.map` to write (`-`: stdout).
    #[arg(short, long, value_name = "LEVEL.map")]
    pub output: PathBuf,
    /// Also write the Torque package (`.mis` and `.map` pieces in a `.zip`).
    #[arg(long, value_name = "LEVEL.zip")]
    pub torque: Option<PathBuf>,
    /// Survey files in any format, combined into one level (`-`: stdin).
    #[arg(value_name = "INPUT", required = true, num_args = 1..)]
    pub inputs: Vec<PathBuf>,
}

impl Convert {
    /// Run the command.
    ///
    /// # Errors
    /// A file cannot be read or written, or a stage fails.
    pub fn run(&self, status: &mut Status) -> Result<()> {
        let map_out = Output::new(Some(&self.output));
        let torque_out = self.torque.as_deref().map(|p| Output::new(Some(p)));
        if let Some(t) = &torque_out {
            if t.path().is_none() && map_out.path().is_none() {
                bail!("the map and the Torque package cannot both go to stdout: give one a file name");
            }
            t.check_binary("a Torque .zip")?;
        }
        let paths: Vec<Option<&Path>> =
            self.inputs.iter().chain(&self.combine).map(|p| Some(p.as_path())).collect();
        let inputs = load(status, &paths, &self.read)?;
        for input in &inputs {
            status.line(format_args!("Reading {}...", input.name));
        }
        let names = inputs.iter().map(|i| i.name.as_str()).collect::<Vec<_>>().join(", ");

        let mut opts = ConvertOptions::default();
        opts.mesh = self.mesh.into();
        opts.torque = torque_out.is_some();
        opts.name = match &self.name {
            Some(n) => n.clone(),
            None => stem(&inputs[0].name).unwrap_or_else(|| "quarry".into()),
        };
        self.mesh_args.apply(&mut opts);
        self.repair.apply(&mut opts);
        self.solid.apply(&mut opts);
        opts.engine = self.engine;
        self.torque_args.apply(&mut opts);
        self.solid.announce(status);
        self.read.apply(&mut opts);
        let mut clock = status.clock(&Stage::ALL);
        let run = pipeline::convert(&inputs, &opts, &mut clock);
        status.done();
        let products = run.map_err(|e| failed(e, status.tool(), &names, &inputs))?;
        let s = &products.stats;
        for st in &s.inputs {
            status.line(contents(st));
            if let Some(line) = registration_line(st) {
                status.line(line);
            }
        }
        status.line(format_args!("Read {} points and {} faces", s.points_read, s.faces_read));
        report_method(status, s.method.as_ref(), s.closed.as_ref());
        report_repair(status, &s.repair);
        status.warnings(&products.warnings);
        if s.duplicates_removed > 0 {
            status.line(format_args!("Removed {} repeated points", s.duplicates_removed));
        }
        let [dx, dy, dz] = s.dimensions;
        status.line(format_args!(
            "Surface of {} faces on {} points, {dx:.1} x {dy:.1} x {dz:.1} units, area {:.1} square units",
            s.faces, s.points, s.area
        ));
        if s.regions > 0 {
            status.line(format_args!("Meshed in {} k-d regions", s.regions));
        }
        report_level(status, s, &products.level, s.faces);
        report_overlap(status, s, self.solid.overlap.0);
        map_out.write(&products.map)?;
        if let (Some(t), Some(zip)) = (&torque_out, &products.torque_zip) {
            t.write(zip)?;
        }
        // A leaking level is written (to look at with its .lin) but not reported complete.
        report_leak(status, &products, &map_out)?;
        status.line(format_args!("{} is complete", map_out.name()));
        report_altered(status, s, &map_out.name());
        if let Some(t) = &torque_out {
            status.line(format_args!("{} is complete ({} pieces)", t.name(), s.torque_pieces));
        }
        report_times(status, &clock, 0);
        status.verbose(3, format_args!("{s:?}"));
        Ok(())
    }
}

fn parse_engine(s: &str) -> Result<QuakeEngine, String> {
    s.parse()
}

/// The file stem of an input name (`pit` for `data/pit.dxf`), unless it is stdin.
fn stem(name: &str) -> Option<String> {
    Path::new(name).file_stem().map(|s| s.to_string_lossy().into_owned()).filter(|s| !s.starts_with('<'))
}
