//! One plain struct per subcommand (lyon's CLI), each with a `run`.

pub mod convert;
pub mod demo;
pub mod points;
pub mod points2tss;
pub mod tss2map;

use crate::files::Output;
use crate::status::Status;
use anyhow::{Result, bail};
use clap::{Args, ValueEnum};
use quarry_core::bsp::LeakOptions;
use quarry_core::pipeline::{ConvertError, ConvertOptions, Input, MeshSource, Products, Stats};
use quarry_core::read::{self, Format, ReadOptions};
use quarry_core::reconstruct::{Length, MaxEdge, ReconstructError};
use quarry_core::solid::{Level, OverlapHandler, SideChoice, SolidError};
use quarry_core::{DVec3, Survey};

/// Options of the 2.5D triangulation (`points2tss`, `convert`).
#[derive(Args, Clone, Debug)]
pub struct MeshArgs {
    /// Longest border edge kept by the 2.5D triangulation: `@x` = x times the median
    /// edge, a length in file units, or `none` to keep the whole convex hull.
    #[arg(long, value_name = "X|@X|none", default_value_t = MaxEdge::default())]
    pub max_edge: MaxEdge,
}

impl MeshArgs {
    /// Into the pipeline's options.
    pub fn apply(&self, opts: &mut ConvertOptions) {
        opts.max_edge = self.max_edge;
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
    /// Resolve offset overlap (prisms reaching through other faces in narrow places):
    /// deform, dynamicoffset, merge, or any (the least change). Without it nothing is
    /// written when there is overlap.
    #[arg(long, value_name = "HOW")]
    pub overlap: Option<OverlapHandler>,
    /// Find channels with the exterior medial balls before extruding: the largest
    /// offset that needs no overlap handling.
    #[arg(long)]
    pub precalc: bool,
    /// Do not let prisms beside sharp folds take their converged neighbours' depth.
    #[arg(long)]
    pub no_propagation: bool,
    /// Write the level without flooding it from the player start to look for leaks.
    #[arg(long)]
    pub no_leak_search: bool,
    /// Cell of the leak search away from holes in the surface (map units).
    #[arg(long, value_name = "U", default_value_t = LeakOptions::DEFAULT_CELL, value_parser = positive)]
    pub leak_cell: f64,
    /// Smallest cell of the leak search, near holes (map units): gaps under about
    /// twice it are not found.
    #[arg(long, value_name = "U", default_value_t = LeakOptions::DEFAULT_FINE, value_parser = positive)]
    pub leak_fine: f64,
}

/// A finite length over zero.
fn positive(s: &str) -> std::result::Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("`{s}` is not a length over 0")),
    }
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
        opts.overlap = self.overlap;
        opts.precalc = self.precalc;
        opts.propagate = !self.no_propagation;
        opts.leak.search = !self.no_leak_search;
        opts.leak.cell = self.leak_cell;
        opts.leak.fine = self.leak_fine.min(self.leak_cell);
    }

    /// The thesis's line before the run (4.4): `Overlap will be handled by: any`.
    pub fn announce(&self, status: &Status) {
        if let Some(h) = self.overlap {
            status.line(format_args!("Overlap will be handled by: {h}"));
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

/// The error of a failed conversion of `names`, in the command line's words: where to
/// go next when a conversion that keeps faces got none; offset overlap as the thesis
/// reports it (`Found 6 overlap faces. (Minimum separation: 0.0155)...`).
pub fn explain(e: ConvertError, tool: &str, names: &str) -> anyhow::Error {
    match e {
        ConvertError::Reconstruct(ReconstructError::NoFaces) if tool == "tss2map" => {
            anyhow::anyhow!(
                "{names} has no faces: {tool} needs a surface; make one with `quarry points2tss` first"
            )
        }
        ConvertError::Solid(e @ SolidError::Overlap { .. }) => anyhow::Error::new(e),
        e => anyhow::Error::new(e).context(format!("cannot convert {names}")),
    }
}

/// What overlap handling and `--precalc` did, in the thesis's words (4.4).
pub fn report_overlap(status: &Status, stats: &Stats, asked: Option<OverlapHandler>) {
    if let Some(p) = &stats.precalc {
        match p.largest_offset() {
            Some(d) => status.line(format_args!(
                "Precalc: {} exterior balls; the narrowest channel is {d:.4} across: offsets below it need no overlap handling",
                p.balls
            )),
            None => status.line(format_args!(
                "Precalc: {} exterior balls; no channel narrower than twice the offset",
                p.balls
            )),
        }
        if let Some(s) = p.sharp {
            status.line(format_args!(
                "Precalc: the narrowest sharp feature is {:.4} across ({} faces where prisms may reach through)",
                s.diameter, p.overlap_faces
            ));
        }
    }
    let o = &stats.overlap;
    let Some(h) = o.handler else { return };
    status
        .warn(format_args!("Found {} overlap faces. (Minimum separation: {:.4})", o.faces, o.min_separation));
    if asked == Some(OverlapHandler::Any) {
        let each: Vec<String> = o
            .evaluated
            .iter()
            .map(|(h, c)| match c {
                Some(c) => format!("{h} changes {c:.4}"),
                None => format!("{h} cannot"),
            })
            .collect();
        status.line(format_args!("Evaluating possible changes... choosing {h} ({})", each.join(", ")));
    }
    status.line(format_args!("Applying {h} to overlap faces..."));
    for _ in 0..o.rounds {
        status.line("Starting over...");
    }
}

/// The thesis's closing warning when overlap handling changed the level.
pub fn report_altered(status: &Status, stats: &Stats, out: &str) {
    match stats.overlap.handler {
        Some(OverlapHandler::DynamicOffset) => status.warn(format_args!(
            "{out} has altered geometry ({} brushes are shallower; the surface is as surveyed)",
            stats.overlap.shortened
        )),
        Some(_) => status.warn(format_args!("{out} has altered geometry")),
        None => {}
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

/// The leak search's verdict (thesis 2.7): one line when the level is sealed; when it
/// leaks, the `.lin` beside the map (`out`) and an error, so the level is never
/// reported complete.
///
/// # Errors
/// The level leaks, or its `.lin` cannot be written.
pub fn report_leak(status: &Status, products: &Products, out: &Output) -> Result<()> {
    let stats = &products.stats;
    let Some(leak) = &products.leak else {
        match stats.leak_cells {
            Some([cells, flooded]) => status.line(format_args!(
                "Leak search: {flooded} of {cells} cells flooded from the player start; no leak"
            )),
            None if products.level.brushes.is_empty() => {}
            None => status.line("Leak search: not made"),
        }
        return Ok(());
    };
    let at = |p: [f64; 3]| format!("({:.1} {:.1} {:.1})", p[0], p[1], p[2]);
    let (first, last) = (leak.path[0], leak.path[leak.path.len() - 1]);
    let lin = match out.path() {
        Some(p) => {
            let lin = p.with_extension("lin");
            std::fs::write(&lin, leak.lin())
                .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", lin.display()))?;
            format!("the path is in {} (load it in Radiant as the pointfile)", lin.display())
        }
        None => "give --output LEVEL.map to get the path as LEVEL.lin beside it".into(),
    };
    let origin = DVec3::from_array(stats.origin);
    let holes = match leak.openings.first() {
        Some(o) => {
            let c = (DVec3::from_array(o.centre) + origin).to_array();
            let faces: Vec<String> = o.faces.iter().map(u32::to_string).collect();
            format!(
                "; the surface has {} hole{}, the largest {} edges round {} in the survey's units (faces {}): close them in the survey",
                leak.opening_count,
                if leak.opening_count == 1 { "" } else { "s" },
                o.edges,
                at(c),
                faces.join(", ")
            )
        }
        None => String::new(),
    };
    bail!(
        "{} leaks: the flood from the player start {} reached the outside of the level at {} in {} steps (map units); {lin}{holes}; or give --no-leak-search to write it unchecked",
        out.name(),
        at(last),
        at(first),
        leak.path.len() - 1
    )
}
