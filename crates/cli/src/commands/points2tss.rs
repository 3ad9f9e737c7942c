//! `points2tss` (thesis 4.3): points -> surface (2.5D Delaunay for terrain, 3D
//! Delaunay and the crust for closed workings: `--method`), repaired and oriented,
//! written as a `.tss` file (binary PLY mesh, absolute coordinates).

use super::{
    MeshArgs, ReadArgs, explain, load, origin_comment, read_surveys, report_method, report_places,
    report_times,
};
use crate::files::Output;
use crate::obj;
use crate::status::Status;
use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use quarry_core::pipeline::{self, ClosedStats, ConvertOptions, MeshSource, Surfaced};
use quarry_core::write::ply;
use quarry_core::{DVec3, Stage};
use std::path::PathBuf;

/// File format of the surface.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshFormat {
    /// Binary PLY (`.tss`): doubles, lossless.
    Ply,
    /// Wavefront OBJ text (for tools that read OBJ only).
    Obj,
}

/// Triangulate a point cloud into a thin-surface solid (`.tss`).
#[derive(Args, Debug, Clone)]
pub struct Points2Tss {
    #[command(flatten)]
    pub mesh: MeshArgs,
    #[command(flatten)]
    pub read: ReadArgs,
    /// Output format (default: `obj` when the output ends in `.obj`, else `ply`).
    #[arg(long, value_enum)]
    pub format: Option<MeshFormat>,
    /// The `.tss` file to write (default: stdout).
    #[arg(short, long, value_name = "F")]
    pub output: Option<PathBuf>,
    /// The points: `.points`, text points, LAS/LAZ, Surpac STR/DTM, DXF, PLY, OBJ, STL
    /// (default or `-`: stdin).
    #[arg(value_name = "INPUT")]
    pub input: Option<PathBuf>,
}

impl Points2Tss {
    /// Run the command.
    ///
    /// # Errors
    /// A file cannot be read or written, or the points cannot be triangulated.
    pub fn run(&self, status: &mut Status) -> Result<()> {
        let out = Output::new(self.output.as_deref());
        let format = self.format.unwrap_or_else(|| {
            let obj = out.path().and_then(|p| p.extension()).is_some_and(|e| e.eq_ignore_ascii_case("obj"));
            if obj { MeshFormat::Obj } else { MeshFormat::Ply }
        });
        if format == MeshFormat::Ply {
            out.check_binary("a binary .tss file")?;
        }
        let inputs = load(status, &[self.input.as_deref()], &self.read)?;
        let mut opts = ConvertOptions::default();
        opts.mesh = MeshSource::Delaunay;
        self.mesh.apply(&mut opts);
        self.read.apply(&mut opts);
        let surveys = read_surveys(status, &inputs, &opts)?;

        let mut warnings = Vec::new();
        let mut clock = status.clock(&[Stage::Cloud, Stage::Reconstruct, Stage::Repair]);
        let surface = pipeline::surface(&surveys, &opts, &mut clock, &mut warnings);
        status.done();
        let Surfaced { cloud, mesh, method, closed } = surface
            .map_err(|e| explain(e, status.tool(), &inputs[0].name))
            .with_context(|| format!("cannot triangulate {}", inputs[0].name))?;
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
        status.warnings(&warnings);
        report_times(status, &clock, 1);

        // Every vertex is written, used or not, so tss2map finds the same cloud
        // (and origin) again.
        let absolute: Vec<DVec3> = mesh.vertices.iter().map(|p| *p + cloud.origin).collect();
        let comment = origin_comment(cloud.origin);
        let bytes = match format {
            MeshFormat::Ply => ply::write_mesh(&absolute, &mesh.triangles, &comment),
            MeshFormat::Obj => obj::write_mesh(&absolute, &mesh.triangles, &comment),
        };
        out.write(&bytes)?;
        status.line(format_args!("{} contains {} faces", out.name(), mesh.triangles.len()));
        Ok(())
    }
}
