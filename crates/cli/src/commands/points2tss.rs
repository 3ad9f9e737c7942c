//! `points2tss` (thesis 4.3): points -> surface (2.5D Delaunay for terrain, 3D
//! Delaunay and the crust for closed workings: `--method`), repaired and oriented,
//! written as a `.tss` file (binary PLY mesh, absolute coordinates). With `--plan`,
//! `--region` and `--merge` the same surface is made as a batch of independent
//! region tasks (see [`super::regions`] and docs/distributed.md).

use super::{
    MeshArgs, ReadArgs, RepairArgs, explain, load, origin_comment, read_surveys, regions, report_method,
    report_places, report_repair, report_times,
};
use crate::files::Output;
use crate::status::Status;
use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use quarry_core::pipeline::{self, ClosedStats, ConvertOptions, MeshSource, Surfaced};
use quarry_core::write::{glb, obj, ply};
use quarry_core::{DVec3, Mesh, Stage};
use std::path::{Path, PathBuf};

/// File format of the surface.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshFormat {
    /// Binary PLY (`.tss`): doubles, lossless.
    Ply,
    /// Wavefront OBJ text (for tools that read OBJ only).
    Obj,
    /// Binary glTF 2.0 (`.glb`, for viewers and engines): f32 relative to the survey
    /// origin, which the file's `asset.extras.origin` keeps; not read back by Quarry.
    Glb,
}

/// Triangulate a point cloud into a thin-surface solid (`.tss`).
#[derive(Args, Debug, Clone)]
pub struct Points2Tss {
    #[command(flatten)]
    pub mesh: MeshArgs,
    #[command(flatten)]
    pub repair: RepairArgs,
    #[command(flatten)]
    pub read: ReadArgs,
    /// Output format (default: `obj` or `glb` when the output ends so, else `ply`).
    #[arg(long, value_enum)]
    pub format: Option<MeshFormat>,
    /// The `.tss` file to write (default: stdout).
    #[arg(short, long, value_name = "F")]
    pub output: Option<PathBuf>,
    /// Write a region plan into DIR instead of meshing: `manifest.json` and one points
    /// file per k-d region (size from --regions), for a batch engine to run with
    /// `--region DIR K`, then `--merge DIR`.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["region", "merge"])]
    pub plan: Option<PathBuf>,
    /// First border of each region in --plan, in point spacings (widened where needed).
    #[arg(long, value_name = "SPACINGS", requires = "plan", value_parser = positive)]
    pub margin: Option<f64>,
    /// Mesh region K (0-based) of the plan in DIR and write its faces file there.
    #[arg(long, num_args = 2, value_names = ["DIR", "K"], conflicts_with_all = ["merge", "input", "output"])]
    pub region: Option<Vec<String>>,
    /// Merge the faces files of the plan in DIR into the surface (the same as meshing
    /// the input in one process).
    #[arg(long, value_name = "DIR", conflicts_with = "input")]
    pub merge: Option<PathBuf>,
    /// The points: `.points`, text points, LAS/LAZ, Surpac STR/DTM, DXF, PLY, OBJ, STL
    /// (default or `-`: stdin).
    #[arg(value_name = "INPUT")]
    pub input: Option<PathBuf>,
}

fn positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        _ => Err(format!("'{s}' is not a border width: give a number of spacings, 0 or more (e.g. 4)")),
    }
}

impl Points2Tss {
    /// Run the command.
    ///
    /// # Errors
    /// A file cannot be read or written, or the points cannot be triangulated.
    pub fn run(&self, status: &mut Status) -> Result<()> {
        if let Some(args) = &self.region {
            let [dir, k] = args.as_slice() else { bail!("--region needs DIR and K") };
            let k: usize = k.parse().map_err(|_| {
                anyhow::anyhow!("--region {dir} {k}: K must be a region number (0, 1, 2, ...)")
            })?;
            return regions::mesh_region(status, Path::new(dir), k);
        }
        if let Some(dir) = &self.merge {
            let out = Output::new(self.output.as_deref());
            let format = self.format_for(&out)?;
            let merged = regions::merge(status, dir)?;
            return write_surface(status, &out, format, &merged.mesh, merged.origin);
        }

        if self.plan.is_some() && self.output.is_some() {
            bail!("--plan writes its files into DIR: give --output to --merge instead");
        }
        let out = Output::new(self.output.as_deref());
        let format = if self.plan.is_none() { Some(self.format_for(&out)?) } else { None };
        let inputs = load(status, &[self.input.as_deref()], &self.read)?;
        let mut opts = ConvertOptions::default();
        opts.mesh = MeshSource::Delaunay;
        self.mesh.apply(&mut opts);
        self.repair.apply(&mut opts);
        self.read.apply(&mut opts);
        let surveys = read_surveys(status, &inputs, &opts)?;
        let name = &inputs[0].name;
        if let Some(dir) = &self.plan {
            return regions::plan(status, dir, name, &surveys, &opts, self.margin);
        }
        let mut warnings = Vec::new();
        let mut clock = status.clock(&[Stage::Cloud, Stage::Reconstruct, Stage::Repair]);
        let surface = pipeline::surface(&surveys, &opts, &mut clock, &mut warnings);
        status.done();
        let Surfaced { cloud, mesh, method, closed, regions: region_stats, repair } = surface
            .map_err(|e| explain(e, status.tool(), name))
            .with_context(|| format!("cannot triangulate {name}"))?;
        if cloud.duplicates_removed > 0 {
            status.line(format_args!("Removed {} repeated points", cloud.duplicates_removed));
        }
        let [x, y, z] = cloud.origin.to_array();
        status.verbose(2, format_args!("{} points, origin ({x}, {y}, {z})", cloud.points.len()));
        let figures = closed.as_ref().map(|r| ClosedStats::from_report(r, mesh.signed_volume()));
        report_method(status, method.as_ref(), figures.as_ref());
        if let Some(r) = &closed {
            report_places(status, r);
        }
        report_repair(status, &repair);
        if region_stats.leaves > 0 {
            status.line(format_args!(
                "Meshed in {} k-d regions ({} border points, {} widened)",
                region_stats.leaves, region_stats.border_points, region_stats.widened
            ));
        }
        status.warnings(&warnings);
        report_times(status, &clock, 1);
        write_surface(status, &out, format.unwrap_or(MeshFormat::Ply), &mesh, cloud.origin)
    }

    /// The format asked for, or the one the output's name implies; refuses binary to a
    /// terminal before any work is done.
    fn format_for(&self, out: &Output) -> Result<MeshFormat> {
        let format = self.format.unwrap_or_else(|| {
            let ext =
                out.path().and_then(|p| p.extension()).map(|e| e.to_string_lossy().to_ascii_lowercase());
            match ext.as_deref() {
                Some("obj") => MeshFormat::Obj,
                Some("glb") => MeshFormat::Glb,
                _ => MeshFormat::Ply,
            }
        });
        if format == MeshFormat::Glb {
            out.check_binary("a binary glTF file")?;
        }
        if format == MeshFormat::Ply {
            out.check_binary("a binary .tss file")?;
        }
        Ok(format)
    }
}

/// Write the surface with absolute coordinates and the origin comment. Every vertex
/// is written, used or not, so tss2map finds the same cloud (and origin) again.
pub fn write_surface(
    status: &Status,
    out: &Output,
    format: MeshFormat,
    mesh: &Mesh,
    origin: DVec3,
) -> Result<()> {
    let absolute: Vec<DVec3> = mesh.vertices.iter().map(|p| *p + origin).collect();
    let comment = origin_comment(origin);
    let bytes = match format {
        MeshFormat::Ply => ply::write_mesh(&absolute, &mesh.triangles, &comment),
        MeshFormat::Obj => obj::write_mesh(&absolute, &mesh.triangles, &comment),
        MeshFormat::Glb => glb::write_mesh(&mesh.vertices, &mesh.triangles, origin, &comment),
    };
    out.write(&bytes)?;
    status.line(format_args!("{} contains {} faces", out.name(), mesh.triangles.len()));
    Ok(())
}
