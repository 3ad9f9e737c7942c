//! Torque package: the level split into Valve 220 `.map` pieces for `map2dif`, a
//! `.mis` mission placing them, and a README, in one deterministic `.zip`.
//!
//! Torque's `map2dif` takes at most [`MAX_BRUSH_PLANES`] planes a brush and
//! [`MAX_DIF_PLANES`] planes a `.dif`, so the brushes are split into pieces by a
//! recursive median split of their centres along the longest axis. Each piece is
//! written around its own local origin (its box centre, rounded to whole map units)
//! and placed back by an `InteriorInstance` at that origin / [`GEOMETRY_SCALE`].

use super::WriteError;
use super::num::{f64_string, push_f64};
use super::quake3::{push_key, push_points};
use crate::geom::{Aabb, DVec3, Plane};
use crate::solid::{Brush, Level, Surface};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::io::Write as _;
use zip::write::{PreparedZipFile, SimpleFileOptions};

/// Planes `map2dif` takes in one brush.
pub const MAX_BRUSH_PLANES: usize = 64;

/// Planes one `.dif` can hold.
pub const MAX_DIF_PLANES: usize = 32_767;

/// Map units per Torque world unit (the worldspawn's `geometry_scale`).
pub const GEOMETRY_SCALE: f64 = 32.0;

/// Torque's caulk: faces that are never drawn.
pub const NULL_TEXTURE: &str = "NULL";

/// Texture scale written on every side (as the Quake III writer's `0.5 0.5`).
const TEXTURE_SCALE: f64 = 0.5;

/// Texture offsets are kept modulo this many texels, so pieces stay aligned with
/// each other for every power-of-two texture up to this size.
const OFFSET_WRAP: f64 = 1024.0;

/// Options of the Torque package.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct TorqueOptions {
    /// Level name: base of every file name and the mission's name. Characters other
    /// than ASCII letters, digits, `_` and `-` become `_`.
    pub name: String,
    /// Torque texture of the surveyed surface (hidden and sky sides are `NULL`).
    pub texture: String,
    /// Most planes a piece may have; pieces are split until they fit. Values above
    /// [`MAX_DIF_PLANES`] are taken as [`MAX_DIF_PLANES`].
    pub max_planes_per_piece: usize,
    /// Game path of the interiors folder used in the mission's `interiorFile`.
    pub interior_path: String,
}

impl Default for TorqueOptions {
    fn default() -> Self {
        TorqueOptions {
            name: "quarry".into(),
            texture: "rock".into(),
            max_planes_per_piece: MAX_DIF_PLANES,
            interior_path: "~/data/interiors".into(),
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
}

/// One piece of the package.
#[derive(Clone, Debug, PartialEq)]
pub struct PieceInfo {
    /// Its `.map` path inside the zip, `interiors/<name>/<name>_NN.map`.
    pub file: String,
    /// Brushes in the piece.
    pub brushes: usize,
    /// Planes in the piece (brush sides: an upper bound of the `.dif`'s planes).
    pub planes: usize,
    /// Local origin in map units: the piece's brushes are written shifted by `-origin`
    /// and the piece is placed at `origin / GEOMETRY_SCALE` world units.
    pub origin: [f64; 3],
}

/// Split `level` into pieces and build the package.
///
/// # Errors
/// [`WriteError::BrushTooLarge`] when a brush has more than [`MAX_BRUSH_PLANES`]
/// planes (or more than `max_planes_per_piece`); [`WriteError::Archive`] if the zip
/// cannot be built.
pub fn write_package(level: &Level, opts: &TorqueOptions) -> Result<TorquePackage, WriteError> {
    let name = clean_name(&opts.name);
    let max_piece = opts.max_planes_per_piece.clamp(1, MAX_DIF_PLANES);
    let max_brush = MAX_BRUSH_PLANES.min(max_piece);
    if let Some((brush, b)) = level.brushes.iter().enumerate().find(|(_, b)| b.sides.len() > max_brush) {
        return Err(WriteError::BrushTooLarge { brush, planes: b.sides.len(), max: max_brush });
    }

    let boxes: Vec<Aabb> = level.brushes.par_iter().map(brush_box).collect();
    let centres: Vec<DVec3> = boxes.iter().map(Aabb::center).collect();
    let planes: Vec<usize> = level.brushes.iter().map(|b| b.sides.len()).collect();
    let mut order: Vec<usize> = (0..level.brushes.len()).collect();
    let mut groups = Vec::new();
    if !order.is_empty() {
        split(&mut order, &centres, &planes, max_piece, &mut groups);
    }

    // Two-digit piece numbers, more only when there are more than 100 pieces.
    let width = groups.len().saturating_sub(1).to_string().len().max(2);
    let texture = texture_token(&opts.texture);
    // Each piece is formatted and compressed on its own (in parallel); the zip is
    // then assembled in piece order, so the bytes do not depend on the thread count.
    let entry = entry_options();
    let pieces: Vec<(PieceInfo, PreparedZipFile)> = groups
        .par_iter()
        .enumerate()
        .map(|(n, group)| {
            let mut bb = Aabb::EMPTY;
            for &i in group {
                bb.extend(boxes[i].min);
                bb.extend(boxes[i].max);
            }
            let origin = bb.center().round();
            let map = piece_map(level, group, origin, &texture);
            let info = PieceInfo {
                file: format!("interiors/{name}/{}.map", piece_base(&name, n, width)),
                brushes: group.len(),
                planes: group.iter().map(|&i| planes[i]).sum(),
                origin: origin.to_array(),
            };
            let large = map.len() as u64 >= u64::from(u32::MAX);
            let file = PreparedZipFile::from_data(&info.file, entry.large_file(large), &map)
                .map_err(|e| WriteError::Archive(e.to_string()))?;
            Ok((info, file))
        })
        .collect::<Result<_, WriteError>>()?;
    let (infos, files): (Vec<PieceInfo>, Vec<PreparedZipFile>) = pieces.into_iter().unzip();

    let mission = mission(level, &name, opts, &infos, width);
    let readme = readme(&name, &texture, &infos, width);
    let zip = build_zip(&name, &mission, &readme, files).map_err(|e| WriteError::Archive(e.to_string()))?;
    Ok(TorquePackage { zip, mission, pieces: infos })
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

/// `<name>_NN` of piece `n`.
fn piece_base(name: &str, n: usize, width: usize) -> String {
    format!("{name}_{n:0width$}")
}

/// The box around a brush's corners (the points where three of its planes meet
/// inside all the others). Falls back to its side points for a brush whose planes
/// do not close (which a valid level does not have).
fn brush_box(b: &Brush) -> Aabb {
    let planes: Vec<Plane> = b.sides.iter().filter_map(|s| Plane::from_map_points(&s.points)).collect();
    let scale =
        b.sides.iter().flat_map(|s| s.points.iter()).fold(1.0_f64, |m, p| m.max(p.abs().max_element()));
    let eps = 1e-9 * scale + 1e-6;
    let mut bb = Aabb::EMPTY;
    let n = planes.len();
    for i in 0..n {
        for j in i + 1..n {
            for k in j + 1..n {
                if let Some(p) = Plane::intersect3(&planes[i], &planes[j], &planes[k])
                    && planes.iter().all(|pl| pl.distance(p) <= eps)
                {
                    bb.extend(p);
                }
            }
        }
    }
    if bb.is_empty() {
        bb = Aabb::from_points(b.sides.iter().flat_map(|s| s.points.iter()));
    }
    bb
}

/// Recursive median split of `idx` (brush indices) along the longest axis of their
/// centres until every group has at most `max` planes. Groups come out depth first
/// (lower half first), each sorted by brush index: deterministic.
fn split(idx: &mut [usize], centres: &[DVec3], planes: &[usize], max: usize, out: &mut Vec<Vec<usize>>) {
    let total: usize = idx.iter().map(|&i| planes[i]).sum();
    if total <= max || idx.len() <= 1 {
        let mut g = idx.to_vec();
        g.sort_unstable();
        out.push(g);
        return;
    }
    let size = Aabb::from_points(idx.iter().map(|&i| &centres[i])).size();
    let axis = if size.x >= size.y && size.x >= size.z {
        0
    } else if size.y >= size.z {
        1
    } else {
        2
    };
    let mid = idx.len() / 2;
    idx.select_nth_unstable_by(mid, |&a, &b| centres[a][axis].total_cmp(&centres[b][axis]).then(a.cmp(&b)));
    let (lo, hi) = idx.split_at_mut(mid);
    split(lo, centres, planes, max, out);
    split(hi, centres, planes, max, out);
}

/// The Quake base-axis table: for the axis most aligned with the normal, the
/// texture U and V axes (floor, ceiling, west, east, south, north walls).
const BASE_AXES: [[DVec3; 3]; 6] = [
    [DVec3::Z, DVec3::X, DVec3::NEG_Y],
    [DVec3::NEG_Z, DVec3::X, DVec3::NEG_Y],
    [DVec3::X, DVec3::Y, DVec3::NEG_Z],
    [DVec3::NEG_X, DVec3::Y, DVec3::NEG_Z],
    [DVec3::Y, DVec3::X, DVec3::NEG_Z],
    [DVec3::NEG_Y, DVec3::X, DVec3::NEG_Z],
];

/// Texture U and V axes of a side with plane normal `normal` (first best wins).
pub fn texture_axes(normal: DVec3) -> (DVec3, DVec3) {
    let mut best = 0;
    let mut best_dot = f64::NEG_INFINITY;
    for (i, a) in BASE_AXES.iter().enumerate() {
        let d = normal.dot(a[0]);
        if d > best_dot {
            best_dot = d;
            best = i;
        }
    }
    (BASE_AXES[best][1], BASE_AXES[best][2])
}

/// Texture offset keeping the texture where it was before the shift by `-origin`:
/// `s = p.U / scale + off` must not change when `p` loses `origin`.
fn texture_offset(axis: DVec3, origin: DVec3) -> f64 {
    let off = (axis.dot(origin) / TEXTURE_SCALE).rem_euclid(OFFSET_WRAP);
    // Whole map-unit origins and axis-aligned U/V give whole texel offsets.
    if off == 0.0 { 0.0 } else { off }
}

/// The worldspawn keys `map2dif` expects, in order, after `classname`.
const WORLDSPAWN_KEYS: [(&str, &str); 7] = [
    ("detail_number", "0"),
    ("min_pixels", "250"),
    ("geometry_scale", "32.0"),
    ("light_geometry_scale", "32.0"),
    ("ambient_color", "0 0 0"),
    ("emergency_ambient_color", "0 0 0"),
    ("mapversion", "220"),
];

/// One piece as Valve 220 `.map` text (no comments: `classname` comes first).
fn piece_map(level: &Level, group: &[usize], origin: DVec3, texture: &str) -> Vec<u8> {
    let sides: usize = group.iter().map(|&i| level.brushes[i].sides.len()).sum();
    let mut out = Vec::with_capacity(512 + sides * 180 + group.len() * 4);
    out.extend_from_slice(b"{\n");
    push_key(&mut out, "classname", "worldspawn");
    for (k, v) in WORLDSPAWN_KEYS {
        push_key(&mut out, k, v);
    }
    for &i in group {
        out.extend_from_slice(b"{\n");
        for s in &level.brushes[i].sides {
            push_points(&mut out, &s.points, origin);
            out.push(b' ');
            out.extend_from_slice(match s.surface {
                Surface::Visible => texture.as_bytes(),
                Surface::Hidden | Surface::Sky => NULL_TEXTURE.as_bytes(),
            });
            let normal = Plane::from_map_points(&s.points).map_or(DVec3::Z, |p| p.normal);
            let (u, v) = texture_axes(normal);
            for axis in [u, v] {
                out.extend_from_slice(b" [ ");
                for c in axis.to_array() {
                    push_f64(&mut out, c);
                    out.push(b' ');
                }
                push_f64(&mut out, texture_offset(axis, origin));
                out.extend_from_slice(b" ]");
            }
            out.extend_from_slice(b" 0 ");
            push_f64(&mut out, TEXTURE_SCALE);
            out.push(b' ');
            push_f64(&mut out, TEXTURE_SCALE);
            out.push(b'\n');
        }
        out.extend_from_slice(b"}\n");
    }
    out.extend_from_slice(b"}\n");
    out
}

/// A TorqueScript string literal's contents.
fn ts_escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '"' => o.push_str("\\\""),
            '\\' => o.push_str("\\\\"),
            '\n' | '\r' | '\t' => o.push(' '),
            c => o.push(c),
        }
    }
    o
}

/// Exact decimal of a world coordinate (piece origins are whole map units, so
/// `origin / 32` is an exact binary fraction; Rust's shortest round-trip form is the
/// same on every target).
fn exact(v: f64) -> String {
    if v == 0.0 { "0".into() } else { format!("{v}") }
}

fn world3(p: DVec3) -> String {
    let w = p / GEOMETRY_SCALE;
    format!("{} {} {}", f64_string(w.x), f64_string(w.y), f64_string(w.z))
}

/// `x y z` of an entity's `origin` key, in map units.
fn entity_origin(keys: &[(String, String)]) -> Option<DVec3> {
    let (_, v) = keys.iter().find(|(k, _)| k == "origin")?;
    let mut it = v.split_whitespace().map(str::parse::<f64>);
    let p = DVec3::new(it.next()?.ok()?, it.next()?.ok()?, it.next()?.ok()?);
    (it.next().is_none() && p.is_finite()).then_some(p)
}

/// The `.mis` mission text.
fn mission(level: &Level, name: &str, opts: &TorqueOptions, pieces: &[PieceInfo], width: usize) -> String {
    let mut bounds = level.bounds;
    if bounds.is_empty() || !bounds.min.is_finite() || !bounds.max.is_finite() {
        bounds = Aabb::from_points(&[DVec3::ZERO]);
    }
    let wmin = bounds.min / GEOMETRY_SCALE;
    let wmax = bounds.max / GEOMETRY_SCALE;
    let margin = 16.0;
    let ax = (wmin.x - margin).floor();
    let ay = (wmin.y - margin).floor();
    let aw = (wmax.x + margin).ceil() - ax;
    let ah = (wmax.y + margin).ceil() - ay;
    let extent = (wmax - wmin).length();
    let visible = (extent * 1.5).clamp(500.0, 4000.0).round();
    let fog = (visible * 0.6).round();
    let ceiling = (wmax.z + margin).ceil();
    let interior_path = ts_escape(opts.interior_path.trim_end_matches('/'));

    let mut s = String::with_capacity(2048 + pieces.len() * 256);
    // `write!` into a String cannot fail.
    let _ = write!(
        s,
        "//--- OBJECT WRITE BEGIN ---\n\
         new SimGroup(MissionGroup) {{\n\
         \n   new ScriptObject(MissionInfo) {{\n\
         \x20     name = \"{name}\";\n\
         \x20     desc0 = \"Quarry level: {b} brushes in {p} interior pieces, made from survey data.\";\n\
         \x20  }};\n\
         \x20  new MissionArea(MissionArea) {{\n\
         \x20     area = \"{ax} {ay} {aw} {ah}\";\n\
         \x20     flightCeiling = \"{ceiling}\";\n\
         \x20     flightCeilingRange = \"20\";\n\
         \x20     locked = \"true\";\n\
         \x20  }};\n\
         \x20  new Sky(Sky) {{\n\
         \x20     position = \"0 0 0\";\n\
         \x20     rotation = \"1 0 0 0\";\n\
         \x20     scale = \"1 1 1\";\n\
         \x20     materialList = \"~/data/skies/sky_day.dml\";\n\
         \x20     cloudHeightPer[0] = \"0.349971\";\n\
         \x20     cloudHeightPer[1] = \"0.3\";\n\
         \x20     cloudHeightPer[2] = \"0.199973\";\n\
         \x20     cloudSpeed1 = \"0.0005\";\n\
         \x20     cloudSpeed2 = \"0.001\";\n\
         \x20     cloudSpeed3 = \"0.0003\";\n\
         \x20     visibleDistance = \"{visible}\";\n\
         \x20     fogDistance = \"{fog}\";\n\
         \x20     fogColor = \"0.6 0.6 0.6 1\";\n\
         \x20     fogStorm1 = \"0\";\n\
         \x20     fogStorm2 = \"0\";\n\
         \x20     fogStorm3 = \"0\";\n\
         \x20     fogVolume1 = \"0 0 0\";\n\
         \x20     fogVolume2 = \"0 0 0\";\n\
         \x20     fogVolume3 = \"0 0 0\";\n\
         \x20     windVelocity = \"1 0 0\";\n\
         \x20     SkySolidColor = \"0.6 0.6 0.6 1\";\n\
         \x20     useSkyTextures = \"1\";\n\
         \x20     renderBottomTexture = \"0\";\n\
         \x20     noRenderBans = \"0\";\n\
         \x20  }};\n\
         \x20  new Sun() {{\n\
         \x20     direction = \"0.57735 0.57735 -0.57735\";\n\
         \x20     color = \"0.7 0.7 0.7 1\";\n\
         \x20     ambient = \"0.4 0.4 0.4 1\";\n\
         \x20  }};\n",
        b = level.brushes.len(),
        p = pieces.len(),
    );
    for (n, info) in pieces.iter().enumerate() {
        let o = DVec3::from_array(info.origin) / GEOMETRY_SCALE;
        let _ = write!(
            s,
            "   new InteriorInstance() {{\n\
             \x20     position = \"{} {} {}\";\n\
             \x20     rotation = \"1 0 0 0\";\n\
             \x20     scale = \"1 1 1\";\n\
             \x20     interiorFile = \"{interior_path}/{name}/{}.dif\";\n\
             \x20     showTerrainInside = \"0\";\n\
             \x20  }};\n",
            exact(o.x),
            exact(o.y),
            exact(o.z),
            piece_base(name, n, width),
        );
    }
    let spawns: Vec<DVec3> = level
        .entities
        .iter()
        .filter(|e| e.classname == "info_player_start")
        .filter_map(|e| entity_origin(&e.keys))
        .collect();
    if !spawns.is_empty() {
        s.push_str("   new SimGroup(PlayerDropPoints) {\n");
        for p in spawns {
            let _ = write!(
                s,
                "      new SpawnSphere() {{\n\
                 \x20        position = \"{}\";\n\
                 \x20        rotation = \"1 0 0 0\";\n\
                 \x20        scale = \"1 1 1\";\n\
                 \x20        dataBlock = \"SpawnSphereMarker\";\n\
                 \x20        radius = \"1\";\n\
                 \x20        sphereWeight = \"1\";\n\
                 \x20        indoorWeight = \"1\";\n\
                 \x20        outdoorWeight = \"1\";\n\
                 \x20     }};\n",
                world3(p),
            );
        }
        s.push_str("   };\n");
    }
    let lights = level.entities.iter().filter(|e| e.classname == "light").count();
    if lights > 0 {
        let _ = writeln!(
            s,
            "   // The level's Quake III `light` entities ({lights}) are left out: the pieces \
             are lit by the Sun and the interiors' ambient colour."
        );
    }
    s.push_str("};\n//--- OBJECT WRITE END ---\n");
    s
}

fn readme(name: &str, texture: &str, pieces: &[PieceInfo], width: usize) -> String {
    let mut s = String::with_capacity(2048);
    let _ = write!(
        s,
        "Quarry level \"{name}\" for the Torque Game Engine\r\n\
         ==============================================\r\n\r\n\
         {name}.mis                 the mission (copy it to <game>/data/missions/)\r\n\
         interiors/{name}/          the interior pieces as Valve 220 .map files ({n})\r\n\r\n\
         The level is split into pieces of at most {MAX_DIF_PLANES} planes (one .dif each).\r\n\
         Build every piece with map2dif, which reads Valve 220 maps:\r\n\r\n\
         \x20   cd interiors/{name}\r\n",
        n = pieces.len(),
    );
    for n in 0..pieces.len() {
        let _ = write!(s, "    map2dif {}.map\r\n", piece_base(name, n, width));
    }
    let _ = write!(
        s,
        "\r\nthen put the .dif files in the interiors folder the mission names,\r\n\
         <game>/data/interiors/{name}/ (the mission uses ~/data/interiors/{name}/{name}_NN.dif).\r\n\
         The textures are \"{tex}\" for the rock and NULL for faces that are never seen;\r\n\
         put a {tex} texture (e.g. {tex}.png) next to the .dif files or in a texture path.\r\n\r\n\
         Units: geometry_scale 32, i.e. 32 map units = 1 Torque world unit. Each piece is\r\n\
         written around its own origin and placed by an InteriorInstance at origin / 32.\r\n",
        tex = texture,
    );
    s
}

/// Options of every zip entry: deflate level 4, 1980-01-01 00:00, `rw-r--r--`, made by Unix
/// (whatever the host), so the archive's bytes are the same everywhere.
fn entry_options() -> SimpleFileOptions {
    SimpleFileOptions::DEFAULT
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::DEFAULT)
        .unix_permissions(0o644)
        .system(zip::System::Unix)
        // Level 4 compresses this text as well as the default 6 in about half the time.
        .compression_level(Some(4))
}

fn build_zip(
    name: &str,
    mission: &str,
    readme: &str,
    pieces: Vec<PreparedZipFile>,
) -> zip::result::ZipResult<Vec<u8>> {
    let options = entry_options();
    let mut zw = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    zw.start_file(format!("{name}.mis"), options)?;
    zw.write_all(mission.as_bytes())?;
    zw.add_prepared_files(pieces)?;
    zw.start_file("README.txt", options)?;
    zw.write_all(readme.as_bytes())?;
    Ok(zw.finish()?.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solid::{BrushSource, Entity, MapUnits, Side};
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
        let mut bounds = Aabb::EMPTY;
        for b in &brushes {
            bounds.extend(brush_box(b).min);
            bounds.extend(brush_box(b).max);
        }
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
            bounds,
        }
    }

    fn opts(max: usize) -> TorqueOptions {
        TorqueOptions { max_planes_per_piece: max, ..TorqueOptions::default() }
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

    #[test]
    fn splits_into_pieces_within_the_limit() {
        let level = grid_level(200);
        let pkg = write_package(&level, &opts(300)).expect("writes");
        assert!(pkg.pieces.len() >= 5, "{} pieces", pkg.pieces.len());
        let files = unzip(&pkg.zip);
        let mut seen = vec![0usize; level.brushes.len()];
        for (n, info) in pkg.pieces.iter().enumerate() {
            assert!(info.planes <= 300, "piece {n}: {} planes", info.planes);
            assert_eq!(info.file, format!("interiors/quarry/quarry_{n:02}.map"));
            let (_, bytes) = files.iter().find(|(f, _)| *f == info.file).expect("piece in zip");
            let map = parse_map(std::str::from_utf8(bytes).expect("utf-8")).expect("parses");
            assert_eq!(map.entities.len(), 1);
            let world = &map.entities[0];
            assert_eq!(world.keys[0], ("classname".into(), "worldspawn".into()));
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
            assert_eq!(world.get("mapversion"), Some("220"));
            assert_eq!(world.brushes.len(), info.brushes);
            let sides: usize = world.brushes.iter().map(|b| b.sides.len()).sum();
            assert_eq!(sides, info.planes);
            // Find every brush of the piece in the level (shifted back by the origin).
            let o = DVec3::from_array(info.origin);
            assert_eq!(o, o.round());
            for pb in &world.brushes {
                let found = level.brushes.iter().position(|b| {
                    b.sides.len() == pb.sides.len()
                        && b.sides.iter().zip(&pb.sides).all(|(s, ps)| {
                            s.points.iter().zip(&ps.points).all(|(p, q)| (*p - (*q + o)).length() < 1e-3)
                        })
                });
                let i = found.expect("brush of the level");
                seen[i] += 1;
                for (s, ps) in level.brushes[i].sides.iter().zip(&pb.sides) {
                    let expected = match s.surface {
                        Surface::Visible => "rock",
                        Surface::Hidden | Surface::Sky => "NULL",
                    };
                    assert_eq!(ps.texture, expected);
                    assert_eq!(ps.numbers.len(), 11);
                    // Outward normals survive the shift.
                    let a = Plane::from_map_points(&s.points).expect("plane").normal;
                    let b = ps.plane().expect("plane").normal;
                    assert!((a - b).length() < 1e-9);
                }
            }
        }
        assert!(seen.iter().all(|&c| c == 1), "every brush exactly once: {seen:?}");
        assert_eq!(pkg.pieces.iter().map(|p| p.brushes).sum::<usize>(), level.brushes.len());
    }

    #[test]
    fn hidden_sides_are_null() {
        let level = grid_level(3);
        let pkg = write_package(&level, &TorqueOptions::default()).expect("writes");
        assert_eq!(pkg.pieces.len(), 1);
        let files = unzip(&pkg.zip);
        let (_, bytes) = files.iter().find(|(f, _)| f == "interiors/quarry/quarry_00.map").expect("piece");
        let map = parse_map(std::str::from_utf8(bytes).expect("utf-8")).expect("parses");
        let tex: Vec<&str> = map.entities[0].brushes[0].sides.iter().map(|s| s.texture.as_str()).collect();
        assert_eq!(tex, ["NULL", "NULL", "NULL", "NULL", "rock", "NULL"]);
        // The hull's sky side is NULL too.
        let hull = map.entities[0].brushes.last().expect("hull");
        assert!(hull.sides.iter().all(|s| s.texture == "NULL"));
    }

    #[test]
    fn mission_places_every_piece() {
        let level = grid_level(200);
        let pkg = write_package(&level, &opts(300)).expect("writes");
        let m = &pkg.mission;
        assert!(m.starts_with("//--- OBJECT WRITE BEGIN ---\nnew SimGroup(MissionGroup) {\n"));
        assert!(m.ends_with("};\n//--- OBJECT WRITE END ---\n"));
        assert!(m.contains("new ScriptObject(MissionInfo) {"));
        assert!(m.contains("new MissionArea(MissionArea) {"));
        assert!(m.contains("new Sky(Sky) {"));
        assert!(m.contains("new Sun() {"));
        assert_eq!(m.matches("new InteriorInstance()").count(), pkg.pieces.len());
        for (n, info) in pkg.pieces.iter().enumerate() {
            let o = DVec3::from_array(info.origin) / 32.0;
            let block = format!(
                "   new InteriorInstance() {{\n      position = \"{} {} {}\";\n      rotation = \"1 0 0 0\";\n      scale = \"1 1 1\";\n      interiorFile = \"~/data/interiors/quarry/quarry_{n:02}.dif\";\n      showTerrainInside = \"0\";\n   }};\n",
                exact(o.x),
                exact(o.y),
                exact(o.z)
            );
            assert!(m.contains(&block), "{block}\nnot in\n{m}");
        }
        assert!(m.contains("new SpawnSphere() {\n         position = \"32 -8 2\";"), "{m}");
        // Braces balance.
        assert_eq!(m.matches('{').count(), m.matches('}').count());
    }

    #[test]
    fn texture_axes_follow_the_base_table() {
        assert_eq!(texture_axes(DVec3::Z), (DVec3::X, DVec3::NEG_Y));
        assert_eq!(texture_axes(DVec3::NEG_Z), (DVec3::X, DVec3::NEG_Y));
        assert_eq!(texture_axes(DVec3::X), (DVec3::Y, DVec3::NEG_Z));
        assert_eq!(texture_axes(DVec3::NEG_X), (DVec3::Y, DVec3::NEG_Z));
        assert_eq!(texture_axes(DVec3::Y), (DVec3::X, DVec3::NEG_Z));
        assert_eq!(texture_axes(v(0.1, -0.9, 0.3).normalize()), (DVec3::X, DVec3::NEG_Z));
        // A 45-degree tie goes to the first axis of the table (floor before walls).
        assert_eq!(texture_axes(v(1.0, 0.0, 1.0).normalize()), (DVec3::X, DVec3::NEG_Y));
    }

    #[test]
    fn too_many_planes_in_one_brush() {
        let mut level = grid_level(2);
        let sides: Vec<Side> = (0..65)
            .map(|i| {
                let a = i as f64 / 65.0 * std::f64::consts::TAU;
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
            Err(WriteError::BrushTooLarge { brush: 1, planes: 65, max: 64 })
        );
    }

    #[test]
    fn zip_reads_back_and_is_deterministic() {
        let level = grid_level(200);
        let a = write_package(&level, &opts(300)).expect("writes");
        let pool = rayon::ThreadPoolBuilder::new().num_threads(3).build().expect("pool");
        let b = pool.install(|| write_package(&level, &opts(300))).expect("writes");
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
    }

    #[test]
    fn pieces_keep_textures_aligned() {
        // An offset of O.U / 0.5 texels (mod 1024) keeps s = p.U / 0.5 + off unchanged.
        let o = v(1000.0, -37.0, 5.0);
        let off = texture_offset(DVec3::X, o);
        assert_eq!(off, (2000.0_f64).rem_euclid(1024.0));
        assert_eq!(texture_offset(DVec3::NEG_Y, o), 74.0);
        assert_eq!(texture_offset(DVec3::NEG_Z, o), 1014.0);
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
            "write_package: 160000 brushes, {} pieces, {} bytes zipped: {:.3} s",
            pkg.pieces.len(),
            pkg.zip.len(),
            t.elapsed().as_secs_f64()
        );
        assert!(pkg.pieces.iter().all(|p| p.planes <= MAX_DIF_PLANES));
    }
}
