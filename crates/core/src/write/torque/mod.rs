//! Torque package: the level's prisms as Valve 220 `.map` pieces for Torque's
//! `map2dif`, a `.mis` mission placing them, and a README, in one deterministic `.zip`.
//!
//! What map2dif does with a piece, and so what a piece must be (read in map2dif's
//! source, TGE 1.5.1 `tools/map2dif`; [`rules`] names the functions):
//! - it merges planes within dot 0.99 and 0.01 units of an earlier one, builds each
//!   brush's faces from its planes (3 to 32 corners, points within 1e-5 welded), and
//!   clips away a face lying on another plane: pieces hold only brushes that keep
//!   their faces, and pairs that would not go to different pieces ([`rules`]);
//! - it makes zones from structural brushes and draws only faces in the outside zone
//!   or a zone with a portal: every brush goes in a `detail` entity, so there is one
//!   zone and every face is drawn, for open pits and closed caves alike ([`text`]);
//! - it reads floats but computes planes in absolute coordinates, and indexes planes
//!   with 15 bits and BSP nodes with 16: pieces are local (within +-4000 units of their
//!   origin) and small ([`TorqueOptions::max_brushes`]) ([`pieces`]);
//! - early Torque read whole numbers within +-4096 (thesis 4.6): the
//!   [`TorqueProfile::Integer`] profile writes those, at a resolution of its own.
//!
//! The mission places each piece at its origin / [`WORLD_UNIT`] ([`mission`]).

mod archive;
mod group;
mod mission;
mod pieces;
pub mod rules;
pub(crate) mod text;

pub use archive::Compression;
pub use mission::world;
pub use rules::Flaw;
pub use text::texture_axes;

use super::WriteError;
use crate::geom::{Aabb, DVec3};
use crate::solid::Level;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Map units per Torque world unit (32 map units are a metre at Quarry's default
/// scale). A piece's `geometry_scale` is this times its resolution: file units per
/// world unit, a power of two as map2dif requires.
pub const WORLD_UNIT: f64 = 32.0;

/// Torque's caulk: faces that are never drawn.
pub const NULL_TEXTURE: &str = "NULL";

/// Which map2dif the pieces are written for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TorqueProfile {
    /// Torque Game Engine 1.5: coordinates with 4 decimals, map units.
    #[default]
    Float,
    /// Early Torque (thesis 4.6): whole-number coordinates within +-4096 a piece.
    Integer,
}

/// The limits a profile writes within (the lead may fold these into the engine
/// profiles of the Quake III writer).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorqueLimits {
    /// Planes a brush (`selfClip` takes fewer than 64).
    pub max_brush_planes: usize,
    /// Planes a piece (`remapPlaneIndex`: 15-bit indices).
    pub max_planes: usize,
    /// Corners a face (`MaxWindingPoints`).
    pub max_winding: usize,
    /// Largest local coordinate, in file units.
    pub coordinate_limit: f64,
    /// Whole-number coordinates only.
    pub integer: bool,
}

impl TorqueProfile {
    /// The limits of this profile.
    pub fn limits(self) -> TorqueLimits {
        TorqueLimits {
            max_brush_planes: rules::MAX_BRUSH_PLANES,
            max_planes: rules::MAX_PLANES,
            max_winding: rules::MAX_WINDING,
            coordinate_limit: match self {
                TorqueProfile::Float => pieces::HALF_EXTENT,
                TorqueProfile::Integer => 4096.0,
            },
            integer: self == TorqueProfile::Integer,
        }
    }
}

/// Options of the Torque package.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct TorqueOptions {
    /// Level name: base of every file name and the mission's name. Characters other
    /// than ASCII letters, digits, `_` and `-` become `_`.
    pub name: String,
    /// Torque texture of the surveyed surface (hidden sides are `NULL`).
    pub texture: String,
    /// Game path of the interiors folder used in the mission's `interiorFile`.
    pub interior_path: String,
    /// Which map2dif.
    pub profile: TorqueProfile,
    /// Most brushes a piece: map2dif's BSP of a piece indexes its nodes and solid
    /// leaves with 15 and 14 bits.
    pub max_brushes: usize,
    /// Most planes a piece; values above 32,767 are taken as 32,767.
    pub max_planes: usize,
    /// File units a map unit along x, y, z (powers of two from 1/64 to 1024); `None`:
    /// chosen from the brushes' median width so that a full piece spans about 6,200
    /// file units, within the profile's range. The finer, the rarer two distant planes
    /// fall within map2dif's 0.01-unit merge by chance, and the smaller a piece (local
    /// coordinates stay within +-4,000 file units). Along an axis above the smallest,
    /// the mission's scale shrinks the piece back.
    pub resolution: Option<[f64; 3]>,
    /// How the pieces are stored in the zip.
    pub compression: Compression,
}

impl TorqueOptions {
    /// Default [`TorqueOptions::max_brushes`]: prisms of a surface make BSPs of about
    /// ten nodes a brush, far under 32,768 nodes and 16,384 solid leaves.
    pub const DEFAULT_MAX_BRUSHES: usize = 1024;
    /// Range of the chosen resolution in the float profile (file units a map unit).
    pub const FLOAT_RESOLUTIONS: (f64, f64) = (0.125, 8.0);
    /// Range of the chosen resolution in the integer profile: at least 2 (whole file
    /// units are at most half a map unit, 1.6 cm at 32 map units a metre).
    pub const INTEGER_RESOLUTIONS: (f64, f64) = (2.0, 16.0);
}

impl Default for TorqueOptions {
    fn default() -> Self {
        TorqueOptions {
            name: "quarry".into(),
            texture: "rock".into(),
            interior_path: "~/data/interiors".into(),
            profile: TorqueProfile::Float,
            max_brushes: Self::DEFAULT_MAX_BRUSHES,
            max_planes: rules::MAX_PLANES,
            resolution: None,
            compression: Compression::Stored,
        }
    }
}

/// What [`write_package`] makes.
#[derive(Clone, Debug, PartialEq)]
pub struct TorquePackage {
    /// The `.zip`: `<name>.mis`, `interiors/<name>/<name>_NN.map`, `README.txt`.
    pub zip: Vec<u8>,
    /// The `.mis` text (also in the zip).
    pub mission: String,
    /// The pieces, in file order.
    pub pieces: Vec<PieceInfo>,
    /// Brushes of the level not written because map2dif would not build them as
    /// written (level index, why), in level order.
    pub skipped: Vec<(usize, Flaw)>,
    /// Brushes of the level's Quake III hull and of bspc's plane reserve
    /// (`solid::reserve`), which Torque does not need.
    pub hull_left_out: usize,
}

/// One piece of the package.
#[derive(Clone, Debug, PartialEq)]
pub struct PieceInfo {
    /// Its file name without extension, `<name>_NN`.
    pub base: String,
    /// Its `.map` path inside the zip, `interiors/<name>/<name>_NN.map`.
    pub file: String,
    /// Brushes in the piece.
    pub brushes: usize,
    /// Planes in the piece (brush sides: an upper bound of the `.dif`'s planes).
    pub planes: usize,
    /// Local origin in map units: the piece holds `resolution * (q - origin)` of the
    /// level's points `q`.
    pub origin: [f64; 3],
    /// File units a map unit.
    pub resolution: [f64; 3],
    /// Its `geometry_scale`: file units a world unit (32 times the smallest resolution).
    pub geometry_scale: f64,
    /// The `InteriorInstance`'s position (world units, `origin / 32`).
    pub position: [f64; 3],
    /// The `InteriorInstance`'s scale (smallest resolution / resolution: 1 1 1 unless
    /// the resolution differs between axes).
    pub scale: [f64; 3],
    /// Its `light_geometry_scale` (file units a lumel).
    pub light_scale: f64,
    /// The spatial group it comes from, and its layer in it (pieces of one group hold
    /// brushes map2dif would merge if they shared a piece).
    pub group: usize,
    /// See `group`.
    pub layer: usize,
}

/// Split `level` into pieces and build the package.
///
/// # Errors
/// [`WriteError::BrushTooLarge`] when a brush has more planes than map2dif takes;
/// [`WriteError::Resolution`] for a resolution that is not a power of two
/// between 1/64 and 1024; [`WriteError::Archive`] if the zip cannot be built.
pub fn write_package(level: &Level, opts: &TorqueOptions) -> Result<TorquePackage, WriteError> {
    let name = clean_name(&opts.name);
    let integer = opts.profile == TorqueProfile::Integer;
    if let Some(r) = opts.resolution {
        for r in r {
            let ok = r.is_finite() && (1.0 / 64.0..=1024.0).contains(&r) && r.log2().fract() == 0.0;
            if !ok {
                return Err(WriteError::Resolution(r));
            }
        }
    }
    let max_brush = rules::MAX_BRUSH_PLANES.min(opts.max_planes.max(4));
    if let Some((brush, b)) = level.brushes.iter().enumerate().find(|(_, b)| b.sides.len() > max_brush) {
        return Err(WriteError::BrushTooLarge { brush, planes: b.sides.len(), max: max_brush });
    }
    let (lo, hi) =
        if integer { TorqueOptions::INTEGER_RESOLUTIONS } else { TorqueOptions::FLOAT_RESOLUTIONS };
    // Written coordinates are rounded by up to half the 4th decimal (whole numbers are
    // coarser than any re-pointing of a side helps).
    let half = (!integer).then_some(0.5e-4);
    let (brushes, resolution) =
        pieces::torque_brushes(level, opts.resolution.map(DVec3::from_array), lo, hi, half);
    let geometry_scale = WORLD_UNIT * resolution.min_element();
    let hull_left_out = level.brushes.len() - {
        let mut sources: Vec<usize> = brushes.iter().map(|b| b.source).collect();
        sources.dedup();
        sources.len()
    };
    let budget = pieces::Budget {
        brushes: opts.max_brushes.max(1),
        planes: opts.max_planes.clamp(max_brush, rules::MAX_PLANES),
    };
    let groups = pieces::groups(&brushes, budget);
    let quantum = group::Quantum { resolution, integer };
    let texture = texture_token(&opts.texture);
    // Each group is modelled and written on its own (in parallel), then the pieces
    // are numbered and compressed in order: the bytes do not depend on the threads.
    let built: Vec<group::GroupOut> = groups
        .par_iter()
        .map(|g| group::build(&brushes, g, pieces::origin(&brushes, g), quantum, &texture))
        .collect();
    let count: usize = built.iter().map(|g| g.pieces.len()).sum();
    let width = count.saturating_sub(1).to_string().len().max(2);
    let mut infos = Vec::with_capacity(count);
    let mut texts = Vec::with_capacity(count);
    let mut skipped = Vec::new();
    for (gi, g) in built.into_iter().enumerate() {
        skipped.extend(g.skipped);
        let origin_map = g.origin / resolution;
        for p in g.pieces {
            let base = format!("{name}_{:0width$}", infos.len());
            infos.push(PieceInfo {
                file: format!("interiors/{name}/{base}.map"),
                base,
                brushes: p.brushes,
                planes: p.planes,
                origin: origin_map.to_array(),
                resolution: resolution.to_array(),
                geometry_scale,
                position: world(origin_map).to_array(),
                scale: (DVec3::splat(resolution.min_element()) / resolution).to_array(),
                light_scale: p.light_scale,
                group: gi,
                layer: p.layer,
            });
            texts.push(p.text);
        }
    }
    skipped.sort_unstable_by_key(|s| s.0);
    skipped.dedup_by_key(|s| s.0);
    let mut bounds = Aabb::EMPTY;
    for b in &brushes {
        bounds.extend(b.bounds.min / resolution);
        bounds.extend(b.bounds.max / resolution);
    }
    let mission = mission::mission(level, &name, &opts.interior_path, &infos, bounds);
    let readme = archive::readme(&name, &texture, opts.profile, &infos, skipped.len());
    let mis = format!("{name}.mis");
    // Stored pieces are written straight into their zip entries, each by its own task;
    // the zip crate gets deflated ones (and zip64 archives) as texts of their own.
    let stored = (opts.compression == Compression::Stored)
        .then(|| {
            let mut entries: Vec<(&str, usize)> = Vec::with_capacity(texts.len() + 2);
            entries.push((&mis, mission.len()));
            entries.extend(infos.iter().zip(&texts).map(|(info, text)| (info.file.as_str(), text.len())));
            entries.push(("README.txt", readme.len()));
            archive::stored_zip(&entries, |i, out| match i {
                0 => out.copy_from_slice(mission.as_bytes()),
                i if i <= texts.len() => texts[i - 1].write(out),
                _ => out.copy_from_slice(readme.as_bytes()),
            })
        })
        .flatten();
    let zip = match stored {
        Some(zip) => zip,
        None => {
            let texts: Vec<Vec<u8>> = texts.par_iter().map(text::PieceText::text).collect();
            zip_with_crate(&name, &mission, &readme, &infos, &texts, opts.compression)?
        }
    };
    Ok(TorquePackage { zip, mission, pieces: infos, skipped, hull_left_out })
}

/// The package's zip through the zip crate: deflated pieces (each compressed on its
/// own, in parallel), or stored ones [`archive::stored_zip`] does not write (zip64).
fn zip_with_crate(
    name: &str,
    mission: &str,
    readme: &str,
    infos: &[PieceInfo],
    texts: &[Vec<u8>],
    compression: Compression,
) -> Result<Vec<u8>, WriteError> {
    let files: Vec<archive::Entry<'_>> = match compression {
        Compression::Stored => {
            infos.iter().zip(texts).map(|(info, text)| archive::Entry::Stored(&info.file, text)).collect()
        }
        Compression::Deflate => infos
            .par_iter()
            .zip(texts.par_iter())
            .map(|(info, text)| archive::prepare(&info.file, text, compression).map(archive::Entry::Prepared))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| WriteError::Archive(e.to_string()))?,
    };
    let text_bytes: usize = texts.iter().map(Vec::len).sum();
    let stored = match compression {
        Compression::Stored => text_bytes,
        Compression::Deflate => text_bytes / 4,
    };
    let capacity = stored + mission.len() + readme.len() + (infos.len() + 2) * 256;
    archive::build_zip(name, mission, readme, files, compression, capacity)
        .map_err(|e| WriteError::Archive(e.to_string()))
}

/// `name` restricted to characters safe in file names and TorqueScript.
fn clean_name(name: &str) -> String {
    let n: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || c == '_' || c == '-' { c } else { '_' })
        .collect();
    if n.is_empty() { "quarry".into() } else { n }
}

/// A texture name as one bare token; an empty one becomes `NULL`.
fn texture_token(name: &str) -> String {
    let t: String =
        name.chars().map(|c| if c.is_whitespace() || c == '"' || c.is_control() { '_' } else { c }).collect();
    if t.is_empty() { NULL_TEXTURE.into() } else { t }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Plane;
    use crate::solid::{Brush, BrushSource, Entity, MapUnits, Side, Surface};
    use crate::write::quake3::parse_map;
    use crate::write::quake3::tests::cube;
    use std::io::Read as _;

    fn v(x: f64, y: f64, z: f64) -> DVec3 {
        DVec3::new(x, y, z)
    }

    /// `n` small cubes on a grid plus a hull slab under them; cube sides visible on
    /// top, hidden elsewhere.
    fn grid_level(n: usize) -> Level {
        let mut brushes = Vec::new();
        for i in 0..n {
            let x = (i % 20) as f64 * 40.0 + 1000.0;
            let y = (i / 20) as f64 * 40.0 - 300.0;
            let z = ((i * 7) % 5) as f64 * 8.0;
            let mut b = cube(
                v(x, y, z),
                v(x + 32.0, y + 32.0, z + 16.0),
                true,
                BrushSource::Triangle(i as u32),
                Surface::Hidden,
            );
            b.sides[4].surface = Surface::Visible;
            brushes.push(b);
        }
        let mut hull =
            cube(v(980.0, -320.0, -64.0), v(1820.0, 120.0, -48.0), false, BrushSource::Hull, Surface::Hidden);
        hull.sides[4].surface = Surface::Sky;
        brushes.push(hull);
        Level {
            brushes,
            worldspawn: vec![("message".into(), "ignored by Torque".into())],
            entities: vec![
                Entity {
                    classname: "info_player_start".into(),
                    keys: vec![("origin".into(), "1024 -256 64".into())],
                },
                Entity { classname: "light".into(), keys: vec![("origin".into(), "0 0 0".into())] },
            ],
            units: MapUnits { origin: [0.0; 3], scale: 32.0 },
            bounds: Aabb { min: v(980.0, -320.0, -64.0), max: v(1820.0, 120.0, 48.0) },
            bot_clip: Vec::new(),
        }
    }

    fn opts(max_brushes: usize) -> TorqueOptions {
        TorqueOptions { max_brushes, ..TorqueOptions::default() }
    }

    fn unzip(zip: &[u8]) -> Vec<(String, Vec<u8>)> {
        let mut a = zip::ZipArchive::new(std::io::Cursor::new(zip)).expect("zip reads");
        (0..a.len())
            .map(|i| {
                let mut f = a.by_index(i).expect("entry");
                let mut data = Vec::new();
                f.read_to_end(&mut data).expect("entry reads");
                (f.name().expect("utf-8 name").to_string(), data)
            })
            .collect()
    }

    fn piece(files: &[(String, Vec<u8>)], info: &PieceInfo) -> crate::write::quake3::ParsedMap {
        let (_, bytes) = files.iter().find(|(f, _)| *f == info.file).expect("piece in zip");
        parse_map(std::str::from_utf8(bytes).expect("utf-8")).expect("parses")
    }

    #[test]
    fn every_prism_once_in_a_detail_entity_and_the_hull_left_out() {
        let level = grid_level(200);
        let pkg = write_package(&level, &opts(50)).expect("writes");
        assert_eq!(pkg.pieces.len(), 4, "200 cubes, 50 a piece");
        assert_eq!(pkg.hull_left_out, 1);
        assert!(pkg.skipped.is_empty(), "{:?}", pkg.skipped);
        let files = unzip(&pkg.zip);
        let mut seen = vec![0usize; level.brushes.len()];
        for (n, info) in pkg.pieces.iter().enumerate() {
            assert!(info.brushes <= 50);
            assert_eq!(info.file, format!("interiors/quarry/quarry_{n:02}.map"));
            let map = piece(&files, info);
            assert_eq!(map.entities.len(), 2);
            let world = &map.entities[0];
            let keys: Vec<&str> = world.keys.iter().map(|(k, _)| k.as_str()).collect();
            assert_eq!(
                keys,
                [
                    "classname",
                    "detail_number",
                    "min_pixels",
                    "geometry_scale",
                    "light_geometry_scale",
                    "ambient_color",
                    "emergency_ambient_color",
                    "mapversion"
                ]
            );
            assert_eq!(world.get("geometry_scale"), Some("128.0"));
            assert_eq!(info.resolution, [4.0; 3]);
            assert!(world.brushes.is_empty(), "no structural brush");
            let detail = &map.entities[1];
            assert_eq!(detail.keys, vec![("classname".to_string(), "detail".to_string())]);
            assert_eq!(detail.brushes.len(), info.brushes);
            assert_eq!(detail.brushes.iter().map(|b| b.sides.len()).sum::<usize>(), info.planes);
            // Every brush of the piece is a brush of the level, shifted by the origin.
            let o = DVec3::from_array(info.origin);
            assert_eq!(o * 4.0, (o * 4.0).round());
            for pb in &detail.brushes {
                let i = level
                    .brushes
                    .iter()
                    .position(|b| {
                        b.sides.len() == pb.sides.len()
                            && b.sides.iter().zip(&pb.sides).all(|(s, ps)| {
                                s.points
                                    .iter()
                                    .zip(&ps.points)
                                    .all(|(p, q)| (*p - (*q / 4.0 + o)).length() < 1e-8)
                            })
                    })
                    .expect("a brush of the level");
                seen[i] += 1;
                for (s, ps) in level.brushes[i].sides.iter().zip(&pb.sides) {
                    assert_eq!(ps.texture, if s.surface == Surface::Visible { "rock" } else { "NULL" });
                    assert_eq!(ps.numbers.len(), 11);
                    let a = Plane::from_map_points(&s.points).expect("plane").normal;
                    assert!((a - ps.plane().expect("plane").normal).length() < 1e-12);
                }
            }
        }
        let hull = level.brushes.len() - 1;
        assert!(seen[..hull].iter().all(|&c| c == 1), "every cube exactly once: {seen:?}");
        assert_eq!(seen[hull], 0, "the hull is not written");
    }

    #[test]
    fn mission_places_every_piece_at_its_origin() {
        let level = grid_level(200);
        let pkg = write_package(&level, &opts(50)).expect("writes");
        let m = &pkg.mission;
        assert!(m.starts_with("//--- OBJECT WRITE BEGIN ---\nnew SimGroup(MissionGroup) {\n"));
        assert!(m.ends_with("};\n//--- OBJECT WRITE END ---\n"));
        for block in [
            "new ScriptObject(MissionInfo) {",
            "new MissionArea(MissionArea) {",
            "new Sky(Sky) {",
            "new Sun() {",
        ] {
            assert!(m.contains(block), "{block}");
        }
        assert!(!m.contains("TerrainBlock"));
        assert_eq!(m.matches("new InteriorInstance()").count(), pkg.pieces.len());
        for (n, info) in pkg.pieces.iter().enumerate() {
            let o = DVec3::from_array(info.origin) / 32.0;
            assert_eq!(info.position, o.to_array());
            let block = format!(
                "   new InteriorInstance() {{\n      position = \"{} {} {}\";\n      rotation = \"1 0 0 0\";\n      scale = \"1 1 1\";\n      interiorFile = \"~/data/interiors/quarry/quarry_{n:02}.dif\";\n      showTerrainInside = \"0\";\n   }};\n",
                mission::exact(o.x),
                mission::exact(o.y),
                mission::exact(o.z)
            );
            assert!(m.contains(&block), "{block}\nnot in\n{m}");
        }
        assert!(m.contains("new SpawnSphere() {\n         position = \"32 -8 2\";"), "{m}");
        assert_eq!(m.matches('{').count(), m.matches('}').count());
    }

    #[test]
    fn too_many_planes_in_one_brush() {
        let mut level = grid_level(2);
        let sides: Vec<Side> = (0..64)
            .map(|i| {
                let a = i as f64 / 64.0 * std::f64::consts::TAU;
                let n = v(a.cos(), a.sin(), 0.0);
                let t = v(-a.sin(), a.cos(), 0.0);
                let p0 = n * 100.0;
                // (p2 - p0) x (p1 - p0) = n: p1 = p0 + Z, p2 = p0 + t (t x Z = n).
                Side { points: [p0, p0 + DVec3::Z, p0 + t], surface: Surface::Visible }
            })
            .collect();
        level.brushes.insert(1, Brush { sides, detail: true, source: BrushSource::Triangle(1) });
        assert_eq!(
            write_package(&level, &TorqueOptions::default()),
            Err(WriteError::BrushTooLarge { brush: 1, planes: 64, max: 63 })
        );
    }

    fn cubes(tops: &[f64]) -> Level {
        let mut level = grid_level(0);
        level.brushes.clear();
        for (i, &top) in tops.iter().enumerate() {
            let x = i as f64 * 32.0;
            let mut b = cube(
                v(x, 0.0, 0.0),
                v(x + 32.0, 32.0, top),
                true,
                BrushSource::Triangle(i as u32),
                Surface::Hidden,
            );
            b.sides[4].surface = Surface::Visible;
            level.brushes.push(b);
        }
        level
    }

    #[test]
    fn a_nearly_level_neighbour_takes_the_plane_map2dif_merges_it_into() {
        // The second cube's top is 0.001 map units (0.004 file units) higher: map2dif
        // would make it the first's plane, so it is written as that plane.
        let pkg = write_package(&cubes(&[16.0, 16.001, 16.0]), &TorqueOptions::default()).expect("writes");
        assert_eq!(pkg.pieces.len(), 1);
        let files = unzip(&pkg.zip);
        let map = piece(&files, &pkg.pieces[0]);
        let tops: Vec<[DVec3; 3]> = map.entities[1].brushes.iter().map(|b| b.sides[4].points).collect();
        assert_eq!(tops[1], tops[0]);
        // The third is level with the first: its own points, the same plane.
        assert!(tops[2].iter().all(|p| p.z == tops[0][0].z));
    }

    #[test]
    fn integer_profile_writes_whole_numbers_within_4096() {
        let level = grid_level(200);
        let o = TorqueOptions {
            profile: TorqueProfile::Integer,
            resolution: Some([8.0, 8.0, 4.0]),
            ..opts(1000)
        };
        let pkg = write_package(&level, &o).expect("writes");
        let files = unzip(&pkg.zip);
        for info in &pkg.pieces {
            assert_eq!(info.scale, [0.5, 0.5, 1.0]);
            assert_eq!(info.geometry_scale, 128.0);
            let map = piece(&files, info);
            for b in &map.entities[1].brushes {
                for s in &b.sides {
                    for p in &s.points {
                        assert_eq!(*p, p.round(), "{p}");
                        assert!(p.abs().max_element() <= 4096.0, "{p}");
                    }
                }
            }
        }
        // Placement: file / resolution + origin is the level's point.
        let info = &pkg.pieces[0];
        let map = piece(&files, info);
        let p = map.entities[1].brushes[0].sides[0].points[0];
        let q = p / DVec3::from_array(info.resolution) + DVec3::from_array(info.origin);
        let found = level
            .brushes
            .iter()
            .flat_map(|b| b.sides.iter())
            .flat_map(|s| s.points.iter())
            .any(|r| (*r - q).length() < 0.25);
        assert!(found, "{q}");
        assert!(pkg.mission.contains("scale = \"0.5 0.5 1\";"));
        assert_eq!(
            write_package(&level, &TorqueOptions { resolution: Some([3.0, 8.0, 8.0]), ..o }),
            Err(WriteError::Resolution(3.0))
        );
    }

    #[test]
    fn zip_reads_back_and_is_deterministic() {
        let level = grid_level(200);
        let a = write_package(&level, &opts(30)).expect("writes");
        let pool = rayon::ThreadPoolBuilder::new().num_threads(3).build().expect("pool");
        let b = pool.install(|| write_package(&level, &opts(30))).expect("writes");
        assert_eq!(a.zip, b.zip);
        assert_eq!(a, b);
        let files = unzip(&a.zip);
        let names: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
        let mut expected = vec!["quarry.mis".to_string()];
        expected.extend((0..a.pieces.len()).map(|n| format!("interiors/quarry/quarry_{n:02}.map")));
        expected.push("README.txt".into());
        assert_eq!(names, expected);
        assert_eq!(files[0].1, a.mission.as_bytes());
        let readme = String::from_utf8(files.last().expect("readme").1.clone()).expect("utf-8");
        assert!(readme.contains("map2dif quarry_00.map"));
        let mut archive = zip::ZipArchive::new(std::io::Cursor::new(&a.zip)).expect("zip");
        let f = archive.by_index(0).expect("entry");
        assert_eq!(f.last_modified(), Some(zip::DateTime::DEFAULT));
        assert_eq!(f.unix_mode().map(|m| m & 0o777), Some(0o644));
        // Deflated pieces: the same texts, smaller.
        let c = write_package(&level, &TorqueOptions { compression: Compression::Deflate, ..opts(30) })
            .expect("writes");
        assert_eq!(unzip(&c.zip), files);
        assert!(c.zip.len() < a.zip.len());
    }

    #[test]
    fn names_are_cleaned() {
        let level = grid_level(2);
        let o = TorqueOptions { name: "my pit/2024".into(), ..TorqueOptions::default() };
        let pkg = write_package(&level, &o).expect("writes");
        assert_eq!(pkg.pieces[0].file, "interiors/my_pit_2024/my_pit_2024_00.map");
        assert!(pkg.mission.contains("interiorFile = \"~/data/interiors/my_pit_2024/my_pit_2024_00.dif\";"));
    }

    /// Ad-hoc timing: `cargo test --release -p quarry-core --lib write::torque -- --ignored --nocapture`.
    #[test]
    #[ignore = "timing, run by hand in release"]
    fn timing_160k_brushes() {
        let level = crate::write::quake3::tests::many_brushes(160_000);
        let t = std::time::Instant::now();
        let pkg = write_package(&level, &TorqueOptions::default()).expect("writes");
        println!(
            "write_package: 160000 brushes, {} pieces, {} bytes zipped, {} skipped: {:.3} s",
            pkg.pieces.len(),
            pkg.zip.len(),
            pkg.skipped.len(),
            t.elapsed().as_secs_f64()
        );
    }
}
