//! One plain struct per subcommand (lyon's CLI), each with a `run`.

pub mod aasinfo;
pub mod convert;
pub mod demo;
pub mod geometryinfo;
pub mod maphints;
pub mod points;
pub mod points2tss;
pub mod regions;
pub mod skeleton;
pub mod tss2map;
pub mod tss2rmat;
pub mod tss2tets;

use crate::files::{Output, read_input};
use crate::status::Status;
use anyhow::{Context, Result, anyhow, bail};
use clap::{Args, ValueEnum};
use quarry_core::bsp::LeakOptions;
use quarry_core::cloud::CombineOptions;
use quarry_core::mesh::RepairReport;
use quarry_core::pipeline::{
    self, Change, ClosedStats, ConvertError, ConvertOptions, Fix, HoleFilling, Input, InputStats, MeshSource,
    Products, Stats,
};
use quarry_core::read::{self, Classes, Columns, Format, ReadOptions};
use quarry_core::reconstruct::regions::Regions;
use quarry_core::reconstruct::{
    ClosedReport, Length, MaxEdge, Method, MethodChoice, ReconstructError, Tolerance,
};
use quarry_core::register::{Frame, Kind, Model, Pair, Registration};
use quarry_core::solid::{Level, OverlapHandler, SideChoice, SolidError};
use quarry_core::write::MapFormat;
use quarry_core::write::profile::Engine as QuakeEngine;
use quarry_core::write::torque::{Compression, TorqueProfile};
use quarry_core::{DVec3, Stage, Survey};
use std::path::Path;

/// Options of the reconstruction (`points2tss`, `convert`).
#[derive(Args, Clone, Debug)]
pub struct MeshArgs {
    /// How points become a surface: `terrain` (2.5D Delaunay: open pits, terrain),
    /// `closed` (3D Delaunay and the crust: underground workings, caves), or `auto`
    /// (closed when the points are layered in plan view; says what it chose).
    #[arg(long, value_name = "terrain|closed|auto", default_value_t = Method::Auto)]
    pub method: Method,
    /// Longest border edge kept by the 2.5D triangulation: `@x` = x times the median
    /// edge, a length in file units, or `none` to keep the whole convex hull.
    #[arg(long, value_name = "|@X|none", default_value_t = MaxEdge::default())]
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
        opts.method = self.method;
        opts.regions = self.regions;
    }
}

/// Which holes repair fills (`--holes`).
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum HolesChoice {
    /// The holes of a closed surface (extruded, or made by the closed reconstruction).
    #[default]
    Auto,
    /// Also the holes of an open surface (never its outer rim).
    All,
    /// None: the leak search reports them.
    Off,
}

/// Mesh repair after the surface is made (thesis 2.5, 2.6.2).
#[derive(Args, Clone, Debug, Default)]
pub struct RepairArgs {
    /// Fill holes (Liepa's method): `auto` fills those of closed surfaces (`--extrude`,
    /// or `--method closed`), `all` those of open ones too (never the outer rim), `off`.
    #[arg(long, value_enum, value_name = "auto|all|off", default_value_t = HolesChoice::Auto)]
    pub holes: HolesChoice,
    /// Where holes are filled, keep the triangles that fail the umbrella test (types 2
    /// and 3: fins, pinched sheets) instead of removing them and filling their holes.
    #[arg(long)]
    pub no_umbrella: bool,
    /// Even out resolution (thesis 2.6.2): split faces more than one standard deviation
    /// above the mean area into four by their contact triangle, round after round.
    #[arg(long)]
    pub interpolate: bool,
}

impl RepairArgs {
    /// Into the pipeline's options.
    pub fn apply(&self, opts: &mut ConvertOptions) {
        opts.holes = match self.holes {
            HolesChoice::Auto => HoleFilling::Auto,
            HolesChoice::All => HoleFilling::All,
            HolesChoice::Off => HoleFilling::Off,
        };
        opts.umbrella = !self.no_umbrella;
        opts.interpolate = self.interpolate;
    }
}

/// What repair changed, a line a step at `-v` (always when it filled, removed or added).
pub fn report_repair(status: &Status, report: &RepairReport) {
    let level = if report.umbrella.removed + report.holes.triangles > 0 || report.interpolate.is_some() {
        0
    } else {
        1
    };
    for line in report.lines() {
        status.verbose(level, line);
    }
}

/// Target engine of `tss2map`.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Engine {
    /// A Quake III `.map` for the current q3map2 (the same as `q3map2`).
    #[value(name = "quake3")]
    Quake3,
    /// A Quake III `.map` for id's q3map (32,768 brushes, 131,072 planes at most).
    #[value(name = "q3map")]
    Q3map,
    /// A Quake III `.map` for GtkRadiant 1.5's q3map2 (65,536 brushes, 1,048,576 planes).
    #[value(name = "q3map2-gtk")]
    Q3map2Gtk,
    /// A Quake III `.map` for q3map2 2.5.17n (netradiant-custom): no fixed limit.
    #[value(name = "q3map2")]
    Q3map2,
    /// A Torque package: `.mis` and `.map` pieces for map2dif, in a `.zip`.
    #[value(name = "torque")]
    Torque,
}

impl Engine {
    /// The Quake III compiler profile (Torque: the default one, for the map beside it).
    pub fn profile(self) -> QuakeEngine {
        match self {
            Engine::Q3map => QuakeEngine::Q3map,
            Engine::Q3map2Gtk => QuakeEngine::Q3map2Gtk,
            Engine::Quake3 | Engine::Q3map2 | Engine::Torque => QuakeEngine::Q3map2,
        }
    }
}

/// When the bots get their own floor (`--bot-clip`).
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum BotClipChoice {
    /// Levels of more than 128 surface brushes (pits, terrains, underground workings).
    #[default]
    Auto,
    /// Every level.
    On,
    /// Never: bspc reads the surface's brushes (minutes on big sloped levels).
    Off,
}

impl From<BotClipChoice> for quarry_core::solid::BotClip {
    fn from(c: BotClipChoice) -> Self {
        match c {
            BotClipChoice::Auto => quarry_core::solid::BotClip::Auto,
            BotClipChoice::On => quarry_core::solid::BotClip::On,
            BotClipChoice::Off => quarry_core::solid::BotClip::Off,
        }
    }
}

/// How the `.map`'s brush sides are written (`--format`).
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum FormatChoice {
    /// Quake III (q3map2, NetRadiant, GtkRadiant).
    #[default]
    #[value(name = "quake3")]
    Quake3,
    /// Valve 220 (TrenchBroom, ericw-tools): texture axes on every side.
    #[value(name = "valve220")]
    Valve220,
}

impl From<FormatChoice> for MapFormat {
    fn from(f: FormatChoice) -> MapFormat {
        match f {
            FormatChoice::Quake3 => MapFormat::Quake3,
            FormatChoice::Valve220 => MapFormat::Valve220,
        }
    }
}

/// Which map2dif the Torque pieces are written for.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TorqueProfileChoice {
    /// Torque Game Engine 1.5: coordinates with four decimals.
    #[default]
    Float,
    /// Early Torque (thesis 4.6): whole-number coordinates within +-4096 a piece.
    Integer,
}

/// Options of the Torque package (`tss2map --engine torque`, `convert --torque`).
#[derive(Args, Clone, Debug)]
pub struct TorqueArgs {
    /// Which map2dif the Torque pieces are written for.
    #[arg(long, value_enum, value_name = "P", default_value_t = TorqueProfileChoice::Float)]
    pub torque_profile: TorqueProfileChoice,
    /// Deflate the Torque pieces in the zip (about a sixth of the size, several times the time).
    #[arg(long)]
    pub torque_deflate: bool,
}

impl TorqueArgs {
    /// Into the pipeline's options.
    pub fn apply(&self, opts: &mut ConvertOptions) {
        opts.torque_profile = match self.torque_profile {
            TorqueProfileChoice::Float => TorqueProfile::Float,
            TorqueProfileChoice::Integer => TorqueProfile::Integer,
        };
        opts.torque_compression =
            if self.torque_deflate { Compression::Deflate } else { Compression::Stored };
    }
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
    /// How far the surface may move to need fewer brushes (coplanar triangles merged,
    /// the surface simplified): `auto` (2% of the median edge), `none` (a brush per
    /// triangle), a length in file units or `@x` times the median edge.
    #[arg(long, value_name = "auto|none|X|@X", default_value_t = Tolerance::Auto)]
    pub tolerance: Tolerance,
    /// Put the brushes below the surface (open pits and terrain; adds the bounding hull).
    #[arg(long, conflicts_with = "extrude")]
    pub intrude: bool,
    /// Put the brushes outside the surface (closed underground workings).
    #[arg(long)]
    pub extrude: bool,
    /// Map units per file unit. Default: 32 (a player 1.75 file units tall), more for a
    /// small model (its longest side spans at least 8 player heights, 448 map units),
    /// less so the level fits the world; refused when fitting makes a player taller
    /// than 28 file units (give the scale to write it anyway).
    #[arg(long, value_name = "S")]
    pub scale: Option<f64>,
    /// How the `.map`'s sides are written: quake3, or valve220 (TrenchBroom, ericw-tools).
    #[arg(long, value_enum, value_name = "F", default_value_t = FormatChoice::Quake3)]
    pub format: FormatChoice,
    /// The bots' own floor: auto (levels of over 128 surface brushes), on (every level)
    /// or off. With it the surface's brushes go in a func_pendulum that never moves
    /// (solid to players, unread by bspc) and worldspawn gets a stepped floor of axial
    /// common/botclip boxes (a 64-unit grid, whole 18-unit steps under the ground; seen
    /// from inside, a floor for each level of drifts over a cell and the rock between
    /// them filled), which bspc -bsp2aas reads instead of the prisms (seconds instead of
    /// minutes, and no warnings, on pits, terrains and underground workings).
    #[arg(long, value_enum, value_name = "WHEN", default_value_t = BotClipChoice::Auto)]
    pub bot_clip: BotClipChoice,
    /// Texture of the surveyed surface (Quake III shader name without `textures/`).
    #[arg(long, value_name = "T")]
    pub texture: Option<String>,
    /// Resolve offset overlap (prisms reaching more than 0.1 map units through other
    /// faces in narrow places): any (the least change, then thinning what is left),
    /// deform, dynamicoffset, merge, or none (write nothing when there is overlap, as
    /// the thesis does).
    #[arg(long, value_name = "HOW", default_value = "any", value_parser = parse_overlap)]
    pub overlap: OverlapChoice,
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

/// `--overlap`: a handler, or none.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OverlapChoice(pub Option<OverlapHandler>);

fn parse_overlap(s: &str) -> Result<OverlapChoice, String> {
    quarry_core::solid::overlap::parse_choice(s).map(OverlapChoice)
}

impl SolidArgs {
    /// Into the pipeline's options.
    pub fn apply(&self, opts: &mut ConvertOptions) {
        opts.offset = self.offset;
        opts.tolerance = self.tolerance;
        opts.side = if self.intrude {
            SideChoice::Intrude
        } else if self.extrude {
            SideChoice::Extrude
        } else {
            SideChoice::Auto
        };
        opts.scale = self.scale;
        opts.format = self.format.into();
        opts.bot_clip = self.bot_clip.into();
        if let Some(t) = &self.texture {
            opts.map.texture.clone_from(t);
        }
        opts.overlap = self.overlap.0;
        opts.precalc = self.precalc;
        opts.propagate = !self.no_propagation;
        opts.leak.search = !self.no_leak_search;
        opts.leak.cell = self.leak_cell;
        opts.leak.fine = self.leak_fine.min(self.leak_cell);
    }

    /// The thesis's line before the run (4.4): `Overlap will be handled by: any`.
    pub fn announce(&self, status: &Status) {
        match self.overlap.0 {
            Some(h) => status.line(format_args!("Overlap will be handled by: {h}")),
            None => status.line("Overlap will not be handled (--overlap none): any refuses the level"),
        }
    }
}

/// The comment written in `.points` and `.tss` files: the file point the pipeline
/// shifts to zero (the files themselves hold absolute coordinates).
pub fn origin_comment(origin: DVec3) -> String {
    format!("quarry origin {} {} {}", origin.x, origin.y, origin.z)
}

/// The thesis's "contains" line for what a reader found: DXF counts its entities
/// (`0 points, 0 segments, 489 faces, 0 curves`), text point files their points and
/// faces (`1626 points, 0 faces`), the other formats their points (and faces).
pub fn contents(st: &InputStats) -> String {
    let c = &st.counts;
    let what = match st.format.as_str() {
        "dxf" => {
            format!("{} points, {} segments, {} faces, {} curves", c.points, c.segments, c.faces, c.curves)
        }
        "points" => format!("{} points, {} faces", st.vertices, st.triangles),
        "las" if c.left_out > 0 => format!("{} points, {} of them kept", c.points, st.vertices),
        "las" => format!("{} points", c.points),
        "str" => format!("{} points in {} strings", st.vertices, c.polylines + c.points),
        "dtm+str" => format!(
            "{} faces on the {} points of {}",
            c.faces,
            st.vertices,
            st.files.get(1).map_or("its string file", String::as_str)
        ),
        _ if st.triangles == 0 => format!("{} points", st.vertices),
        _ => format!("{} points, {} faces", st.vertices, st.triangles),
    };
    let thinned = if c.left_out > 0 && st.format != "las" {
        format!(" ({} left out)", c.left_out)
    } else {
        String::new()
    };
    format!("{} contains {what}{thinned}", st.name)
}

/// The status line of an input's registration, if it has one.
pub fn registration_line(st: &InputStats) -> Option<String> {
    Some(match st.registration? {
        Kind::Frame => format!("{} placed into the global frame by its 4-point frame", st.name),
        kind => format!(
            "{} registered by {} reference pairs ({}): residuals rms {:.4}, largest {:.4}",
            st.name,
            st.pairs,
            if kind == Kind::Affine { "affine" } else { "rotation, scale, translation" },
            st.residual_rms,
            st.residual_max
        ),
    })
}

/// Which LAS points are kept.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ClassChoice {
    /// Every point.
    All,
    /// Ground points only (ASPRS class 2).
    Ground,
}

/// Transform reference pairs give.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModelChoice {
    /// Affine with 4+ non-coplanar pairs, else rotation + scale + translation.
    Auto,
    /// Rotation, uniform scale and translation (3+ pairs).
    Similarity,
    /// Full affine (4+ non-coplanar pairs).
    Affine,
}

fn positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("'{s}': expected a length greater than 0")),
    }
}

fn non_negative(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("'{s}': expected a length of 0 or more")),
    }
}

/// How survey files are read and placed into one frame (every tool that reads them).
#[derive(Args, Clone, Debug)]
pub struct ReadArgs {
    /// Text points: the columns that hold x, y and z (1-based), e.g. `2,3,4` for
    /// `id x y z` or `3,2,4` for Surpac's `string y x z`.
    #[arg(long, value_name = "X,Y,Z")]
    pub columns: Option<Columns>,
    /// LAS/LAZ points to keep.
    #[arg(long, value_enum, default_value_t = ClassChoice::All)]
    pub classes: ClassChoice,
    /// Keep every N-th point of a point cloud (LAS, text points, PLY points).
    #[arg(long, value_name = "N", default_value_t = ReadOptions::DEFAULT_THIN,
          value_parser = clap::value_parser!(u32).range(1..))]
    pub thin: u32,
    /// Read DXF curves (arcs, circles, ellipses, splines, bulges) as points no farther
    /// than D from the curve, in file units; without it curves are skipped.
    #[arg(long, value_name = "D", value_parser = positive)]
    pub chord: Option<f64>,
    /// Read every input as this format, whatever its name says: dxf, points, ply, obj,
    /// stl, las, str or dtm.
    #[arg(long, value_name = "FORMAT")]
    pub input_format: Option<Format>,
    /// Place INPUT into the global frame by the thesis's 4-point frame: the local
    /// coordinates of the global origin and of the global X, Y and Z unit-segment ends,
    /// 12 numbers (repeatable, one per input).
    #[arg(long, value_name = "INPUT=OX,OY,OZ,XX,XY,XZ,YX,YY,YZ,ZX,ZY,ZZ")]
    pub frame: Vec<String>,
    /// Place INPUT by reference pairs: FILE holds lines `local-x local-y local-z
    /// global-x global-y global-z` (3 or more; repeatable, one per input).
    #[arg(long, value_name = "INPUT=FILE")]
    pub pairs: Vec<String>,
    /// The transform reference pairs give.
    #[arg(long, value_enum, default_value_t = ModelChoice::Auto)]
    pub pairs_model: ModelChoice,
    /// Points of the combined inputs closer than D on every axis are one point.
    #[arg(long, value_name = "D", default_value_t = CombineOptions::DEFAULT_MERGE_DISTANCE, value_parser = non_negative)]
    pub merge_distance: f64,
    /// Refuse inputs estimated to need more memory than this (bytes; K, M, G suffixes).
    #[arg(long, value_name = "BYTES", value_parser = bytes)]
    pub memory_limit: Option<u64>,
}

fn bytes(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let (num, mul) = match t.char_indices().last() {
        Some((i, 'K' | 'k')) => (&t[..i], 1u64 << 10),
        Some((i, 'M' | 'm')) => (&t[..i], 1 << 20),
        Some((i, 'G' | 'g')) => (&t[..i], 1 << 30),
        _ => (t, 1),
    };
    num.trim()
        .parse::<u64>()
        .ok()
        .and_then(|n| n.checked_mul(mul))
        .ok_or_else(|| format!("'{s}': expected a number of bytes, e.g. 4G or 512M"))
}

impl ReadArgs {
    /// Into the pipeline's options.
    pub fn apply(&self, opts: &mut ConvertOptions) {
        opts.read.columns = self.columns;
        opts.read.classes = match self.classes {
            ClassChoice::All => Classes::All,
            ClassChoice::Ground => Classes::Ground,
        };
        opts.read.thin = self.thin;
        opts.read.chord = self.chord;
        opts.read.format = self.input_format;
        opts.merge_distance = self.merge_distance;
        opts.memory_limit = self.memory_limit;
    }

    /// The registration `--frame` / `--pairs` give the input named `name` (as given).
    fn registration(&self, name: &str) -> Result<Option<Registration>> {
        let model = match self.pairs_model {
            ModelChoice::Auto => Model::Auto,
            ModelChoice::Similarity => Model::Similarity,
            ModelChoice::Affine => Model::Affine,
        };
        let mut found = None;
        for f in &self.frame {
            let Some((input, nums)) = f.rsplit_once('=') else {
                bail!("--frame {f}: expected INPUT=12 numbers");
            };
            if input != name {
                continue;
            }
            let v: Vec<f64> = nums
                .split(',')
                .map(|x| x.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|_| anyhow!("--frame {f}: expected 12 numbers separated by commas"))?;
            let [ox, oy, oz, xx, xy, xz, yx, yy, yz, zx, zy, zz] = v[..] else {
                bail!("--frame {f}: expected 12 numbers (origin, X end, Y end, Z end), found {}", v.len());
            };
            found = Some(Registration::Frame(Frame {
                origin: [ox, oy, oz],
                x: [xx, xy, xz],
                y: [yx, yy, yz],
                z: [zx, zy, zz],
            }));
        }
        for p in &self.pairs {
            let Some((input, file)) = p.rsplit_once('=') else {
                bail!("--pairs {p}: expected INPUT=FILE");
            };
            if input != name {
                continue;
            }
            if found.is_some() {
                bail!("{name} has both --frame and --pairs: give one");
            }
            let text = std::fs::read_to_string(file)
                .with_context(|| format!("cannot read the pairs file {file}"))?;
            let mut pairs = Vec::new();
            for (i, line) in text.lines().enumerate() {
                let line = line.trim();
                if line.is_empty() || line.starts_with('#') {
                    continue;
                }
                let v: Vec<f64> = line
                    .split(|c: char| c == ',' || c == ';' || c.is_whitespace())
                    .filter(|x| !x.is_empty())
                    .map(str::parse)
                    .collect::<Result<_, _>>()
                    .map_err(|_| {
                        anyhow!(
                            "{file}:{}: expected 6 numbers (local x y z, global x y z), found '{line}'",
                            i + 1
                        )
                    })?;
                let [lx, ly, lz, gx, gy, gz] = v[..] else {
                    bail!(
                        "{file}:{}: expected 6 numbers (local x y z, global x y z), found {}",
                        i + 1,
                        v.len()
                    );
                };
                pairs.push(Pair { local: [lx, ly, lz], global: [gx, gy, gz] });
            }
            found = Some(Registration::Pairs { pairs, model });
        }
        Ok(found)
    }

    /// Checks that every `--frame` and `--pairs` names one of `names`.
    fn check_names(&self, names: &[String]) -> Result<()> {
        for (flag, list) in [("--frame", &self.frame), ("--pairs", &self.pairs)] {
            for f in list {
                let input = f.rsplit_once('=').map_or(f.as_str(), |(i, _)| i);
                if !names.iter().any(|n| n == input) {
                    bail!("{flag} {f}: '{input}' is not one of the inputs ({})", names.join(", "));
                }
            }
        }
        Ok(())
    }
}

/// Read the files at `paths` (`None` or `-`: stdin) as inputs with their registrations;
/// a Surpac DTM whose string file is not among them gets it from beside the DTM.
///
/// # Errors
/// A file cannot be read, stdin is asked for twice, or a registration flag is wrong.
pub fn load(status: &Status, paths: &[Option<&Path>], args: &ReadArgs) -> Result<Vec<Input>> {
    if paths.iter().filter(|p| p.is_none_or(|p| p.as_os_str() == "-")).count() > 1 {
        bail!("stdin can be read once only: give the other data sets as files");
    }
    let mut inputs = Vec::with_capacity(paths.len());
    for p in paths {
        let mut input = read_input(*p)?;
        input.registration = args.registration(&input.name)?;
        inputs.push(input);
    }
    args.check_names(&inputs.iter().map(|i| i.name.clone()).collect::<Vec<_>>())?;
    // A DTM's string file, from beside it when it was not given.
    let mut extra = Vec::new();
    for (input, path) in inputs.iter().zip(paths) {
        let format = args.input_format.unwrap_or_else(|| read::detect(&input.name, &input.bytes));
        let (Format::Dtm, Some(path), Some(wanted)) = (format, path, read::surpac::companion(&input.bytes))
        else {
            continue;
        };
        let given = inputs.iter().chain(&extra).any(|i: &Input| {
            Path::new(&i.name).file_name().is_some_and(|n| n.to_string_lossy().eq_ignore_ascii_case(&wanted))
        });
        let beside = path.parent().map(|d| d.join(&wanted)).filter(|p| p.is_file());
        if let (false, Some(beside)) = (given, beside) {
            status.line(format_args!(
                "{} names its string file {wanted}: reading {} too",
                input.name,
                beside.display()
            ));
            extra.push(read_input(Some(&beside))?);
        }
    }
    inputs.extend(extra);
    Ok(inputs)
}

/// Read `inputs` as the pipeline does, saying for each what it contains.
///
/// # Errors
/// The first input that cannot be read or placed, or no survey data at all.
pub fn read_surveys(status: &mut Status, inputs: &[Input], opts: &ConvertOptions) -> Result<Vec<Survey>> {
    let (parts, ropts) = pipeline::plan(inputs, opts).map_err(|e| companion_hint(e, inputs))?;
    let mut surveys = Vec::with_capacity(parts.len());
    for part in parts {
        let names: Vec<&str> = part.inputs().iter().map(|&i| inputs[i].name.as_str()).collect();
        status.line(format_args!("Reading {}...", names.join(" and ")));
        let mut clock = status.clock(&[Stage::Read]);
        let read = pipeline::read_part(inputs, part, &ropts, &mut clock);
        status.done();
        let (survey, st) = read?;
        status.line(contents(&st));
        if let Some(line) = registration_line(&st) {
            status.line(line);
        }
        status.warnings(&survey.warnings);
        surveys.push(survey);
    }
    pipeline::check_read(inputs, &surveys, opts)?;
    Ok(surveys)
}

/// A DTM without its string file: say where it has to be.
pub fn companion_hint(e: ConvertError, inputs: &[Input]) -> anyhow::Error {
    match &e {
        ConvertError::Read(r) if r.message.contains("give both files together") => {
            let dir = Path::new(&r.file).parent().map(|d| d.display().to_string()).filter(|d| !d.is_empty());
            let hint = match dir {
                Some(d) => format!(" (put it in {d}, beside the DTM, or give it as another input)"),
                None => " (put it beside the DTM, or give it as another input)".to_string(),
            };
            let _ = inputs;
            anyhow!("{e}{hint}")
        }
        _ => anyhow::Error::new(e),
    }
}

/// Say where to go next: a conversion that keeps faces got none, or a setting to
/// change, worded as this command line's flag (the core names the setting).
pub fn explain(e: ConvertError, tool: &str, names: &str) -> anyhow::Error {
    match (&e, e.fix()) {
        (ConvertError::Reconstruct(ReconstructError::NoFaces), _) if tool == "tss2map" => {
            anyhow::anyhow!(
                "{names} has no faces: {tool} needs a surface; make one with `quarry points2tss` first"
            )
        }
        // Offset overlap as the thesis reports it (`Found 6 overlap faces. (Minimum separation: 0.0155)...`).
        (ConvertError::Solid(SolidError::Overlap { .. }), _) => anyhow::Error::new(e),
        (_, Some(fix)) => anyhow::anyhow!("{e}: {}", flag_fix(&fix)),
        _ => anyhow::Error::new(e),
    }
}

/// A failed conversion of `names` in the command line's words, naming the inputs
/// (offset overlap stands alone, as the thesis prints it: `ERROR - Found 6 overlap faces...`).
pub fn failed(e: ConvertError, tool: &str, names: &str, inputs: &[Input]) -> anyhow::Error {
    match e {
        e @ ConvertError::Solid(SolidError::Overlap { .. }) => explain(e, tool, names),
        e @ ConvertError::Read(_) => companion_hint(e, inputs).context(format!("cannot convert {names}")),
        e => explain(e, tool, names).context(format!("cannot convert {names}")),
    }
}

/// A core [`Fix`] in the command line's words: `raise --offset`, `use --scale 12.5 or less`.
pub fn flag_fix(fix: &Fix) -> String {
    let flag = format!("--{}", fix.setting.replace('_', "-"));
    match fix.change {
        Change::Raise => format!("raise {flag}"),
        Change::AtMost(x) => format!("use {flag} {} or less", (x * 1e4).floor() / 1e4),
        Change::Use(value) => format!("use {flag} {value}"),
        Change::Positive => format!("give {flag} a positive number"),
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
        match o.thinned {
            Some(floor) => status.line(format_args!(
                "Evaluating possible changes... none clears them all ({}): thinning the prisms left, down to {floor:.2} map units",
                each.join(", ")
            )),
            None => status.line(format_args!("Evaluating possible changes... choosing {h} ({})", each.join(", "))),
        }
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
    // Simplified, the prisms are made of the simplified faces.
    let faces = stats.simplified.as_ref().map_or(faces, |x| x.triangles_after);
    if let Some(x) = &stats.simplified {
        if x.max_triangles > 0 && x.bspc.is_none() {
            status.line(format_args!(
                "--tolerance auto: {} faces are more than q3map2's compile budget of {}; tolerance {:.4} \
                 (the median edge), simplified cheapest first until {} were left",
                x.triangles_before,
                x.max_triangles,
                2.0 * x.tolerance,
                x.max_triangles
            ));
        }
        if let Some(b) = &x.bspc {
            status.line(format_args!("--tolerance auto: {b}"));
        }
        status.line(format_args!(
            "Simplified {} faces to {} within {:.4} units (half of --tolerance; largest deviation measured {:.4})",
            x.triangles_before, x.triangles_after, x.tolerance, x.deviation
        ));
    }
    status.line(format_args!("Offset is {:.4}", stats.offset));
    let [x, y, z] = level.units.origin;
    status.line(format_args!("Scale is {} map units per unit, origin ({x}, {y}, {z})", stats.scale));
    status.line(format_args!(
        "{} {} ({} converged), {} hull brushes{}",
        stats.prisms,
        if stats.merge.is_some_and(|m| m.polygons > 0) { "surface brushes" } else { "prisms" },
        stats.converged,
        stats.brushes - stats.prisms - stats.reserve,
        if stats.reserve > 0 {
            format!(", {} hidden prisms of bspc's plane reserve in the hull's floor", stats.reserve)
        } else {
            String::new()
        }
    ));
    if stats.bot_floor > 0 {
        status.line(format_args!(
            "{} boxes of the bots' own floor (common/botclip in worldspawn; the surface's brushes are in a func_pendulum, which bspc does not read)",
            stats.bot_floor
        ));
    }
    match &stats.merge {
        Some(m) => {
            status.line(format_args!("{m}"));
            if m.before < faces {
                status.line(format_args!("{} of {faces} faces made no prism", faces - m.before));
            }
        }
        None if stats.prisms < faces => {
            status.line(format_args!("{} of {faces} faces made no prism", faces - stats.prisms))
        }
        None => {}
    }
}

/// Level name for the Torque package: the output's stem, else the input's, else `quarry`.
pub fn level_name(output: Option<String>, input: &str) -> String {
    output
        .or_else(|| std::path::Path::new(input).file_stem().map(|s| s.to_string_lossy().into_owned()))
        .filter(|s| !s.starts_with('<'))
        .unwrap_or_else(|| "quarry".into())
}

/// What the reconstruction chose and found: the method (always: auto says what it
/// chose), the closed surface's figures; `-vv` its inner counts, `-vvv` every place
/// it reported.
pub fn report_method(status: &Status, method: Option<&MethodChoice>, closed: Option<&ClosedStats>) {
    if let Some(m) = method {
        status.line(format_args!("Meshing with {m}"));
    }
    if let Some(c) = closed {
        let pieces = if c.surfaces == 1 { "piece" } else { "pieces" };
        status.line(format_args!(
            "Closed surface in {} {pieces}, genus {}, encloses {:.3} cubic units",
            c.surfaces, c.genus, c.volume
        ));
        status.verbose(
            2,
            format_args!(
                "{} tetrahedra, {} inside; {} islands dropped, {} pockets filled, {} vertices mended; {} samples off the surface, {} bridging triangles",
                c.tets, c.inside, c.islands, c.bubbles, c.mended, c.unused_samples, c.bridging_triangles
            ),
        );
    }
}

/// Every place the closed reconstruction reported (`-vvv`).
pub fn report_places(status: &Status, report: &ClosedReport) {
    for (what, places) in [("off the surface", &report.unused), ("bridged", &report.bridged)] {
        for p in places {
            let (a, b) = (p.bounds.min, p.bounds.max);
            status.verbose(
                3,
                format_args!(
                    "{what}: {} in ({:.3}, {:.3}, {:.3})-({:.3}, {:.3}, {:.3})",
                    p.count, a.x, a.y, a.z, b.x, b.y, b.z
                ),
            );
        }
    }
}

/// The time each stage took and the total, at verbosity `level`.
pub fn report_times(status: &Status, clock: &crate::status::Clock, level: u8) {
    for (stage, time) in clock.times() {
        status.verbose(level, format_args!("{:<12}{:>9.3} s", stage.name(), time.as_secs_f64()));
    }
    status.verbose(level, format_args!("{:<12}{:>9.3} s", "total", clock.total().as_secs_f64()));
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
