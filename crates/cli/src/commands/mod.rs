//! One plain struct per subcommand (lyon's CLI), each with a `run`.

pub mod convert;
pub mod demo;
pub mod points;
pub mod points2tss;
pub mod regions;
pub mod tss2map;

use crate::status::Status;
use anyhow::Result;
use clap::{Args, ValueEnum};
use quarry_core::pipeline::{ConvertError, ConvertOptions, Input, MeshSource, Stats};
use quarry_core::read::{self, Format, ReadOptions};
use quarry_core::reconstruct::regions::Regions;
use quarry_core::reconstruct::{Length, MaxEdge, ReconstructError};
use quarry_core::solid::Level;
use quarry_core::solid::SideChoice;
use quarry_core::{DVec3, Survey};

/// Options of the 2.5D triangulation (`points2tss`, `convert`).
#[derive(Args, Clone, Debug)]
pub struct MeshArgs {
    /// Longest border edge kept by the 2.5D triangulation: `@x` = x times the median
    /// edge, a length in file units, or `none` to keep the whole convex hull.
    #[arg(long, value_name = "X|@X|none", default_value_t = MaxEdge::default())]
    pub max_edge: MaxEdge,
    /// Mesh in k-d regions in parallel (thesis 2.4): the most points per region, `auto`
    /// (regions for clouds of 262,144 points or more) or `off`. Same faces either way.
    #[arg(long, value_name = "N|auto|off", default_value_t = Regions::default())]
    pub regions: Regions,
}

impl MeshArgs {
    /// Into the pipeline's options.
    pub fn apply(&self, opts: &mut ConvertOptions) {
        opts.max_edge = self.max_edge;
        opts.regions = self.regions;
    }
}

/// Target engine of `tss2map`.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Engine {
    /// A Quake III `.map` (q3map2, NetRadiant).
    #[value(name = "quake3")]
    Quake3,
    /// A Torque package: `.mis` and `.map` pieces for map2dif, in a `.zip`.
    #[value(name = "torque")]
    Torque,
}

/// How `convert` makes the surface.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshChoice {
    /// Keep the input's faces when every input has faces, else 2.5D Delaunay.
    Auto,
    /// Always re-mesh the points with 2.5D Delaunay.
    Delaunay,
    /// Keep the input's faces.
    Keep,
}

impl From<MeshChoice> for MeshSource {
    fn from(m: MeshChoice) -> MeshSource {
        match m {
            MeshChoice::Auto => MeshSource::Auto,
            MeshChoice::Delaunay => MeshSource::Delaunay,
            MeshChoice::Keep => MeshSource::Keep,
        }
    }
}

/// Options of the extrusion (`tss2map`, `convert`).
#[derive(Args, Clone, Debug)]
pub struct SolidArgs {
    /// Brush depth: `@x` = x times the mean edge length, or a length in file units.
    #[arg(long, value_name = "X|@X", default_value_t = Length::default())]
    pub offset: Length,
    /// Put the brushes below the surface (open pits and terrain; adds the bounding hull).
    #[arg(long, conflicts_with = "extrude")]
    pub intrude: bool,
    /// Put the brushes outside the surface (closed underground workings).
    #[arg(long)]
    pub extrude: bool,
    /// Map units per file unit (default: 32, or less so the level fits the world).
    #[arg(long, value_name = "S")]
    pub scale: Option<f64>,
    /// Texture of the surveyed surface (Quake III shader name without `textures/`).
    #[arg(long, value_name = "T")]
    pub texture: Option<String>,
}

impl SolidArgs {
    /// Into the pipeline's options.
    pub fn apply(&self, opts: &mut ConvertOptions) {
        opts.offset = self.offset;
        opts.side = if self.intrude {
            SideChoice::Intrude
        } else if self.extrude {
            SideChoice::Extrude
        } else {
            SideChoice::Auto
        };
        opts.scale = self.scale;
        if let Some(t) = &self.texture {
            opts.map.texture.clone_from(t);
        }
    }
}

/// The comment written in `.points` and `.tss` files: the file point the pipeline
/// shifts to zero (the files themselves hold absolute coordinates).
pub fn origin_comment(origin: DVec3) -> String {
    format!("quarry origin {} {} {}", origin.x, origin.y, origin.z)
}

/// Read one input into a survey, saying so on the status lines.
pub fn read_survey(status: &Status, input: &Input) -> Result<Survey> {
    status.line(format_args!("Reading {}...", input.name));
    let survey = read::read(&input.name, &input.bytes, &ReadOptions::default())?;
    Ok(survey)
}

/// The thesis's "contains" line for what a reader found: DXF counts its entities
/// (`0 points, 0 segments, 489 faces, 0 curves`), point files their points and faces,
/// PLY files their points (and faces, when there are any).
pub fn contents(input: &Input, survey: &Survey) -> String {
    let c = &survey.counts;
    let what = match read::detect(&input.name, &input.bytes) {
        Format::Dxf => {
            format!("{} points, {} segments, {} faces, {} curves", c.points, c.segments, c.faces, c.skipped)
        }
        Format::Points => format!("{} points, {} faces", survey.vertices.len(), survey.triangles.len()),
        _ if survey.triangles.is_empty() => format!("{} points", survey.vertices.len()),
        _ => format!("{} points, {} faces", survey.vertices.len(), survey.triangles.len()),
    };
    format!("{} contains {what}", input.name)
}

/// Say where to go next when a conversion that keeps faces got none.
pub fn explain(e: ConvertError, tool: &str, names: &str) -> anyhow::Error {
    match e {
        ConvertError::Reconstruct(ReconstructError::NoFaces) if tool == "tss2map" => {
            anyhow::anyhow!(
                "{names} has no faces: {tool} needs a surface; make one with `quarry points2tss` first"
            )
        }
        e => anyhow::Error::new(e),
    }
}

/// The figures of a built level: offset, units, brushes, and how many of the `faces`
/// given made no prism (degenerate, repeated, or collapsed edges).
pub fn report_level(status: &Status, stats: &Stats, level: &Level, faces: usize) {
    status.line(format_args!("Offset is {:.4}", stats.offset));
    let [x, y, z] = level.units.origin;
    status.line(format_args!("Scale is {} map units per unit, origin ({x}, {y}, {z})", stats.scale));
    status.line(format_args!(
        "{} prisms ({} converged), {} hull brushes",
        stats.prisms,
        stats.converged,
        stats.brushes - stats.prisms
    ));
    if stats.prisms < faces {
        status.line(format_args!("{} of {faces} faces made no prism", faces - stats.prisms));
    }
}

/// Level name for the Torque package: the output's stem, else the input's, else `quarry`.
pub fn level_name(output: Option<String>, input: &str) -> String {
    output
        .or_else(|| std::path::Path::new(input).file_stem().map(|s| s.to_string_lossy().into_owned()))
        .filter(|s| !s.starts_with('<'))
        .unwrap_or_else(|| "quarry".into())
}
