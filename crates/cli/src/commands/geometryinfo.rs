//! `geometryinfo` (thesis 4.5): the figures of a surface as a readable text report (or
//! `--json`): the statistics block of Table 5.2 (points, faces, dimensions, surface
//! area, and the volume of a closed surface), the surface's closure and, with
//! `--repair`, what repair changed first. Any surface Quarry reads, or points, which
//! are reconstructed as `points2tss` would (it says so).

use super::{MeshArgs, ReadArgs, RepairArgs, explain, load, read_surveys, report_repair};
use crate::files::Output;
use crate::status::Status;
use anyhow::{Context, Result};
use clap::Args;
use quarry_core::analyse::GeometryReport;
use quarry_core::analyse::skeleton::skeleton;
use quarry_core::cloud::{self, CombineOptions};
use quarry_core::pipeline::{self, ConvertOptions, MeshSource, Surfaced};
use quarry_core::solid::SideChoice;
use quarry_core::{Mesh, Stage, mesh};
use std::path::PathBuf;

/// Measure a surface: points, faces, dimensions, area and (closed) volume.
#[derive(Args, Debug, Clone)]
pub struct GeometryInfo {
    /// Repair the surface before measuring (clean, orient, umbrella test, holes as
    /// `--holes` says, `--interpolate`) and report what it changed.
    #[arg(long)]
    pub repair: bool,
    /// The surface is a closed one (underground workings, a body): with `--repair`,
    /// every hole is filled, as for a surface `tss2map --extrude` would extrude.
    #[arg(long)]
    pub closed: bool,
    /// Write JSON (keys `points`, `faces`, `dimensions`, `area`, `volume`, `closed`,
    /// `repair`, `skeleton`: `junctions`, `segments`, `regions` with each region's
    /// `volume`, `area` and `smallest_section`, ...) instead of text.
    #[arg(long)]
    pub json: bool,
    /// Leave out the skeleton and regions of a closed surface (tetrahedra, reduced
    /// medial axis, volumetric thresholds: the slow part on a large surface).
    #[arg(long)]
    pub no_skeleton: bool,
    #[command(flatten)]
    pub repair_args: RepairArgs,
    #[command(flatten)]
    pub mesh: MeshArgs,
    #[command(flatten)]
    pub read: ReadArgs,
    /// The report to write (default: stdout).
    #[arg(short, long, value_name = "F")]
    pub output: Option<PathBuf>,
    /// The surface (`.tss`, PLY, OBJ, STL, DXF faces, Surpac DTM) or points (any
    /// format points2tss reads; default or `-`: stdin).
    #[arg(value_name = "INPUT")]
    pub input: Option<PathBuf>,
}

impl GeometryInfo {
    /// Run the command.
    ///
    /// # Errors
    /// A file cannot be read or written, or points cannot be triangulated.
    pub fn run(&self, status: &mut Status) -> Result<()> {
        let out = Output::new(self.output.as_deref());
        let inputs = load(status, &[self.input.as_deref()], &self.read)?;
        let name = inputs[0].name.clone();
        let mut opts = ConvertOptions::default();
        self.mesh.apply(&mut opts);
        self.read.apply(&mut opts);
        self.repair_args.apply(&mut opts);
        if self.closed {
            opts.side = SideChoice::Extrude;
        }
        let surveys = read_surveys(status, &inputs, &opts)?;
        let has_faces = surveys.iter().all(|s| !s.triangles.is_empty());
        let mut report = GeometryReport { input: name.clone(), ..GeometryReport::default() };
        let (surface, origin) = if has_faces {
            let mut combine = CombineOptions::default();
            combine.merge_distance = opts.merge_distance;
            let c = cloud::combine(&surveys, &combine);
            let raw = Mesh::new(c.points, c.triangles);
            let surface = if self.repair {
                let (m, r, w) = mesh::repair(raw, &opts.repair_options(self.closed));
                report_repair(status, &r);
                status.warnings(&w);
                report.repair = Some(r);
                m
            } else {
                raw
            };
            (surface, c.origin)
        } else {
            status.line(format_args!("{name} has no faces: reconstructing it as points2tss would"));
            opts.mesh = MeshSource::Delaunay;
            let mut warnings = Vec::new();
            let mut clock = status.clock(&[Stage::Cloud, Stage::Reconstruct, Stage::Repair]);
            let made = pipeline::surface(&surveys, &opts, &mut clock, &mut warnings);
            status.done();
            let Surfaced { cloud, mesh, method, repair, .. } = made
                .map_err(|e| explain(e, status.tool(), &name))
                .with_context(|| format!("cannot triangulate {name}"))?;
            if let Some(m) = &method {
                status.line(format_args!("Meshing with {m}"));
                report.reconstructed = Some(m.method.to_string());
            }
            report_repair(status, &repair);
            status.warnings(&warnings);
            if self.repair {
                report.repair = Some(repair);
            }
            (mesh, cloud.origin)
        };
        report.measures = pipeline::survey_measures(&surface, origin);
        if report.measures.inward {
            status.warn(format_args!(
                "{name} is closed but its normals point inward (its volume is given as a size); --repair orients it"
            ));
        }
        if report.measures.closed && !self.no_skeleton {
            match skeleton(&surface, origin, &mut |step| {
                status.verbose(1, format_args!("Computing the {}", step.name()))
            }) {
                Ok(k) => {
                    let r = k.report();
                    status.line(format_args!(
                        "Skeleton: {} junctions, {} segments, {} regions, {} portals",
                        r.junctions,
                        r.segments,
                        r.regions.len(),
                        r.portals
                    ));
                    report.skeleton = Some(r);
                }
                Err(e) => status.warn(format_args!("{name}: no skeleton and regions: {e}")),
            }
        }
        let bytes = if self.json {
            let mut text =
                serde_json::to_string_pretty(&report).context("cannot write the report as JSON")?;
            text.push('\n');
            text.into_bytes()
        } else {
            report.text().into_bytes()
        };
        out.write(&bytes)?;
        if out.path().is_some() {
            status.line(format_args!("{} holds the report of {name}", out.name()));
        }
        Ok(())
    }
}
