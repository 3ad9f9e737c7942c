//! The whole path in one call: input files -> Quake III map (+ Torque package).

use crate::analyse::{self, Measures};
use crate::bsp::LeakOptions;
use crate::cloud::{self, CombineOptions};
use crate::geom::{Aabb, DVec3};
use crate::mesh::{self, Fill, HoleOptions, Mesh, RepairOptions, RepairReport, SimplifyOptions};
use crate::progress::{Progress, Stage};
use crate::read::{self, Classes, Format, Part, ReadError, ReadOptions};
use crate::reconstruct::regions::{self, RegionStats, Regions};
use crate::reconstruct::{
    self, ClosedOptions, ClosedReport, MaxEdge, Method, MethodChoice, TerrainOptions, Tolerance,
};
use crate::register::{self, Kind, RegisterError, Registration};
use crate::solid::{
    self, Level, Offset, OverlapHandler, OverlapReport, Precalc, SideChoice, SolidError, SolidOptions,
};
use crate::spatial;
use crate::survey::{Survey, Warning};
use crate::write::profile::{self, BSPC_BRUSH_SIDES, Engine};
use crate::write::torque::{self, TorqueOptions};
use crate::write::{self, MapFormat, MapOptions, WriteError};
use serde::{Deserialize, Serialize};

mod leak;
pub use leak::{LeakReport, OpeningReport};

/// One input file.
#[derive(Clone, Debug)]
pub struct Input {
    /// File name, used for format detection, for pairing a Surpac DTM with its string
    /// file, and in messages.
    pub name: String,
    /// Its bytes.
    pub bytes: Vec<u8>,
    /// How this data set is placed into the global frame (`None`: it is already there).
    /// The page sends it as the file's `registration` field (serde, see
    /// [`Registration`]).
    pub registration: Option<Registration>,
}

impl Input {
    /// An input in the global frame already.
    pub fn new(name: impl Into<String>, bytes: Vec<u8>) -> Input {
        Input { name: name.into(), bytes, registration: None }
    }
}

/// How the surface is made.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MeshSource {
    /// Keep the input's faces when every input has faces, otherwise 2.5D Delaunay.
    #[default]
    Auto,
    /// Always re-mesh the points with 2.5D Delaunay.
    Delaunay,
    /// Keep the input's faces (error when there are none).
    Keep,
}

/// Which holes of the surface are filled (thesis 2.5.1, Liepa's method).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum HoleFilling {
    /// The holes of a closed surface (one extruded, `side` = extrude, or made by the
    /// closed reconstruction); an open surface keeps its holes (the leak search
    /// reports them).
    #[default]
    Auto,
    /// Also the holes of an open surface; its outer rim stays open.
    All,
    /// None.
    Off,
}

/// Everything [`convert`] can be told. Serialised into the web app's URL.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
#[non_exhaustive]
pub struct ConvertOptions {
    /// Brush depth: `@x` = x times the mean edge length, or an absolute value in file units.
    pub offset: Offset,
    /// Intrude (below an open pit) or extrude (around a closed underground surface).
    pub side: SideChoice,
    /// Keep input faces or re-mesh.
    pub mesh: MeshSource,
    /// How points are meshed: terrain (2.5D), closed (3D), or auto (decide from the points).
    pub method: Method,
    /// Longest border triangle edge the 2.5D triangulation keeps.
    pub max_edge: MaxEdge,
    /// Mesh big clouds in k-d regions (thesis 2.4): `off`, `auto` (clouds of at least
    /// [`Regions::AUTO_MIN_POINTS`] points; the closed method stays in one piece on
    /// `auto`) or the most points per region. The faces are the same either way; only
    /// the time differs.
    pub regions: Regions,
    /// How far the surface may move to need fewer brushes (coplanar triangles merged
    /// into one brush, edge-collapse simplification): `auto` (2% of the median edge),
    /// `none`, a length in file units or `@x` times the median edge.
    pub tolerance: Tolerance,
    /// Map units per file unit (metre); `None` picks one that fits the world.
    pub scale: Option<f64>,
    /// Also write the Torque package.
    pub torque: bool,
    /// Level name (file names inside the Torque package).
    pub name: String,
    /// Which map2dif the Torque pieces are written for: `float` (TGE 1.5, four
    /// decimals) or `integer` (early Torque, whole numbers within +-4096 a piece).
    pub torque_profile: torque::TorqueProfile,
    /// How the Torque pieces are stored in the zip: `stored` or `deflate`.
    pub torque_compression: torque::Compression,
    /// Textures.
    pub map: MapOptions,
    /// The Quake III compiler the `.map` is for: `q3map` (id's, 32,768 brushes),
    /// `q3map2-gtk` (GtkRadiant 1.5's, 65,536 brushes) or `q3map2` (2.5.17n, no fixed
    /// limit); a level past its limits is refused with the figure.
    pub engine: Engine,
    /// How the `.map`'s sides are written: `quake3` or `valve220` (TrenchBroom,
    /// ericw-tools).
    pub format: MapFormat,
    /// Whether the bots get their own floor (`solid::botclip`): `auto` (the default:
    /// levels of more than 128 surface brushes seen from above), `on` (every level seen
    /// from above) or `off`. With it the surface's brushes go in a `func_pendulum` that
    /// never moves (players collide with it, bspc does not read it) and worldspawn gets
    /// a stepped floor of axial `common/botclip` boxes, the surface's plan on a 64-unit
    /// grid in whole 18-unit steps under the ground, which bspc reads instead (kirra's pit
    /// shell: 3 s of CPU and no warning instead of 104 s and 50; the demo pit: 3 s
    /// instead of over 400; docs/benchmarks.md).
    pub bot_clip: solid::BotClip,
    /// How offset-overlap faces are resolved (`--overlap`, by default `any`);
    /// `None` (written `none`) refuses to build a level with any (thesis 4.4).
    #[serde(with = "crate::solid::overlap::serde_choice")]
    pub overlap: Option<OverlapHandler>,
    /// Convergence propagation at sharp features (on unless turned off).
    pub propagate: bool,
    /// Find channels with the exterior medial balls before extruding (`--precalc`).
    pub precalc: bool,
    /// The leak search (thesis 2.7): whether to make it and its cell sizes.
    pub leak: LeakOptions,
    /// How files are read (formats, LAS classes, thinning, curves, text columns).
    pub read: ReadOptions,
    /// Points of the combined inputs closer than this on every axis (file units) are one
    /// point ("Removed 21 repeated points").
    pub merge_distance: f64,
    /// Memory the conversion may use, in bytes (the page: what is left of the wasm 4 GiB);
    /// inputs estimated to need more are refused before they are read in full.
    pub memory_limit: Option<u64>,
    /// Which holes of the surface are filled: `auto` (a closed surface's), `all` (an open
    /// surface's too, never its outer rim) or `off`.
    pub holes: HoleFilling,
    /// Where holes are filled, first remove the triangles that break the umbrella test
    /// (types 2 and 3: fins, pinched sheets), so their holes are filled too.
    pub umbrella: bool,
    /// Even out resolution (thesis 2.6.2): split faces more than a standard deviation
    /// above the mean area into four, round after round.
    pub interpolate: bool,
}

impl ConvertOptions {
    /// Bytes a conversion needs per input point, end to end, for
    /// [`ConvertOptions::memory_limit`]: `quarry convert` of demo pits peaks at 2,606 bytes
    /// per point for 90,000 points, 2,550 for 490,000 and 2,545 for 1,000,000 (maximum
    /// RSS; about 1,360 of them are the .map text), see docs/benchmarks.md, "Large files".
    pub const BYTES_PER_POINT: u64 = 2600;
}

impl Default for ConvertOptions {
    fn default() -> Self {
        ConvertOptions {
            offset: Offset::default(),
            side: SideChoice::Auto,
            mesh: MeshSource::Auto,
            method: Method::Auto,
            max_edge: MaxEdge::default(),
            regions: Regions::default(),
            tolerance: Tolerance::Auto,
            scale: None,
            torque: true,
            name: "quarry".into(),
            torque_profile: torque::TorqueProfile::Float,
            torque_compression: torque::Compression::Stored,
            map: MapOptions::default(),
            engine: Engine::default(),
            format: MapFormat::default(),
            bot_clip: solid::BotClip::default(),
            overlap: solid::OverlapOptions::DEFAULT_HANDLER,
            propagate: true,
            precalc: false,
            leak: LeakOptions::default(),
            read: ReadOptions::default(),
            merge_distance: CombineOptions::DEFAULT_MERGE_DISTANCE,
            memory_limit: None,
            holes: HoleFilling::Auto,
            umbrella: true,
            interpolate: false,
        }
    }
}

impl ConvertOptions {
    /// The mesh repair these options ask for, for a surface that is closed (to be
    /// extruded, or made closed) or open.
    pub fn repair_options(&self, closed: bool) -> RepairOptions {
        self.repair_options_for(if closed { Shape::Closed } else { Shape::Open })
    }

    /// The repair steps for a surface of this `shape`: `auto` fills every hole of a
    /// closed reconstruction, and the holes (never the outer rim: `mesh::is_rim`) of a
    /// surface of its own faces that is extruded.
    pub fn repair_options_for(&self, shape: Shape) -> RepairOptions {
        let fill = match (self.holes, shape) {
            (HoleFilling::Off, _) | (HoleFilling::Auto, Shape::Open) => Fill::Off,
            (_, Shape::Closed) => Fill::Every,
            (HoleFilling::All | HoleFilling::Auto, Shape::Extruded) | (HoleFilling::All, Shape::Open) => {
                Fill::Openings
            }
        };
        RepairOptions {
            holes: HoleOptions { fill, ..HoleOptions::default() },
            umbrella: self.umbrella,
            interpolate: self.interpolate,
        }
    }
}

/// What kind of surface is repaired, for [`ConvertOptions::repair_options_for`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    /// A closed reconstruction (or a surface measured as closed): every loop is a hole.
    Closed,
    /// A surface of its own faces, extruded: its holes are holes, its outer rim stays.
    Extruded,
    /// An open surface, intruded (pits, terrain).
    Open,
}

/// Figures of a run, shown by the CLI and the web app.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Stats {
    /// Points and vertices read from all inputs.
    pub points_read: usize,
    /// Faces read from all inputs.
    pub faces_read: usize,
    /// Repeated points removed.
    pub duplicates_removed: usize,
    /// Points in the combined cloud.
    pub points: usize,
    /// Triangles of the thin-surface solid (after the simplification, when it ran).
    pub faces: usize,
    /// What the simplification to [`ConvertOptions::tolerance`] did (`None`: the
    /// tolerance was `none`, or the surface had no length to take 2% of).
    pub simplified: Option<SimplifyStats>,
    /// k-d regions the surface was meshed in (0: in one piece).
    pub regions: usize,
    /// Brushes written (prisms + hull + `reserve`).
    pub brushes: usize,
    /// Brushes of the surface (prisms, and polygons of coplanar triangles merged).
    pub prisms: usize,
    /// Hidden prisms of bspc's plane reserve (`solid::reserve`) among `brushes`, inside
    /// the hull's floor (0: the level needs none).
    pub reserve: usize,
    /// Axial `common/botclip` boxes of the bots' own floor (`bot_clip`), written in
    /// worldspawn besides `brushes` (0: no floor).
    pub bot_floor: usize,
    /// What merging coplanar triangles into polygon brushes did (`tolerance`; `None`:
    /// no tolerance), lengths in file units.
    pub merge: Option<solid::MergeReport>,
    /// Prisms whose containing plane was dropped (border planes converge first).
    pub converged: usize,
    /// Extent of the surface in file units.
    pub dimensions: [f64; 3],
    /// Surface area in file units squared.
    pub area: f64,
    /// Brush depth used, in file units.
    pub offset: f64,
    /// Map units per file unit.
    pub scale: f64,
    /// File point at the map origin.
    pub origin: [f64; 3],
    /// Whether the surface was intruded (true) or extruded.
    pub intruded: bool,
    /// Pieces of the Torque package.
    pub torque_pieces: usize,
    /// Brushes in the Torque pieces (wide prisms are cut into several).
    pub torque_brushes: usize,
    /// Prisms left out of the Torque package: map2dif would not build them as written.
    pub torque_skipped: usize,
    /// How the points were meshed (`None`: the input's faces were kept).
    pub method: Option<MethodChoice>,
    /// Figures of the closed reconstruction, when it ran.
    pub closed: Option<ClosedStats>,
    /// Offset overlap found and what handling did (lengths in file units).
    pub overlap: OverlapReport,
    /// The exterior medial balls, with `precalc` (file units).
    pub precalc: Option<Precalc>,
    /// The leak search flooded from the player start to the outside of the playable
    /// space (`Products::leak` has the path).
    pub leaked: bool,
    /// Holes in the surface (border loops other than an open surface's outer rim).
    pub openings: usize,
    /// Cells of the leak search's octree, and how many empty ones the flood reached
    /// (`None`: no search was made; a warning says why).
    pub leak_cells: Option<[usize; 2]>,
    /// Each input as read (a Surpac DTM with its string file counts once).
    pub inputs: Vec<InputStats>,
    /// What mesh repair found and changed.
    pub repair: RepairReport,
    /// The measures of the survey surface as repaired, before simplification (what
    /// `quarry geometryinfo` reports: area, closure, the volume of a closed surface;
    /// file units, the box's corners in the survey's frame).
    pub geometry: Measures,
}

/// What the surface's simplification did ([`mesh::simplify`]; file units).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct SimplifyStats {
    /// Triangles before.
    pub triangles_before: usize,
    /// Triangles after.
    pub triangles_after: usize,
    /// The tolerance used.
    pub tolerance: f64,
    /// The largest deviation measured afterwards, both ways ([`spatial::deviation`]:
    /// the survey surface's vertices and centroids to the simplified surface, its
    /// vertices, edge midpoints and centroids back to the survey surface).
    pub deviation: f64,
    /// Border vertices moved along a straight enough border.
    pub border_collapses: usize,
    /// The compile budget `auto` simplified a large survey to (the most triangles kept,
    /// [`AUTO_MAX_TRIANGLES`]); 0 when the tolerance alone decided.
    pub max_triangles: usize,
    /// How `auto` raised the tolerance for bspc's [`BSPC_BRUSH_SIDES`] (`None`: it
    /// did not need to, or the tolerance was stated).
    pub bspc: Option<BspcFit>,
}

/// How `auto` raised its tolerance so the level's brush sides fit bspc's
/// [`BSPC_BRUSH_SIDES`] ([`profile::bspc_sides`]: the bots' navigation crashes past it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct BspcFit {
    /// The whole tolerance `auto` chose first (simplification's and merging's halves).
    pub from: f64,
    /// The whole tolerance used in the end.
    pub to: f64,
    /// Brush sides at `from`.
    pub sides_before: usize,
    /// Brush sides at `to` (more than [`BSPC_BRUSH_SIDES`] when
    /// [`BSPC_FIT_TRIES`] doublings were not enough; the warning then stays).
    pub sides_after: usize,
    /// Simplifications made again.
    pub tries: usize,
    /// The most triangles the last simplification kept (cheapest collapses first, as
    /// many as the sides predicted; within `to / 2`, whichever came first).
    pub max_triangles: usize,
}

impl std::fmt::Display for BspcFit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} brush sides are more than the {} bspc (the bots' navigation) takes; ",
            profile::thousands(self.sides_before),
            profile::thousands(BSPC_BRUSH_SIDES)
        )?;
        if self.to > self.from {
            write!(f, "tolerance raised from {:.4} to {:.4} for them", self.from, self.to)?;
        } else {
            write!(f, "tolerance {:.4} kept", self.from)?;
        }
        write!(
            f,
            ", simplified again cheapest first to at most {} faces ({} tr{}): {} brush sides",
            self.max_triangles,
            self.tries,
            if self.tries == 1 { "y" } else { "ies" },
            profile::thousands(self.sides_after)
        )
    }
}

/// The share of bspc's brush sides `auto` aims at when it simplifies again (the
/// prediction from triangles to sides is rough).
const BSPC_FIT_MARGIN: f64 = 0.9;

/// The most times `auto` simplifies again for bspc's brush sides: each costs a
/// simplification and a build of the surface brushes (CPU: pdal_4_6_crop 3 tries,
/// 1.8 s -> 4.2 s; the demo mine 1, 6.7 s; the Surpac pit mka_pd_stg4 2, 3.3 s:
/// docs/benchmarks.md), and the tolerance at most doubles each time.
pub const BSPC_FIT_TRIES: usize = 4;

/// A survey surface of more triangles than this is too much for q3map2 at `auto`'s 2%
/// of the median edge (its BSP stage is quadratic in the brushes: `CullSides` tests
/// every pair, and the loader's planes grow with the bevels of every brush; the
/// 78,690-point scan's 155,339 faces did not finish in 40 minutes). `auto` then
/// simplifies it, cheapest collapses first, until this many triangles are left or the
/// tolerance reaches [`AUTO_MAX_FACTOR`] times the median edge: merged, about 10,000
/// brushes, the number near which the thesis (4.6) saw the engine's 2,048 drawn
/// entities a frame run out.
pub const AUTO_MAX_TRIANGLES: usize = 15_000;

/// The largest tolerance (times the survey surface's median edge) `auto` goes to for
/// the compile budget.
pub const AUTO_MAX_FACTOR: f64 = 1.0;

/// What one input gave.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct InputStats {
    /// File name (a DTM's, for a DTM with its string file).
    pub name: String,
    /// The files read for it (the DTM and its string file).
    pub files: Vec<String>,
    /// Format read.
    pub format: String,
    /// What the reader found.
    pub counts: crate::survey::SurveyCounts,
    /// Vertices and points kept.
    pub vertices: usize,
    /// Triangles kept.
    pub triangles: usize,
    /// `frame`, `similarity` or `affine` when it was registered.
    pub registration: Option<Kind>,
    /// Reference pairs of its registration (0 for a frame).
    pub pairs: usize,
    /// Root mean square of the registration's pair residuals (global units).
    pub residual_rms: f64,
    /// Largest pair residual.
    pub residual_max: f64,
    /// Points of this input in no face of the surface.
    pub unused: usize,
}

/// Figures of the closed reconstruction (see [`ClosedReport`]).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ClosedStats {
    /// Finite Delaunay tetrahedra.
    pub tets: usize,
    /// Tetrahedra inside the surface.
    pub inside: usize,
    /// Closed surfaces (connected pieces).
    pub surfaces: usize,
    /// Their total genus (handles: loops through the workings).
    pub genus: usize,
    /// Enclosed volume, file units cubed.
    pub volume: f64,
    /// Samples left off the surface (thin sampling or noise).
    pub unused_samples: usize,
    /// Large triangles spanning thinly sampled gaps.
    pub bridging_triangles: usize,
    /// Small detached pieces dropped.
    pub islands: usize,
    /// Small enclosed pockets filled.
    pub bubbles: usize,
    /// Vertices whose umbrella was mended into a disk.
    pub mended: usize,
}

impl ClosedStats {
    /// The figures of a report and the surface's volume.
    pub fn from_report(r: &ClosedReport, volume: f64) -> ClosedStats {
        ClosedStats {
            tets: r.tets,
            inside: r.inside,
            surfaces: r.surfaces,
            genus: r.genus,
            volume,
            unused_samples: r.unused_samples(),
            bridging_triangles: r.bridging_triangles(),
            islands: r.islands,
            bubbles: r.bubbles,
            mended: r.mended.0,
        }
    }
}

/// What [`surface`] made.
#[derive(Clone, Debug)]
pub struct Surfaced {
    /// The combined cloud.
    pub cloud: cloud::Cloud,
    /// The oriented surface (closed surfaces: normals out).
    pub mesh: Mesh,
    /// How the points were meshed (`None`: the input's faces were kept).
    pub method: Option<MethodChoice>,
    /// The closed reconstruction's report, when it ran.
    pub closed: Option<ClosedReport>,
    /// Figures of the k-d regions the terrain was meshed in (all zero: one piece).
    pub regions: RegionStats,
    /// What repair found and changed.
    pub repair: RepairReport,
}

/// What [`convert`] makes.
#[derive(Clone, Debug)]
pub struct Products {
    /// The Quake III .map text.
    pub map: Vec<u8>,
    /// The Torque package (.mis + .map pieces) as a .zip, when asked for.
    pub torque_zip: Option<Vec<u8>>,
    /// The oriented surface, in file units relative to `stats.origin`: simplified to
    /// the tolerance (`stats.simplified`) and as altered by the overlap handler when it
    /// changed the surface (`stats.overlap`). The surface the brushes were made of.
    pub surface: Mesh,
    /// The combined point cloud, relative to `stats.origin`.
    pub points: Vec<DVec3>,
    /// The survey surface as repaired, before simplification (what `stats.geometry`
    /// measures), when it is closed: what the skeleton and regions are computed on
    /// ([`analyse::skeleton`]; the simplified surface's large flat faces would need
    /// many more tetrahedra). `None` for an open surface.
    pub closed_surface: Option<Mesh>,
    /// The overlap faces found before convergence propagation and handling (each
    /// triangle's corners, relative to `stats.origin`, on the surface as it was
    /// extruded); empty when there was no offset overlap.
    pub overlap_faces: Vec<[DVec3; 3]>,
    /// The level that was written.
    pub level: Level,
    /// Its leak, when the flood from the player start reached the outside of the
    /// playable space: such a level must not be reported as fine.
    pub leak: Option<LeakReport>,
    /// Figures.
    pub stats: Stats,
    /// Recoverable problems of every stage.
    pub warnings: Vec<Warning>,
}

/// Why a conversion stopped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConvertError {
    /// No input files.
    #[error("no input: give at least one survey file (DXF, points, PLY, OBJ, STL)")]
    NoInput,
    /// A file could not be read.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// An input's registration determines no transform.
    #[error("{input}: registration: {error}")]
    Register {
        /// The input.
        input: String,
        /// Why.
        error: RegisterError,
    },
    /// The inputs hold no survey data at all.
    #[error("{0}")]
    Empty(String),
    /// The conversion would need more memory than it may use.
    #[error("{0}")]
    TooBig(String),
    /// The surface could not be built.
    #[error(transparent)]
    Reconstruct(#[from] reconstruct::ReconstructError),
    /// The brushes could not be built.
    #[error(transparent)]
    Solid(#[from] SolidError),
    /// The output could not be written.
    #[error(transparent)]
    Write(#[from] WriteError),
    /// The progress sink asked to stop.
    #[error("cancelled")]
    Cancelled,
}

/// What to change so a failed conversion may succeed: a setting of [`ConvertOptions`]
/// by its serde name (the page's URL key: `offset`, `scale`, `mesh`, ...) and which way.
/// The core names the setting; each interface words the fix in its own terms (a flag
/// on the CLI, a field on the page).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fix {
    /// The [`ConvertOptions`] field, as serialised.
    pub setting: &'static str,
    /// Which way to change it.
    pub change: Change,
}

/// How a [`Fix`] changes its setting.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Change {
    /// A larger value.
    Raise,
    /// This value or less.
    AtMost(f64),
    /// This value instead, as the setting is written (e.g. `delaunay`).
    Use(&'static str),
    /// A positive number.
    Positive,
}

impl ConvertError {
    /// The setting to change, when a setting (not the input) is what failed.
    pub fn fix(&self) -> Option<Fix> {
        let (setting, change) = match self {
            ConvertError::Solid(SolidError::TooThin { .. }) => ("offset", Change::Raise),
            ConvertError::Solid(SolidError::TooLarge { fit, .. }) => ("scale", Change::AtMost(*fit)),
            ConvertError::Solid(SolidError::BadScale(_)) => ("scale", Change::Positive),
            ConvertError::Solid(SolidError::Unplayable { fit, .. }) => ("scale", Change::AtMost(*fit)),
            ConvertError::Write(WriteError::OverLimit { larger, .. }) => {
                ("engine", Change::Use(larger.name()))
            }
            ConvertError::Reconstruct(reconstruct::ReconstructError::NoFaces) => {
                ("mesh", Change::Use("delaunay"))
            }
            ConvertError::Reconstruct(reconstruct::ReconstructError::Flat { .. }) => {
                ("method", Change::Use("terrain"))
            }
            _ => return None,
        };
        Some(Fix { setting, change })
    }
}

fn check(progress: &mut dyn Progress) -> Result<(), ConvertError> {
    if progress.keep_going() { Ok(()) } else { Err(ConvertError::Cancelled) }
}

/// Reports a sub-range of the read stage: one input's 0..1 as `base .. base + span`.
struct Scaled<'a> {
    inner: &'a mut dyn Progress,
    base: f64,
    span: f64,
}

impl Progress for Scaled<'_> {
    fn report(&mut self, stage: Stage, fraction: f64) {
        self.inner.report(stage, self.base + self.span * fraction.clamp(0.0, 1.0));
    }

    fn keep_going(&mut self) -> bool {
        self.inner.keep_going()
    }
}

/// Read every input with the default options.
///
/// # Errors
/// The first file that cannot be read.
pub fn read_all(inputs: &[Input], progress: &mut dyn Progress) -> Result<Vec<Survey>, ConvertError> {
    read_inputs(inputs, &ConvertOptions::default(), progress).map(|r| r.0)
}

/// How many points the memory limit leaves room for.
fn point_budget(inputs: &[Input], opts: &ConvertOptions) -> Option<u64> {
    let limit = opts.memory_limit?;
    let held: u64 = inputs.iter().map(|i| i.bytes.len() as u64).sum();
    Some(limit.saturating_sub(held) / ConvertOptions::BYTES_PER_POINT)
}

fn gb(bytes: u64) -> String {
    format!("{:.1} GB", bytes as f64 / 1e9)
}

/// How a set of inputs will be read: the [`Part`]s (a Surpac DTM with its string file
/// is one) and the read options with the memory budget applied.
///
/// # Errors
/// No inputs, or a DTM whose string file is not among them.
pub fn plan(inputs: &[Input], opts: &ConvertOptions) -> Result<(Vec<Part>, ReadOptions), ConvertError> {
    if inputs.is_empty() {
        return Err(ConvertError::NoInput);
    }
    let files: Vec<(&str, &[u8])> = inputs.iter().map(|i| (i.name.as_str(), i.bytes.as_slice())).collect();
    let mut ropts = opts.read.clone();
    if let (Some(b), Some(limit)) = (point_budget(inputs, opts), opts.memory_limit) {
        ropts.max_points = Some(ropts.max_points.map_or(b, |m| m.min(b)));
        // Point clouds whose headers give their size are refused before a point is read
        // (all classes: the header does not say how many points are ground).
        let every = u64::from(ropts.thin.max(1));
        let (names, points) = inputs
            .iter()
            .filter(|_| ropts.classes == Classes::All)
            .filter(|i| ropts.format.unwrap_or_else(|| read::detect(&i.name, &i.bytes)) == Format::Las)
            .filter_map(|i| Some((i.name.as_str(), read::las::header_points(&i.bytes)? / every)))
            .fold((Vec::new(), 0u64), |(mut n, p), (name, k)| {
                n.push(name);
                (n, p.saturating_add(k))
            });
        if points > b {
            return Err(too_big(&names, points, limit));
        }
    }
    Ok((read::plan(&files, &ropts)?, ropts))
}

/// More points than the memory limit leaves room for, with the figures.
fn too_big(names: &[&str], points: u64, limit: u64) -> ConvertError {
    ConvertError::TooBig(format!(
        "{}: {points} points need about {} to convert, more than the {} this conversion may use \
         (the `memory_limit` setting): thin the clouds (the `thin` setting), keep ground points \
         only (the `classes` setting) or convert them in parts",
        names.join(", "),
        gb(points.saturating_mul(ConvertOptions::BYTES_PER_POINT)),
        gb(limit)
    ))
}

/// Reads one part of [`plan`] and places it into the global frame by its registration
/// (the DTM's, else its string file's).
///
/// # Errors
/// The file cannot be read, or its registration determines no transform.
pub fn read_part(
    inputs: &[Input],
    part: Part,
    ropts: &ReadOptions,
    progress: &mut dyn Progress,
) -> Result<(Survey, InputStats), ConvertError> {
    let files: Vec<(&str, &[u8])> = inputs.iter().map(|i| (i.name.as_str(), i.bytes.as_slice())).collect();
    let members = part.inputs();
    let mut survey = read::read_part(&files, part, ropts, progress)?;
    let first = &inputs[members[0]];
    let format = match part {
        Part::Pair { .. } => "dtm+str".to_string(),
        Part::One(i) => {
            ropts.format.unwrap_or_else(|| read::detect(&inputs[i].name, &inputs[i].bytes)).name().into()
        }
    };
    let mut st = InputStats {
        name: first.name.clone(),
        files: members.iter().map(|&i| inputs[i].name.clone()).collect(),
        format,
        counts: survey.counts.clone(),
        ..InputStats::default()
    };
    if let Some(reg) = members.iter().find_map(|&i| inputs[i].registration.as_ref()) {
        let fit = register::fit(reg)
            .map_err(|error| ConvertError::Register { input: first.name.clone(), error })?;
        register::apply(&mut survey, &fit.transform);
        st.registration = Some(fit.kind);
        st.pairs = fit.residuals.len();
        st.residual_rms = fit.rms();
        st.residual_max = fit.max();
    }
    st.vertices = survey.vertices.len();
    st.triangles = survey.triangles.len();
    Ok((survey, st))
}

/// After every part is read: refuse more points than the memory limit leaves room for,
/// or no survey data at all.
///
/// # Errors
/// [`ConvertError::TooBig`], [`ConvertError::Empty`].
pub fn check_read(inputs: &[Input], surveys: &[Survey], opts: &ConvertOptions) -> Result<(), ConvertError> {
    let points: u64 = surveys.iter().map(|s| s.vertices.len() as u64).sum();
    let names: Vec<&str> = inputs.iter().map(|i| i.name.as_str()).collect();
    if let (Some(b), Some(limit)) = (point_budget(inputs, opts), opts.memory_limit)
        && points > b
    {
        return Err(too_big(&names, points, limit));
    }
    if points == 0 {
        let why: Vec<String> = surveys
            .iter()
            .flat_map(|s| s.warnings.iter())
            .filter(|w| w.message.contains("no survey data") || w.message.contains("holds no"))
            .map(ToString::to_string)
            .collect();
        return Err(ConvertError::Empty(format!(
            "{}: no points, lines or faces to make a surface of{}",
            names.join(", "),
            if why.is_empty() { String::new() } else { format!(" ({})", why.join("; ")) }
        )));
    }
    Ok(())
}

/// Read every input (a Surpac DTM together with the string file its header names) and
/// place each into the global frame by its registration: [`plan`], [`read_part`] for
/// each part, [`check_read`]. Returns the surveys and what each gave.
///
/// # Errors
/// The first file that cannot be read, a registration that determines no transform,
/// or more points than [`ConvertOptions::memory_limit`] leaves room for.
pub fn read_inputs(
    inputs: &[Input],
    opts: &ConvertOptions,
    progress: &mut dyn Progress,
) -> Result<(Vec<Survey>, Vec<InputStats>), ConvertError> {
    let (parts, ropts) = plan(inputs, opts)?;
    let total: f64 = inputs.iter().map(|i| i.bytes.len() as f64).sum::<f64>().max(1.0);
    let mut done = 0.0;
    let mut surveys = Vec::with_capacity(parts.len());
    let mut stats = Vec::with_capacity(parts.len());
    for part in parts {
        check(progress)?;
        let size: f64 = part.inputs().iter().map(|&i| inputs[i].bytes.len() as f64).sum();
        progress.report(Stage::Read, done / total);
        let mut scaled = Scaled { inner: &mut *progress, base: done / total, span: size / total };
        let (survey, st) = read_part(inputs, part, &ropts, &mut scaled)?;
        done += size;
        stats.push(st);
        surveys.push(survey);
    }
    progress.report(Stage::Read, 1.0);
    check_read(inputs, &surveys, opts)?;
    Ok((surveys, stats))
}

/// Surveys -> oriented thin-surface solid: combine, mesh (or keep faces), repair (clean,
/// orient; fill holes, umbrella test and interpolation as the options say). Points
/// are meshed by [`ConvertOptions::method`]: terrain (2.5D Delaunay), closed (3D
/// Delaunay and the crust), or auto, which decides from the points ([`MethodChoice`]
/// says what it chose and why). Inputs that do not overlap in plan view, and inputs
/// whose points the 2.5D re-mesh leaves out, are reported by name.
///
/// # Errors
/// When there are too few points, points that enclose no volume for the closed
/// method, or no faces where faces were asked for.
pub fn surface(
    surveys: &[Survey],
    opts: &ConvertOptions,
    progress: &mut dyn Progress,
    warnings: &mut Vec<Warning>,
) -> Result<Surfaced, ConvertError> {
    progress.report(Stage::Cloud, 0.0);
    let all_have_faces = !surveys.is_empty() && surveys.iter().all(|s| !s.triangles.is_empty());
    let keep = match opts.mesh {
        MeshSource::Auto => all_have_faces,
        MeshSource::Delaunay => false,
        MeshSource::Keep => true,
    };
    if surveys.len() > 1 {
        warnings.extend(cloud::plan_overlaps(surveys));
    }
    let copts = CombineOptions { merge_distance: opts.merge_distance };
    let cloud = cloud::combine(surveys, &copts);
    progress.report(Stage::Cloud, 1.0);
    check(progress)?;

    progress.report(Stage::Reconstruct, 0.0);
    let (mut method, mut closed) = (None, None);
    let mut region_stats = RegionStats::default();
    let raw = if keep {
        if cloud.triangles.is_empty() {
            return Err(reconstruct::ReconstructError::NoFaces.into());
        }
        Mesh::new(cloud.points.clone(), cloud.triangles.clone())
    } else {
        let choice = MethodChoice::new(opts.method, &cloud.points);
        method = Some(choice);
        if choice.method == Method::Closed {
            let copts = ClosedOptions::default();
            // `auto` keeps the closed reconstruction in one piece: the Delaunay balls
            // of a tunnel network span its voids, so every leaf widens to the whole
            // cloud (docs/benchmarks.md); an explicit size still splits.
            let split =
                if opts.regions == Regions::Auto { None } else { opts.regions.resolve(cloud.points.len()) };
            let (m, report, w) = match split {
                Some(r) => {
                    let (m, report, w, stats) = regions::closed_in_regions(&cloud.points, &copts, &r)?;
                    region_stats = stats;
                    (m, report, w)
                }
                None => reconstruct::closed(&cloud.points, &copts)?,
            };
            warnings.extend(w);
            closed = Some(report);
            m
        } else {
            let terrain_opts = TerrainOptions { max_edge: opts.max_edge, ..TerrainOptions::default() };
            let (m, w) = match opts.regions.resolve(cloud.points.len()) {
                Some(r) => {
                    let (m, stats, w) = regions::terrain_in_regions(&cloud.points, &terrain_opts, &r)?;
                    region_stats = stats;
                    (m, w)
                }
                None => reconstruct::terrain(&cloud.points, &terrain_opts)?,
            };
            warnings.extend(w);
            m
        }
    };
    progress.report(Stage::Reconstruct, 1.0);
    check(progress)?;

    progress.report(Stage::Repair, 0.0);
    let shape = match (opts.side, closed.is_some()) {
        (SideChoice::Intrude, _) => Shape::Open,
        (_, true) => Shape::Closed,
        (SideChoice::Extrude, false) => Shape::Extruded,
        (SideChoice::Auto, false) => Shape::Open,
    };
    let (oriented, repair, w) = mesh::repair(raw, &opts.repair_options_for(shape));
    warnings.extend(w);
    if !keep && closed.is_none() {
        warnings.extend(cloud::left_out(surveys, &cloud, &oriented.triangles));
    }
    progress.report(Stage::Repair, 1.0);
    Ok(Surfaced { cloud, mesh: oriented, method, closed, regions: region_stats, repair })
}

/// Simplify the oriented surface to `tolerance` ([`mesh::simplify`]; `auto` and `@x`
/// from its median edge) and measure the largest deviation afterwards, both ways.
/// Returns the surface unchanged and `None` when the tolerance resolves to none.
pub fn simplify_surface(
    surface: Mesh,
    tolerance: Tolerance,
    max_triangles: usize,
    progress: &mut dyn Progress,
) -> (Mesh, Option<SimplifyStats>) {
    progress.report(Stage::Simplify, 0.0);
    let Some(tol) = tolerance.resolve(surface.median_edge_length()) else {
        progress.report(Stage::Simplify, 1.0);
        return (surface, None);
    };
    let mut simplify_opts = SimplifyOptions::new(tol);
    simplify_opts.max_triangles = max_triangles;
    let (simple, report) = mesh::simplify(&surface, &simplify_opts);
    let measured = spatial::deviation(&surface, &simple);
    progress.report(Stage::Simplify, 1.0);
    let stats = SimplifyStats {
        triangles_before: report.triangles_before,
        triangles_after: report.triangles_after,
        tolerance: tol,
        deviation: measured.max(),
        border_collapses: report.border_collapses,
        max_triangles,
        bspc: None,
    };
    (simple, Some(stats))
}

/// The measures of `surface` (relative to `origin`), its box's corners in the survey's
/// frame.
pub fn survey_measures(surface: &Mesh, origin: DVec3) -> Measures {
    let mut m = analyse::measure(surface);
    let shift = |p: [f64; 3]| (DVec3::from_array(p) + origin).to_array();
    m.min = shift(m.min);
    m.max = shift(m.max);
    m
}

/// `tolerance` resolved on the survey surface (median edge `median_edge`, `faces`
/// triangles) and shared by the two reductions, half each: (simplification's,
/// merging's, the most triangles the simplification keeps, 0 for no limit). `auto` on
/// a survey of more than [`AUTO_MAX_TRIANGLES`] faces goes up to
/// [`AUTO_MAX_FACTOR`] times the median edge for the compile budget.
pub fn split_tolerance(
    tolerance: Tolerance,
    median_edge: f64,
    faces: usize,
) -> (Tolerance, Tolerance, usize) {
    let (tolerance, max_triangles) = if tolerance == Tolerance::Auto && faces > AUTO_MAX_TRIANGLES {
        (Tolerance::Length(reconstruct::Length::Absolute(AUTO_MAX_FACTOR * median_edge)), AUTO_MAX_TRIANGLES)
    } else {
        (tolerance, 0)
    };
    match tolerance.resolve(median_edge) {
        Some(t) => {
            let half = Tolerance::Length(reconstruct::Length::Absolute(t / 2.0));
            (half, half, max_triangles)
        }
        None => (Tolerance::None, Tolerance::None, 0),
    }
}

/// A simplified surface, its simplification and the level built of it.
type Reduced = (Mesh, Option<SimplifyStats>, solid::Built);

/// At `tolerance` `auto` with the bots' floor, simplify again, doubling the whole tolerance it chose (`reduced`, a
/// simplification of `survey` built with `solid_opts`) until the level's brush sides
/// ([`profile::bspc_sides`]) are at most `limit` (bspc's [`BSPC_BRUSH_SIDES`]), at
/// most [`BSPC_FIT_TRIES`] times, simplifying `survey` again (cheapest collapses first,
/// down to the triangles the sides predict or to the tolerance) and building it with
/// `build`; the simplification's stats
/// say so ([`SimplifyStats::bspc`]). A stated tolerance, a level without the floor or
/// within the limit, or no tolerance: the level is returned as it is.
fn fit_bspc(
    tolerance: Tolerance,
    survey: &Mesh,
    reduced: Reduced,
    solid_opts: &mut SolidOptions,
    limit: usize,
    build: &dyn Fn(&Mesh, &SolidOptions) -> Result<solid::Built, ConvertError>,
    progress: &mut dyn Progress,
) -> Result<Reduced, ConvertError> {
    let (mut surface, mut simplified, mut built) = reduced;
    let Some(first) = &simplified else { return Ok((surface, simplified, built)) };
    if tolerance != Tolerance::Auto || built.level.bot_clip.is_empty() {
        return Ok((surface, simplified, built));
    }
    let from = 2.0 * first.tolerance;
    let sides_before = profile::bspc_sides(&built.level);
    let mut fit = BspcFit { from, to: from, sides_before, sides_after: sides_before, ..BspcFit::default() };
    while fit.sides_after > limit && fit.tries < BSPC_FIT_TRIES {
        progress.report(Stage::Solid, (fit.tries + 1) as f64 / (BSPC_FIT_TRIES + 1) as f64);
        fit.tries += 1;
        // The tolerance doubles when it, not the triangle budget, stopped the last
        // simplification.
        if simplified.as_ref().is_some_and(|s| s.max_triangles == 0 || s.triangles_after > s.max_triangles) {
            fit.to *= 2.0;
        }
        let half = Tolerance::Length(reconstruct::Length::Absolute(fit.to / 2.0));
        // Cheapest collapses first down to the triangles the sides predict (sides go
        // with the brushes, the brushes with the triangles; the bots' boxes, six sides
        // each, stay about as many whatever the triangles), within twice the tolerance.
        let triangles = simplified.as_ref().map_or(survey.triangles.len(), |s| s.triangles_after);
        let fixed = (6 * built.level.bot_clip.len()).min(limit / 2);
        let room = (BSPC_FIT_MARGIN * limit as f64 - fixed as f64).max(0.0);
        let budget = (triangles as f64 * room / fit.sides_after.saturating_sub(fixed).max(1) as f64) as usize;
        fit.max_triangles = budget.max(1);
        let (s, st) = simplify_surface(survey.clone(), half, fit.max_triangles, &mut crate::NoProgress);
        check(progress)?;
        solid_opts.tolerance = half;
        built = build(&s, solid_opts)?;
        fit.sides_after = profile::bspc_sides(&built.level);
        (surface, simplified) = (s, st);
    }
    if fit.tries > 0
        && let Some(st) = &mut simplified
    {
        st.bspc = Some(fit);
    }
    Ok((surface, simplified, built))
}

/// The whole path.
///
/// # Errors
/// [`ConvertError`] naming the stage and the place that failed.
///
/// # Examples
/// ```
/// use quarry_core::pipeline::{convert, ConvertOptions, Input};
/// let demo = quarry_core::demo::pit(&quarry_core::demo::PitOptions { grid: 24, ..Default::default() });
/// let input = Input::new("demo.xyz", demo);
/// let out = convert(&[input], &ConvertOptions::default(), &mut quarry_core::NoProgress).unwrap();
/// // The benched pit's flat benches need fewer brushes than triangles (`tolerance`).
/// let simplified = out.stats.simplified.as_ref().unwrap();
/// assert!(out.stats.prisms <= simplified.triangles_after && simplified.triangles_after < out.stats.faces);
/// ```
pub fn convert(
    inputs: &[Input],
    opts: &ConvertOptions,
    progress: &mut dyn Progress,
) -> Result<Products, ConvertError> {
    let (surveys, mut input_stats) = read_inputs(inputs, opts, progress)?;
    let mut warnings: Vec<Warning> = surveys.iter().flat_map(|s| s.warnings.iter().cloned()).collect();
    let points_read = surveys.iter().map(|s| s.vertices.len()).sum();
    let faces_read = surveys.iter().map(|s| s.counts.faces).sum();
    let Surfaced { cloud, mesh: surface, method, closed, regions: region_stats, repair } =
        surface(&surveys, opts, progress, &mut warnings)?;
    for (st, unused) in input_stats.iter_mut().zip(cloud::unused(&cloud, &surface.triangles, surveys.len())) {
        st.unused = unused;
    }
    check(progress)?;

    // A relative offset is the survey surface's mean edge, before simplification
    // lengthens the edges: the brush depth does not depend on the tolerance.
    let offset = Offset::Absolute(opts.offset.resolve(surface.mean_edge_length()));
    let geometry = survey_measures(&surface, cloud.origin);
    let closed_surface = geometry.closed.then(|| surface.clone());
    // The two reductions share the tolerance, half each, so the visible surface stays
    // within the whole of it: simplification keeps every survey point within half of
    // it of the simplified triangles, and merging keeps their corners within the other
    // half of their polygon's plane (a triangle lies within what its corners do).
    // `auto` may simplify the survey surface again (`fit_bspc`).
    let survey_surface = (opts.tolerance == Tolerance::Auto).then(|| surface.clone());
    let (simplify_tolerance, merge_tolerance, max_triangles) =
        split_tolerance(opts.tolerance, surface.median_edge_length(), surface.triangles.len());
    let (mut surface, mut simplified) =
        simplify_surface(surface, simplify_tolerance, max_triangles, progress);
    check(progress)?;

    progress.report(Stage::Solid, 0.0);
    let mut solid_opts = SolidOptions {
        offset,
        side: opts.side,
        scale: opts.scale,
        tolerance: merge_tolerance,
        bot_clip: opts.bot_clip,
        ..SolidOptions::default()
    };
    solid_opts.overlap.handler = opts.overlap;
    solid_opts.overlap.propagate = opts.propagate;
    solid_opts.overlap.precalc = opts.precalc;
    let build = |surface: &Mesh, solid_opts: &SolidOptions| {
        solid::build_level(surface, cloud.origin, solid_opts).map_err(|e| match e {
            // Named as the user wrote it.
            SolidError::TooThin { depth, min, .. } => {
                ConvertError::from(SolidError::TooThin { offset: opts.offset, depth, min })
            }
            e => ConvertError::from(e),
        })
    };
    let mut built = build(&surface, &solid_opts)?;
    // `auto` with the bots' floor: raise the tolerance until bspc takes the level.
    if let Some(survey) = &survey_surface {
        let reduced = (surface, simplified, built);
        (surface, simplified, built) =
            fit_bspc(opts.tolerance, survey, reduced, &mut solid_opts, BSPC_BRUSH_SIDES, &build, progress)?;
    }
    let surface = built.altered_surface.take().unwrap_or(surface);
    warnings.extend(built.warnings.iter().cloned());
    let (_, w) = profile::check(&built.level, opts.engine)?;
    warnings.extend(w);
    progress.report(Stage::Solid, 1.0);
    check(progress)?;

    progress.report(Stage::Bsp, 0.0);
    let to_surface =
        |p: DVec3| p / built.level.units.scale + DVec3::from_array(built.level.units.origin) - cloud.origin;
    let (leak, leak_cells) = leak::search_leak(&built, &opts.leak, &to_surface, &mut warnings);
    progress.report(Stage::Bsp, 1.0);
    check(progress)?;

    progress.report(Stage::Write, 0.0);
    let map = write::quake3::write_map_as(&built.level, &opts.map, opts.format);
    progress.report(Stage::Write, 1.0);
    let (torque_zip, torque_pieces, torque_brushes, torque_skipped) = if opts.torque {
        progress.report(Stage::Torque, 0.0);
        let t = TorqueOptions {
            name: opts.name.clone(),
            profile: opts.torque_profile,
            compression: opts.torque_compression,
            ..TorqueOptions::default()
        };
        let pkg = torque::write_package(&built.level, &t)?;
        progress.report(Stage::Torque, 1.0);
        if let Some(&(first, flaw)) = pkg.skipped.first() {
            warnings.push(Warning::new(
                "torque",
                format!(
                    "{} of {} prisms left out of the Torque package (the first is brush {first}: {}); \
                     map2dif would not build them as written",
                    pkg.skipped.len(),
                    built.prisms,
                    flaw.describe()
                ),
            ));
        }
        let brushes = pkg.pieces.iter().map(|p| p.brushes).sum();
        (Some(pkg.zip), pkg.pieces.len(), brushes, pkg.skipped.len())
    } else {
        (None, 0, 0, 0)
    };

    let bounds = Aabb::from_points(&surface.vertices);
    let stats = Stats {
        points_read,
        faces_read,
        duplicates_removed: cloud.duplicates_removed,
        points: cloud.points.len(),
        // The survey surface's faces (the thesis's TSS); `simplified` says how many
        // the brushes were made of.
        faces: simplified.as_ref().map_or(surface.triangles.len(), |s| s.triangles_before),
        simplified,
        regions: region_stats.leaves,
        brushes: built.level.brushes.len(),
        prisms: built.prisms,
        reserve: built
            .level
            .brushes
            .iter()
            .filter(|b| b.source == crate::solid::BrushSource::Reserve)
            .count(),
        bot_floor: built.level.bot_clip.len(),
        merge: built.merge,
        converged: built.converged,
        dimensions: bounds.size().to_array(),
        area: surface.area(),
        offset: built.offset,
        scale: built.level.units.scale,
        origin: cloud.origin.to_array(),
        intruded: built.intruded,
        torque_pieces,
        torque_brushes,
        torque_skipped,
        method,
        closed: closed.as_ref().map(|r| ClosedStats::from_report(r, surface.signed_volume())),
        overlap: built.overlap,
        precalc: built.precalc,
        leaked: leak.is_some(),
        openings: built.limits.openings.len(),
        leak_cells,
        inputs: input_stats,
        repair,
        geometry,
    };
    Ok(Products {
        map,
        torque_zip,
        surface,
        points: cloud.points,
        closed_surface,
        overlap_faces: std::mem::take(&mut built.overlap_faces),
        level: built.level,
        leak,
        stats,
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::NoProgress;
    use crate::demo::{self, PitOptions};

    fn demo_input() -> Input {
        Input::new("demo.xyz", demo::pit(&PitOptions { grid: 12, ..Default::default() }))
    }

    fn fails(opts: &ConvertOptions) -> ConvertError {
        match convert(&[demo_input()], opts, &mut NoProgress) {
            Ok(_) => panic!("converted with {opts:?}"),
            Err(e) => e,
        }
    }

    /// Settings errors name the setting in the core's words (no CLI flags) and say
    /// which way to change it; following the fix converts.
    #[test]
    fn setting_errors_name_the_setting_and_the_fix_works() {
        let thin = ConvertOptions { offset: Offset::Absolute(1e-5), ..ConvertOptions::default() };
        let e = fails(&thin);
        let text = e.to_string();
        assert!(
            text.starts_with(
                "the offset 0.00001 gives a brush depth of 0.00032 map units, under the minimum of 0.25"
            ),
            "{text}"
        );
        assert!(!text.contains("--"), "CLI words in the core: {text}");
        assert_eq!(e.fix(), Some(Fix { setting: "offset", change: Change::Raise }));
        let raised = ConvertOptions { offset: Offset::Absolute(1.0), ..thin };
        assert!(convert(&[demo_input()], &raised, &mut NoProgress).is_ok());

        let huge = ConvertOptions { scale: Some(1e6), ..ConvertOptions::default() };
        let e = fails(&huge);
        assert!(!e.to_string().contains("--"), "{e}");
        let Some(Fix { setting: "scale", change: Change::AtMost(fit) }) = e.fix() else {
            panic!("no scale fix: {:?}", e.fix());
        };
        assert!(fit > 1.0 && fit < 1e6, "{fit}");
        let fitted = ConvertOptions { scale: Some(fit * 0.999), ..huge };
        assert!(convert(&[demo_input()], &fitted, &mut NoProgress).is_ok());

        let e = fails(&ConvertOptions { scale: Some(-2.0), ..ConvertOptions::default() });
        assert_eq!(e.to_string(), "the scale must be a positive number, not -2");
        assert_eq!(e.fix(), Some(Fix { setting: "scale", change: Change::Positive }));

        let keep = ConvertOptions { mesh: MeshSource::Keep, ..ConvertOptions::default() };
        let e = fails(&keep);
        assert!(!e.to_string().contains("--"), "{e}");
        assert_eq!(e.fix(), Some(Fix { setting: "mesh", change: Change::Use("delaunay") }));
        let mesh: MeshSource = serde::Deserialize::deserialize(serde::de::value::StrDeserializer::<
            serde::de::value::Error,
        >::new("delaunay"))
        .expect("the fix's value is a valid mesh setting");
        assert!(convert(&[demo_input()], &ConvertOptions { mesh, ..keep }, &mut NoProgress).is_ok());

        // A file's fault names no setting.
        let broken = Input::new("broken.dxf", b"0\nSECTION\n2\nENTITIES\n0\n3DFACE\n10\nx\n".to_vec());
        let e = convert(&[broken], &ConvertOptions::default(), &mut NoProgress).err();
        assert_eq!(e.as_ref().and_then(ConvertError::fix), None, "{e:?}");
    }

    #[test]
    fn regions_give_the_same_level_as_one_piece() {
        let input = Input::new("pit.xyz", demo::pit(&PitOptions { grid: 40, ..Default::default() }));
        let one = ConvertOptions { regions: Regions::Off, torque: false, ..Default::default() };
        let mut split = one.clone();
        split.regions = Regions::MaxPoints(200);
        let a = convert(std::slice::from_ref(&input), &one, &mut NoProgress).unwrap();
        let b = convert(std::slice::from_ref(&input), &split, &mut NoProgress).unwrap();
        assert_eq!(a.stats.regions, 0);
        assert!(b.stats.regions >= 8, "{}", b.stats.regions);
        assert!(a.map == b.map, "the maps differ");
        assert_eq!(a.surface, b.surface);
        assert_eq!(a.warnings, b.warnings);
        // The option is part of the URL vocabulary.
        let back: ConvertOptions = toml_round_trip(&split);
        assert_eq!(back.regions, Regions::MaxPoints(200));
    }

    /// A noisy terrain of `n` x `n` cells (1 unit), waves and a hashed roughness.
    fn noisy_terrain(n: u32) -> Mesh {
        let mut vertices = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                let hash = (i.wrapping_mul(73_856_093) ^ j.wrapping_mul(19_349_663)) % 1000;
                let z = 3.0 * (f64::from(i) * 0.3).sin() * (f64::from(j) * 0.2).cos()
                    + 0.02 * f64::from(hash) / 1000.0;
                vertices.push(DVec3::new(f64::from(i), f64::from(j), z));
            }
        }
        let at = |i: u32, j: u32| j * (n + 1) + i;
        let mut triangles = Vec::new();
        for j in 0..n {
            for i in 0..n {
                triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                triangles.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
        Mesh::new(vertices, triangles)
    }

    /// `tolerance` on `survey` simplified and built with the bots' floor, then fitted
    /// to `limit` brush sides (0: the level's own sides, a third of them).
    fn fitted(survey: &Mesh, tolerance: Tolerance, limit: usize) -> (usize, usize, Reduced) {
        let build =
            |m: &Mesh, o: &SolidOptions| solid::build_level(m, DVec3::ZERO, o).map_err(ConvertError::from);
        let (simplify, merge, max) =
            split_tolerance(tolerance, survey.median_edge_length(), survey.triangles.len());
        let (s, st) = simplify_surface(survey.clone(), simplify, max, &mut NoProgress);
        let mut o =
            SolidOptions { tolerance: merge, bot_clip: solid::BotClip::On, ..SolidOptions::default() };
        let built = build(&s, &o).unwrap();
        assert!(!built.level.bot_clip.is_empty());
        let sides = profile::bspc_sides(&built.level);
        let limit = if limit == 0 { sides / 3 } else { limit };
        (
            sides,
            limit,
            fit_bspc(tolerance, survey, (s, st, built), &mut o, limit, &build, &mut NoProgress).unwrap(),
        )
    }

    /// With the bots' floor `auto` simplifies again until the brush sides fit (here a
    /// third of its first level's, standing for bspc's 65,536), within the tolerance it
    /// reports; a stated tolerance is kept.
    #[test]
    fn auto_fits_the_brush_sides_bspc_takes() {
        let survey = noisy_terrain(40);
        let (before, limit, (surface, st, built)) = fitted(&survey, Tolerance::Auto, 0);
        let st = st.unwrap();
        let fit = st.bspc.unwrap();
        let after = profile::bspc_sides(&built.level);
        assert!(after <= limit && after < before, "{before} -> {after} (limit {limit}) {fit:?}");
        assert_eq!((fit.sides_before, fit.sides_after), (before, after));
        assert!(fit.tries >= 1 && fit.tries <= BSPC_FIT_TRIES && fit.to >= fit.from, "{fit:?}");
        assert_eq!(st.tolerance, fit.to / 2.0);
        assert!(st.deviation > 0.0 && st.deviation <= st.tolerance, "{st:?}");
        assert_eq!(surface.triangles.len(), st.triangles_after);
        assert!(fit.to_string().ends_with(&format!("{} brush sides", profile::thousands(after))), "{fit}");
        // Deterministic.
        let (_, _, (again, st2, built2)) = fitted(&survey, Tolerance::Auto, 0);
        assert_eq!(
            (again.triangles, st2.unwrap().bspc, profile::bspc_sides(&built2.level)),
            (surface.triangles, Some(fit), after)
        );
        // Within the limit, nothing changes.
        let (before, _, (_, st, built)) = fitted(&survey, Tolerance::Auto, usize::MAX);
        assert_eq!((st.unwrap().bspc, profile::bspc_sides(&built.level)), (None, before));
        // A stated tolerance is kept, the level as it was.
        let stated = Tolerance::Length(reconstruct::Length::Absolute(0.05));
        let (before, limit, (_, st, built)) = fitted(&survey, stated, 0);
        let st = st.unwrap();
        assert!(before > limit);
        assert_eq!((st.bspc, st.tolerance, profile::bspc_sides(&built.level)), (None, 0.025, before));
    }

    /// `auto` keeps 2% of the median edge on a survey q3map2 compiles quickly, and goes
    /// up to the median edge, with a triangle budget, on one it would not.
    #[test]
    fn auto_raises_the_tolerance_for_the_compile_budget() {
        let near = |t: Tolerance, x: f64| (t.resolve(1.0).unwrap() - x).abs() < 1e-12;
        let (s, m, max) = split_tolerance(Tolerance::Auto, 0.7, AUTO_MAX_TRIANGLES);
        assert!(near(s, 0.007) && near(m, 0.007) && max == 0, "{s:?} {m:?} {max}");
        let (s, m, max) = split_tolerance(Tolerance::Auto, 0.7, AUTO_MAX_TRIANGLES + 1);
        assert!(near(s, 0.35) && near(m, 0.35) && max == AUTO_MAX_TRIANGLES, "{s:?} {m:?} {max}");
        // A tolerance the user states is kept, whatever the size.
        let stated = "0.25".parse().unwrap();
        let (s, _, max) = split_tolerance(stated, 0.7, 10 * AUTO_MAX_TRIANGLES);
        assert!(near(s, 0.125) && max == 0, "{s:?} {max}");
        assert_eq!(split_tolerance(Tolerance::None, 0.7, 1_000_000), (Tolerance::None, Tolerance::None, 0));
    }

    /// Issue 6: a benched pit (flat benches and faces) needs at least 3x fewer
    /// triangles at the default tolerance, and the surface stays within it.
    #[test]
    fn the_benched_pit_simplifies_three_times_within_the_tolerance() {
        let input = Input::new("pit.xyz", demo::pit(&PitOptions { grid: 60, ..Default::default() }));
        let auto = ConvertOptions { torque: false, ..Default::default() };
        let none = ConvertOptions { tolerance: Tolerance::None, ..auto.clone() };
        let a = convert(std::slice::from_ref(&input), &auto, &mut NoProgress).unwrap();
        let n = convert(std::slice::from_ref(&input), &none, &mut NoProgress).unwrap();
        let x = a.stats.simplified.unwrap();
        assert_eq!(n.stats.simplified, None);
        // `faces` is the survey surface's either way; the brushes are made of the simplified.
        assert_eq!((x.triangles_before, a.stats.faces), (n.stats.faces, n.stats.faces));
        assert!(3 * x.triangles_after <= x.triangles_before, "{x:?}");
        assert!(x.deviation <= x.tolerance, "{x:?}");
        // The same brush depth either way: the offset is the survey surface's.
        assert_eq!(a.stats.offset, n.stats.offset);
        assert!(a.stats.brushes * 3 <= n.stats.brushes, "{} of {}", a.stats.brushes, n.stats.brushes);
    }

    /// Through TOML (the case files' format) and back.
    fn toml_round_trip(o: &ConvertOptions) -> ConvertOptions {
        let text = toml::to_string(o).unwrap();
        assert!(text.contains("regions = \"200\""), "{text}");
        toml::from_str(&text).unwrap()
    }
}
