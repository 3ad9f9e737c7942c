//! The whole path in one call: input files -> Quake III map (+ Torque package).

use crate::cloud::{self, CombineOptions};
use crate::geom::{Aabb, DVec3};
use crate::mesh::{self, Mesh};
use crate::progress::{Progress, Stage};
use crate::read::{self, ReadError, ReadOptions};
use crate::reconstruct::{self, MaxEdge, TerrainOptions};
use crate::solid::{self, Level, Offset, SideChoice, SolidError, SolidOptions};
use crate::survey::{Survey, Warning};
use crate::write::torque::{self, TorqueOptions};
use crate::write::{self, MapOptions, WriteError};
use serde::{Deserialize, Serialize};

/// One input file.
#[derive(Clone, Debug)]
pub struct Input {
    /// File name, used for format detection and in messages.
    pub name: String,
    /// Its bytes.
    pub bytes: Vec<u8>,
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
    /// Longest border triangle edge the 2.5D triangulation keeps.
    pub max_edge: MaxEdge,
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
}

impl Default for ConvertOptions {
    fn default() -> Self {
        ConvertOptions {
            offset: Offset::default(),
            side: SideChoice::Auto,
            mesh: MeshSource::Auto,
            max_edge: MaxEdge::default(),
            scale: None,
            torque: true,
            name: "quarry".into(),
            torque_profile: torque::TorqueProfile::Float,
            torque_compression: torque::Compression::Stored,
            map: MapOptions::default(),
        }
    }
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
    /// Triangles of the thin-surface solid.
    pub faces: usize,
    /// Brushes written (prisms + hull).
    pub brushes: usize,
    /// Prism brushes.
    pub prisms: usize,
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
}

/// What [`convert`] makes.
#[derive(Clone, Debug)]
pub struct Products {
    /// The Quake III .map text.
    pub map: Vec<u8>,
    /// The Torque package (.mis + .map pieces) as a .zip, when asked for.
    pub torque_zip: Option<Vec<u8>>,
    /// The oriented surface, in file units relative to `stats.origin`.
    pub surface: Mesh,
    /// The combined point cloud, relative to `stats.origin`.
    pub points: Vec<DVec3>,
    /// The level that was written.
    pub level: Level,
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

fn check(progress: &mut dyn Progress) -> Result<(), ConvertError> {
    if progress.keep_going() { Ok(()) } else { Err(ConvertError::Cancelled) }
}

/// Read every input.
///
/// # Errors
/// The first file that cannot be read.
pub fn read_all(inputs: &[Input], progress: &mut dyn Progress) -> Result<Vec<Survey>, ConvertError> {
    if inputs.is_empty() {
        return Err(ConvertError::NoInput);
    }
    let mut surveys = Vec::with_capacity(inputs.len());
    for (i, input) in inputs.iter().enumerate() {
        progress.report(Stage::Read, i as f64 / inputs.len() as f64);
        check(progress)?;
        surveys.push(read::read(&input.name, &input.bytes, &ReadOptions::default())?);
    }
    progress.report(Stage::Read, 1.0);
    Ok(surveys)
}

/// Surveys -> oriented thin-surface solid: combine, mesh (or keep faces), repair.
///
/// # Errors
/// When there are too few points or no faces where faces were asked for.
pub fn surface(
    surveys: &[Survey],
    opts: &ConvertOptions,
    progress: &mut dyn Progress,
    warnings: &mut Vec<Warning>,
) -> Result<(cloud::Cloud, Mesh), ConvertError> {
    progress.report(Stage::Cloud, 0.0);
    let all_have_faces = !surveys.is_empty() && surveys.iter().all(|s| !s.triangles.is_empty());
    let keep = match opts.mesh {
        MeshSource::Auto => all_have_faces,
        MeshSource::Delaunay => false,
        MeshSource::Keep => true,
    };
    let cloud = cloud::combine(surveys, &CombineOptions::default());
    progress.report(Stage::Cloud, 1.0);
    check(progress)?;

    progress.report(Stage::Reconstruct, 0.0);
    let raw = if keep {
        if cloud.triangles.is_empty() {
            return Err(reconstruct::ReconstructError::NoFaces.into());
        }
        Mesh::new(cloud.points.clone(), cloud.triangles.clone())
    } else {
        let opts = TerrainOptions { max_edge: opts.max_edge, ..TerrainOptions::default() };
        let (m, w) = reconstruct::terrain(&cloud.points, &opts)?;
        warnings.extend(w);
        m
    };
    progress.report(Stage::Reconstruct, 1.0);
    check(progress)?;

    progress.report(Stage::Repair, 0.0);
    let (oriented, w) = mesh::repair(raw);
    warnings.extend(w);
    progress.report(Stage::Repair, 1.0);
    Ok((cloud, oriented))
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
/// let input = Input { name: "demo.xyz".into(), bytes: demo };
/// let out = convert(&[input], &ConvertOptions::default(), &mut quarry_core::NoProgress).unwrap();
/// assert!(out.stats.brushes > out.stats.faces);
/// ```
pub fn convert(
    inputs: &[Input],
    opts: &ConvertOptions,
    progress: &mut dyn Progress,
) -> Result<Products, ConvertError> {
    let surveys = read_all(inputs, progress)?;
    let mut warnings: Vec<Warning> = surveys.iter().flat_map(|s| s.warnings.iter().cloned()).collect();
    let points_read = surveys.iter().map(|s| s.vertices.len()).sum();
    let faces_read = surveys.iter().map(|s| s.counts.faces).sum();
    let (cloud, surface) = surface(&surveys, opts, progress, &mut warnings)?;
    check(progress)?;

    progress.report(Stage::Solid, 0.0);
    let solid_opts =
        SolidOptions { offset: opts.offset, side: opts.side, scale: opts.scale, ..SolidOptions::default() };
    let built = solid::build_level(&surface, cloud.origin, &solid_opts)?;
    warnings.extend(built.warnings.iter().cloned());
    progress.report(Stage::Solid, 1.0);
    check(progress)?;

    progress.report(Stage::Write, 0.0);
    let map = write::quake3::write_map(&built.level, &opts.map);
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
        faces: surface.triangles.len(),
        brushes: built.level.brushes.len(),
        prisms: built.prisms,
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
    };
    Ok(Products { map, torque_zip, surface, points: cloud.points, level: built.level, stats, warnings })
}
