//! The whole path in one call: input files -> Quake III map (+ Torque package).

use crate::cloud::{self, CombineOptions};
use crate::geom::{Aabb, DVec3};
use crate::mesh::{self, Mesh};
use crate::progress::{Progress, Stage};
use crate::read::{self, ReadError, ReadOptions};
use crate::reconstruct::regions::{self, RegionStats, Regions};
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
    /// Mesh big clouds in k-d regions (thesis 2.4): `off`, `auto` (clouds of at least
    /// [`Regions::AUTO_MIN_POINTS`] points) or the most points per region. The faces
    /// are the same either way; only the time differs.
    pub regions: Regions,
    /// Map units per file unit (metre); `None` picks one that fits the world.
    pub scale: Option<f64>,
    /// Also write the Torque package.
    pub torque: bool,
    /// Level name (file names inside the Torque package).
    pub name: String,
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
            regions: Regions::default(),
            scale: None,
            torque: true,
            name: "quarry".into(),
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
    /// k-d regions the surface was meshed in (0: in one piece).
    pub regions: usize,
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
    surface_in_regions(surveys, opts, progress, warnings).map(|(c, m, _)| (c, m))
}

/// [`surface`], and the figures of the k-d regions it was meshed in (all zero when it
/// was meshed in one piece).
///
/// # Errors
/// As [`surface`].
pub fn surface_in_regions(
    surveys: &[Survey],
    opts: &ConvertOptions,
    progress: &mut dyn Progress,
    warnings: &mut Vec<Warning>,
) -> Result<(cloud::Cloud, Mesh, RegionStats), ConvertError> {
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
    let mut region_stats = RegionStats::default();
    let raw = if keep {
        if cloud.triangles.is_empty() {
            return Err(reconstruct::ReconstructError::NoFaces.into());
        }
        Mesh::new(cloud.points.clone(), cloud.triangles.clone())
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
    };
    progress.report(Stage::Reconstruct, 1.0);
    check(progress)?;

    progress.report(Stage::Repair, 0.0);
    let (oriented, w) = mesh::repair(raw);
    warnings.extend(w);
    progress.report(Stage::Repair, 1.0);
    Ok((cloud, oriented, region_stats))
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
    let (cloud, surface, region_stats) = surface_in_regions(&surveys, opts, progress, &mut warnings)?;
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
    let (torque_zip, torque_pieces) = if opts.torque {
        progress.report(Stage::Torque, 0.0);
        let t = TorqueOptions { name: opts.name.clone(), ..TorqueOptions::default() };
        let pkg = torque::write_package(&built.level, &t)?;
        progress.report(Stage::Torque, 1.0);
        (Some(pkg.zip), pkg.pieces.len())
    } else {
        (None, 0)
    };

    let bounds = Aabb::from_points(&surface.vertices);
    let stats = Stats {
        points_read,
        faces_read,
        duplicates_removed: cloud.duplicates_removed,
        points: cloud.points.len(),
        faces: surface.triangles.len(),
        regions: region_stats.leaves,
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
    };
    Ok(Products { map, torque_zip, surface, points: cloud.points, level: built.level, stats, warnings })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::NoProgress;
    use crate::demo::{PitOptions, pit};

    #[test]
    fn regions_give_the_same_level_as_one_piece() {
        let input =
            Input { name: "pit.xyz".into(), bytes: pit(&PitOptions { grid: 40, ..Default::default() }) };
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

    /// Through TOML (the case files' format) and back.
    fn toml_round_trip(o: &ConvertOptions) -> ConvertOptions {
        let text = toml::to_string(o).unwrap();
        assert!(text.contains("regions = \"200\""), "{text}");
        toml::from_str(&text).unwrap()
    }
}
