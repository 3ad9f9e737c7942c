//! The whole path in one call: input files -> Quake III map (+ Torque package).

use crate::bsp::{self, LeakOptions};
use crate::cloud::{self, CombineOptions};
use crate::geom::{Aabb, DVec3};
use crate::mesh::{self, Mesh};
use crate::progress::{Progress, Stage};
use crate::read::{self, ReadError, ReadOptions};
use crate::reconstruct::{self, MaxEdge, TerrainOptions};
use crate::solid::{
    self, Level, Offset, OverlapHandler, OverlapReport, Precalc, SideChoice, SolidError, SolidOptions,
};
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
    /// Textures.
    pub map: MapOptions,
    /// How offset-overlap faces are resolved (`--overlap`); `None` refuses to build
    /// a level with any (thesis 4.4).
    pub overlap: Option<OverlapHandler>,
    /// Convergence propagation at sharp features (on unless turned off).
    pub propagate: bool,
    /// Find channels with the exterior medial balls before extruding (`--precalc`).
    pub precalc: bool,
    /// The leak search (thesis 2.7): whether to make it and its cell sizes.
    pub leak: LeakOptions,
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
            map: MapOptions::default(),
            overlap: None,
            propagate: true,
            precalc: false,
            leak: LeakOptions::default(),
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
}

/// One hole in the surface, for the report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct OpeningReport {
    /// Edges round it.
    pub edges: usize,
    /// The first faces along it (triangles of the surface as extruded).
    pub faces: Vec<u32>,
    /// Its centre, in the surface's coordinates (file units relative to `stats.origin`).
    pub centre: [f64; 3],
}

/// A level that leaks: the path from the outside of the playable space to the player
/// start, and the holes it may have come through.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LeakReport {
    /// The path in map units, from the outside to the player start (q3map2's `.lin`).
    pub path: Vec<[f64; 3]>,
    /// The same points in the surface's coordinates (file units relative to `stats.origin`).
    pub surface_path: Vec<[f64; 3]>,
    /// Holes in the surface, largest first (at most five).
    pub openings: Vec<OpeningReport>,
    /// How many holes the surface has in all.
    pub opening_count: usize,
}

impl LeakReport {
    /// The path as a q3map2 `.lin` point file.
    pub fn lin(&self) -> Vec<u8> {
        write::lin::write_lin(&self.path.iter().map(|p| DVec3::from_array(*p)).collect::<Vec<_>>())
    }
}

/// What [`convert`] makes.
#[derive(Clone, Debug)]
pub struct Products {
    /// The Quake III .map text.
    pub map: Vec<u8>,
    /// The Torque package (.mis + .map pieces) as a .zip, when asked for.
    pub torque_zip: Option<Vec<u8>>,
    /// The oriented surface, in file units relative to `stats.origin`; as altered by
    /// the overlap handler when it changed the surface (`stats.overlap`).
    pub surface: Mesh,
    /// The combined point cloud, relative to `stats.origin`.
    pub points: Vec<DVec3>,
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
    let mut solid_opts =
        SolidOptions { offset: opts.offset, side: opts.side, scale: opts.scale, ..SolidOptions::default() };
    solid_opts.overlap.handler = opts.overlap;
    solid_opts.overlap.propagate = opts.propagate;
    solid_opts.overlap.precalc = opts.precalc;
    let mut built = solid::build_level(&surface, cloud.origin, &solid_opts)?;
    let surface = built.altered_surface.take().unwrap_or(surface);
    warnings.extend(built.warnings.iter().cloned());
    progress.report(Stage::Solid, 1.0);
    check(progress)?;

    progress.report(Stage::Bsp, 0.0);
    let to_surface =
        |p: DVec3| p / built.level.units.scale + DVec3::from_array(built.level.units.origin) - cloud.origin;
    let (leak, leak_cells) = search_leak(&built, &opts.leak, &to_surface, &mut warnings);
    progress.report(Stage::Bsp, 1.0);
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
        overlap: built.overlap,
        precalc: built.precalc,
        leaked: leak.is_some(),
        openings: built.limits.openings.len(),
        leak_cells,
    };
    Ok(Products { map, torque_zip, surface, points: cloud.points, level: built.level, leak, stats, warnings })
}

/// Flood the level from its player start (thesis 2.7): the leak, if any, and the
/// octree's figures (`None` when no search was made). Problems that stop the search
/// are warnings.
fn search_leak(
    built: &solid::Built,
    opts: &LeakOptions,
    to_surface: &dyn Fn(DVec3) -> DVec3,
    warnings: &mut Vec<Warning>,
) -> (Option<LeakReport>, Option<[usize; 2]>) {
    if !opts.search {
        return (None, None);
    }
    let search = match bsp::search_level(built, opts) {
        Ok(s) => s,
        Err(e) => {
            warnings.push(Warning::new("bsp", format!("{e}: the leak search was not made")));
            return (None, None);
        }
    };
    let cells = Some([search.cells, search.flooded]);
    let Some(leak) = search.leak else {
        if !built.limits.openings.is_empty() {
            warnings.push(Warning::new(
                "bsp",
                format!(
                    "the surface has {} holes, but the flood from the player start passed none of them (narrower than {} units, twice leak fine)",
                    built.limits.openings.len(),
                    2.0 * opts.fine
                ),
            ));
        }
        return (None, cells);
    };
    let openings = built
        .limits
        .openings
        .iter()
        .take(5)
        .map(|o| OpeningReport {
            edges: o.edges,
            faces: o.faces.iter().take(5).copied().collect(),
            centre: to_surface(o.centre).to_array(),
        })
        .collect();
    let report = LeakReport {
        path: leak.path.iter().map(|p| p.to_array()).collect(),
        surface_path: leak.path.iter().map(|p| to_surface(*p).to_array()).collect(),
        openings,
        opening_count: built.limits.openings.len(),
    };
    (Some(report), cells)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::NoProgress;
    use crate::demo::RoomOptions;

    fn room(o: &crate::demo::RoomOptions) -> Vec<u8> {
        let m = crate::demo::room(o);
        write::ply::write_mesh(&m.vertices, &m.triangles, "room")
    }

    fn run(name: &str, bytes: Vec<u8>, side: SideChoice) -> Products {
        let opts =
            ConvertOptions { side, mesh: MeshSource::Keep, torque: false, ..ConvertOptions::default() };
        convert(&[Input { name: name.into(), bytes }], &opts, &mut NoProgress).unwrap()
    }

    #[test]
    fn a_sealed_pit_and_a_sealed_room_do_not_leak() {
        // At grid 40 the rim's prisms lean out over the gap between the curtain and
        // the hull: that space is not under the surface.
        for grid in [24, 40] {
            let demo = crate::demo::pit(&crate::demo::PitOptions { grid, ..Default::default() });
            let opts = ConvertOptions { torque: false, ..ConvertOptions::default() };
            let pit =
                convert(&[Input { name: "pit.xyz".into(), bytes: demo }], &opts, &mut NoProgress).unwrap();
            assert!(pit.stats.intruded);
            assert_eq!(
                (pit.leak.is_none(), pit.stats.leaked, pit.stats.openings),
                (true, false, 0),
                "grid {grid}"
            );
            let [cells, flooded] = pit.stats.leak_cells.unwrap();
            assert!(flooded > 0 && cells > flooded);
        }
        let closed = run("room.ply", room(&RoomOptions::default()), SideChoice::Extrude);
        assert!(!closed.stats.intruded);
        assert_eq!((closed.leak.is_none(), closed.stats.openings), (true, 0));
        assert!(closed.stats.leak_cells.unwrap()[1] > 0);
        // Turned off: no search, no figures.
        let mut opts =
            ConvertOptions { side: SideChoice::Extrude, torque: false, ..ConvertOptions::default() };
        opts.leak.search = false;
        let bytes = room(&RoomOptions::holed());
        let off = convert(&[Input { name: "room.ply".into(), bytes }], &opts, &mut NoProgress).unwrap();
        assert_eq!((off.leak.is_none(), off.stats.leak_cells, off.stats.openings), (true, None, 1));
    }

    #[test]
    fn a_pit_with_a_missing_face_leaks_under_its_surface() {
        let demo = crate::demo::pit(&crate::demo::PitOptions { grid: 24, ..Default::default() });
        let opts = ConvertOptions { torque: false, ..ConvertOptions::default() };
        let surveys = read_all(&[Input { name: "pit.xyz".into(), bytes: demo }], &mut NoProgress).unwrap();
        let (cloud, mut mesh) = surface(&surveys, &opts, &mut NoProgress, &mut Vec::new()).unwrap();
        // Take out the face nearest the middle of the pit.
        let mid = mesh.bounds().center();
        let centre = |t: &[u32; 3]| t.iter().map(|&v| mesh.vertices[v as usize]).sum::<DVec3>() / 3.0;
        let dist = |t: &[u32; 3]| (centre(t) - mid).truncate().length();
        let k = (0..mesh.triangles.len())
            .min_by(|&a, &b| dist(&mesh.triangles[a]).total_cmp(&dist(&mesh.triangles[b])))
            .unwrap();
        let hole = centre(&mesh.triangles[k]);
        mesh.triangles.remove(k);
        let points: Vec<DVec3> = mesh.vertices.iter().map(|&v| v + cloud.origin).collect();
        let bytes = write::ply::write_mesh(&points, &mesh.triangles, "holed pit");
        let out = run("pit.ply", bytes, SideChoice::Intrude);
        assert_eq!(out.stats.openings, 1);
        let leak =
            out.leak.unwrap_or_else(|| panic!("no leak: {:?} {:?}", out.warnings, out.stats.leak_cells));
        // The path leaves the surface through the hole: its surface-coordinate points
        // pass within a few metres of the missing face's centre.
        let origin = DVec3::from_array(out.stats.origin) - cloud.origin;
        let near = leak
            .surface_path
            .iter()
            .map(|p| (DVec3::from_array(*p) + origin - hole).length())
            .fold(f64::MAX, f64::min);
        assert!(near < 10.0, "the path passes {near} m from the hole");
    }

    #[test]
    fn a_holed_room_leaks_through_its_hole_to_the_void() {
        // One 2 m square missing from the +x wall (x = 40), at y 16..18, z 8..10.
        let out = run("room.ply", room(&RoomOptions::holed()), SideChoice::Extrude);
        assert_eq!(out.stats.openings, 1);
        let leak = out.leak.as_ref().expect("the hole leaks");
        assert!(out.stats.leaked);
        assert_eq!((leak.opening_count, leak.openings[0].edges), (1, 4));
        // From the void (next to the hull) to the player start.
        let start = bsp::player_start(&out.level).unwrap();
        assert_eq!(*leak.path.last().unwrap(), start.to_array());
        let tree = bsp::BrushTree::new(&out.level.brushes);
        let first = DVec3::from_array(leak.path[0]);
        let inside = out.level.bounds.expanded(-solid::HULL_THICKNESS);
        let to_wall = (first - inside.min).min(inside.max - first).min_element();
        assert!(to_wall < LeakOptions::DEFAULT_CELL, "{first} is {to_wall} from the hull");
        // Every step is free space, and the path crosses the wall's plane inside the hole.
        for w in leak.path.windows(2) {
            let (a, b) = (DVec3::from_array(w[0]), DVec3::from_array(w[1]));
            assert!(tree.solid_at(a).is_none() && tree.trace(a, b, DVec3::ZERO).is_none(), "{a} -> {b}");
        }
        let s = &leak.surface_path;
        let origin = DVec3::from_array(out.stats.origin);
        let cross =
            s.windows(2).find(|w| (w[0][0] + origin.x - 40.0) * (w[1][0] + origin.x - 40.0) <= 0.0).unwrap();
        for p in cross {
            let p = DVec3::from_array(*p) + origin;
            assert!((16.0..=18.0).contains(&p.y) && (8.0..=10.0).contains(&p.z), "{p}");
        }
        // The .lin: one "x y z" line a point, q3map2's %f.
        let lin = String::from_utf8(leak.lin()).unwrap();
        assert_eq!(lin.lines().count(), leak.path.len());
        let last: Vec<f64> = lin.lines().last().unwrap().split(' ').map(|x| x.parse().unwrap()).collect();
        assert_eq!(last, start.to_array().to_vec());
        assert!(
            lin.lines().all(|l| l.split(' ').all(|x| x.split_once('.').is_some_and(|(_, f)| f.len() == 6)))
        );
    }
}
