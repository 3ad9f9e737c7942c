//! Every Torque piece Quarry writes, checked against an independent model of map2dif's
//! rules (`tests/map2dif`): plane merging, windings, welding, lightmaps, zones.

#![allow(clippy::unwrap_used)] // test helpers: a failure should stop the test

mod common;
mod map2dif;

use common::data;
use quarry_core::DVec3;
use quarry_core::geom::{Aabb, Plane};
use quarry_core::pipeline::{ConvertOptions, Input, Products, convert};

/// The page's and the CLI's options: brush reduction on (`tolerance` auto), so the
/// levels hold merged polygon brushes beside the prisms.
fn default_options() -> ConvertOptions {
    ConvertOptions::default()
}

/// The thesis's one prism a face (`tolerance: none`).
fn prism_options() -> ConvertOptions {
    let mut o = ConvertOptions::default();
    o.tolerance = quarry_core::reconstruct::Tolerance::None;
    o
}
use quarry_core::solid::{BrushSource, SideChoice};
use quarry_core::solid::{Surface, brush_vertices};
use std::collections::HashMap;
use std::io::Read as _;

fn pieces(zip: &[u8]) -> Vec<(String, String)> {
    let mut a = zip::ZipArchive::new(std::io::Cursor::new(zip)).unwrap();
    let mut out = Vec::new();
    for i in 0..a.len() {
        let mut f = a.by_index(i).unwrap();
        let name = f.name().unwrap().to_string();
        if name.ends_with(".map") {
            let mut s = String::new();
            f.read_to_string(&mut s).unwrap();
            out.push((name, s));
        }
    }
    out
}

fn explore(rel: &str, opts: &ConvertOptions) {
    let Some(bytes) = data(rel) else { return };
    let inputs = with_strings(rel, bytes);
    let p: Products = match convert(&inputs, opts, &mut quarry_core::NoProgress) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("{rel}: {e}");
            return;
        }
    };
    let zip = p.torque_zip.clone().unwrap();
    if let Ok(dir) = std::env::var("EXPLORE_DUMP") {
        std::fs::write(format!("{dir}/{}.zip", rel.replace('/', "_")), &zip).unwrap();
    }
    let pkg = quarry_core::write::torque::write_package(
        &p.level,
        &quarry_core::write::torque::TorqueOptions::default(),
    )
    .unwrap();
    let groups = pkg.pieces.iter().map(|p| p.group).max().map_or(0, |g| g + 1);
    let layers = pkg.pieces.iter().map(|p| p.layer).max().map_or(0, |g| g + 1);
    let mut flaws = std::collections::BTreeMap::new();
    for (_, f) in &pkg.skipped {
        *flaws.entry(format!("{f:?}")).or_insert(0) += 1;
    }
    eprintln!(
        "{rel}: {} brushes, {} pieces in {groups} groups (up to {layers} layers), skipped {flaws:?}",
        p.level.brushes.len(),
        pkg.pieces.len()
    );
    for w in &p.warnings {
        eprintln!("warning: {w}");
    }
    let mut total = 0;
    for (name, text) in pieces(&zip) {
        let r = map2dif::check_piece(&text).unwrap();
        total += r.violations.len();
        for v in r.violations.iter().filter(|v| !matches!(v, map2dif::Violation::Structural { .. })).take(12)
        {
            eprintln!("  {v}");
        }
        let mut kinds = std::collections::BTreeMap::new();
        for v in &r.violations {
            let k = format!("{v:?}");
            let k = k.split([' ', '{']).next().unwrap().to_string();
            *kinds.entry(k).or_insert(0) += 1;
        }
        eprintln!(
            "{rel} {name}: {} brushes, {} planes, {} same-merges, {} same-apart, max coord {:.0}: {kinds:?}\n{}",
            r.brushes,
            r.planes,
            r.same_plane_merges,
            r.same_plane_kept_apart,
            r.max_coordinate,
            r.summary(0)
        );
    }
    eprintln!("{rel}: {total} violations");
}

/// A corpus level and its Torque package, checked piece by piece: map2dif's rules
/// (no violation at all), NULL on every hidden side, the visible sides textured, and
/// the mission placing every piece so that it lands on the level's own points.
struct Checked {
    pieces: usize,
    brushes: usize,
    drawn: usize,
    /// The level's merged polygon brushes (`BrushSource::Polygon`), Torque pieces' too.
    polygons: usize,
}

fn check_level(rel: &str, side: SideChoice, closed: bool) -> Option<Checked> {
    let mut opts = default_options();
    opts.side = side;
    check_with(rel, opts, Some(closed))
}

fn check_with(rel: &str, opts: ConvertOptions, closed: Option<bool>) -> Option<Checked> {
    let bytes = data(rel)?;
    let name = rel.rsplit('/').next().unwrap().to_string();
    Some(check_inputs(rel, &[Input::new(name, bytes)], opts, closed))
}

fn check_inputs(rel: &str, inputs: &[Input], opts: ConvertOptions, closed: Option<bool>) -> Checked {
    let p = convert(inputs, &opts, &mut quarry_core::NoProgress).unwrap();
    if let Some(closed) = closed {
        assert_eq!(p.stats.intruded, !closed, "{rel}: an open pit is intruded, a closed surface extruded");
    }
    let zip = p.torque_zip.as_ref().unwrap();
    let files = pieces(zip);
    assert_eq!(files.len(), p.stats.torque_pieces, "{rel}");
    assert!(!files.is_empty(), "{rel}: no piece");

    // The level's side points (map units), to find the pieces' points among them.
    let cell = 1.0 / 64.0;
    let key =
        |q: DVec3| [(q.x / cell).floor() as i64, (q.y / cell).floor() as i64, (q.z / cell).floor() as i64];
    let mut level_points: HashMap<[i64; 3], Vec<DVec3>> = HashMap::new();
    let mut visible = 0;
    for b in p.level.brushes.iter().filter(|b| b.source.is_surface()) {
        visible += b.sides.iter().filter(|s| s.surface == Surface::Visible).count();
        for q in brush_vertices(b) {
            level_points.entry(key(q)).or_default().push(q);
        }
    }
    // The level's prisms as planes, binned by their boxes.
    let prisms: Vec<(Vec<Plane>, Vec<DVec3>)> = p
        .level
        .brushes
        .iter()
        .filter(|b| b.source.is_surface())
        .map(|b| {
            (b.sides.iter().filter_map(|s| Plane::from_map_points(&s.points)).collect(), brush_vertices(b))
        })
        .collect();
    let mut sizes: Vec<f64> =
        prisms.iter().map(|(_, v)| Aabb::from_points(v.iter()).size().max_element()).collect();
    sizes.sort_by(f64::total_cmp);
    let bin = sizes[sizes.len() / 2].max(1.0);
    let bin_key = |q: DVec3| (q / bin).floor().as_i64vec3().to_array();
    let mut bins: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
    for (i, (_, v)) in prisms.iter().enumerate() {
        let bb = Aabb::from_points(v.iter());
        let (lo, hi) = (bin_key(bb.min), bin_key(bb.max));
        for x in lo[0]..=hi[0] {
            for y in lo[1]..=hi[1] {
                for z in lo[2]..=hi[2] {
                    bins.entry([x, y, z]).or_default().push(i as u32);
                }
            }
        }
    }
    // Snapped faces move by up to 1/16 map unit.
    let outside = |q: DVec3| {
        let k = bin_key(q);
        let mut best = f64::INFINITY;
        for d in [-1, 0, 1] {
            for e in [-1, 0, 1] {
                for f in [-1, 0, 1] {
                    for &i in bins.get(&[k[0] + d, k[1] + e, k[2] + f]).map_or(&[][..], Vec::as_slice) {
                        let out =
                            prisms[i as usize].0.iter().map(|pl| pl.distance(q)).fold(f64::MIN, f64::max);
                        best = best.min(out);
                    }
                }
            }
        }
        best
    };
    let near_level = |q: DVec3| {
        let k = key(q);
        (-1..=1).any(|dx| {
            (-1..=1).any(|dy| {
                (-1..=1).any(|dz| {
                    level_points
                        .get(&[k[0] + dx, k[1] + dy, k[2] + dz])
                        .is_some_and(|v| v.iter().any(|l| l.distance(q) < 2e-3))
                })
            })
        })
    };

    let mission = read_entry(zip, "quarry.mis");
    let placed = instances(&mission);
    assert_eq!(placed.len(), files.len(), "{rel}: one InteriorInstance a piece");
    let (mut brushes, mut drawn, mut matched, mut points, mut worst) = (0, 0, 0, 0, 0.0_f64);
    for ((file, text), inst) in files.iter().zip(&placed) {
        let base = file.rsplit('/').next().unwrap().trim_end_matches(".map");
        assert_eq!(inst.file, format!("~/data/interiors/quarry/{base}.dif"), "{rel}: pieces in file order");
        let r = map2dif::check_piece(text).unwrap();
        assert!(r.violations.is_empty(), "{rel} {file}: {}", r.summary(12));
        assert!(r.planes <= map2dif::MAX_PLANES && r.brushes == r.detail, "{rel} {file}");
        // Valve 220 by default (the checker refuses any other side).
        assert!(text.contains("\"mapversion\" \"220\""), "{rel} {file}");
        let other: Vec<&String> = r.textures.keys().filter(|t| *t != "NULL" && *t != "rock").collect();
        assert!(other.is_empty(), "{rel} {file}: textures {other:?}");
        brushes += r.brushes;
        drawn += r.textures.get("rock").copied().unwrap_or(0);
        // A prism is one visible side on three or more hidden (NULL) ones.
        assert!(
            r.textures.get("NULL").copied().unwrap_or(0) >= 3 * r.brushes,
            "{rel} {file}: {:?}",
            r.textures
        );
        // The mission's placement: world = position + scale * file / geometry_scale,
        // and 32 map units a world unit give the level's map point back.
        for c in &r.corners {
            let q = (inst.position + inst.scale * *c / r.geometry_scale) * 32.0;
            worst = worst.max(outside(q));
            matched += usize::from(near_level(q));
            points += 1;
        }
        // The drawn surface is the level's: its corners move by at most the 1/16 map
        // unit of a snap onto the plane map2dif merges a side into.
        for (c, (b, s)) in r.drawn_corners.iter().zip(&r.drawn_sides) {
            let q = (inst.position + inst.scale * *c / r.geometry_scale) * 32.0;
            let out = outside(q);
            assert!(
                out <= 0.07,
                "{rel} {file}: drawn corner {c} of brush {b} side {s} lands at {q}, {out} off the level's prisms"
            );
        }
    }
    // Most corners are the level's very corners (not those of sides snapped onto the
    // plane map2dif merges them into, of hidden sides turned off one, or of the cuts of
    // wide brushes).
    assert!(
        matched as f64 >= 0.5 * points as f64,
        "{rel}: {matched} of {points} corners on the level's points"
    );
    // Every visible side is drawn (a wide one cut into parts, more than once) but those
    // of the brushes left out.
    let skipped = p.stats.torque_skipped;
    assert!(
        drawn + skipped >= visible,
        "{rel}: {drawn} drawn sides of {visible} visible, {skipped} left out"
    );
    assert!(skipped * 200 <= visible, "{rel}: {skipped} of {visible} left out");
    eprintln!(
        "{rel}: {} pieces, {brushes} brushes, {drawn} drawn faces of {visible}, {matched} of {points} corners placed on the level's, hidden ones up to {worst:.3} off",
        files.len()
    );
    let polygons = p.level.brushes.iter().filter(|b| matches!(b.source, BrushSource::Polygon(_))).count();
    eprintln!("{rel}: {polygons} polygon brushes");
    Checked { pieces: files.len(), brushes, drawn, polygons }
}

fn read_entry(zip: &[u8], name: &str) -> String {
    let mut a = zip::ZipArchive::new(std::io::Cursor::new(zip)).unwrap();
    let mut s = String::new();
    a.by_name(name).unwrap().read_to_string(&mut s).unwrap();
    s
}

/// An `InteriorInstance` of the mission.
struct Instance {
    position: DVec3,
    scale: DVec3,
    file: String,
}

fn instances(mission: &str) -> Vec<Instance> {
    let vec3 = |block: &str, key: &str| {
        let v = field(block, key);
        let n: Vec<f64> = v.split_whitespace().map(|x| x.parse().unwrap()).collect();
        assert_eq!(n.len(), 3, "{key} = {v}");
        DVec3::new(n[0], n[1], n[2])
    };
    mission
        .split("new InteriorInstance() {")
        .skip(1)
        .map(|block| {
            let block = &block[..block.find("};").unwrap()];
            assert_eq!(field(block, "rotation"), "1 0 0 0");
            Instance {
                position: vec3(block, "position"),
                scale: vec3(block, "scale"),
                file: field(block, "interiorFile").to_string(),
            }
        })
        .collect()
}

fn field<'a>(block: &'a str, key: &str) -> &'a str {
    let at = block.find(&format!("{key} = \"")).unwrap() + key.len() + 4;
    &block[at..at + block[at..].find('"').unwrap()]
}

#[test]
fn open_pits_keep_map2dif_rules_and_the_mission_places_every_piece() {
    for rel in [
        "dxf/kirra_pitshell_3dface_r2000.dxf",
        "mesh/kirra_pitshell_cloudcompare.obj",
        "dxf/kirra_pitshell_contours_r12.dxf",
    ] {
        let Some(c) = check_level(rel, SideChoice::Auto, false) else { return };
        assert!(c.brushes > 0 && c.drawn > 0 && c.pieces >= 1);
        // The default tolerance merges the pit's benches into polygon brushes.
        assert!(c.polygons > 0, "{rel}: no polygon brush");
    }
}

#[test]
fn closed_surfaces_keep_map2dif_rules_and_the_mission_places_every_piece() {
    for (rel, side) in [
        ("dxf/jscad_sphere_r12_3dface.dxf", SideChoice::Auto),
        // The AutoCAD MESH of issue 11, extruded as there.
        ("dxf/ezdxf_uncommon_mesh_polyface_r2018.dxf", SideChoice::Extrude),
    ] {
        let Some(c) = check_level(rel, side, true) else { return };
        assert!(c.brushes > 0 && c.drawn > 0);
    }
}

/// The demo mine (`quarry demo --shape tunnels`: three levels, a shaft, ramps), a closed
/// underground surface reconstructed from its points alone (the method left to auto):
/// extruded with the inside open, its pieces keep map2dif's rules and the mission places
/// them, with the default options as the page and the CLI run it.
#[test]
fn the_underground_tunnels_keep_map2dif_rules_and_the_mission_places_every_piece() {
    use quarry_core::demo::{TunnelOptions, tunnel_points};
    let t = tunnel_points(&TunnelOptions::with_points(6_813));
    let inputs = [Input::new("tunnels.xyz", t.to_xyz())];
    let c = check_inputs("demo tunnels", &inputs, default_options(), Some(true));
    assert!(c.brushes > 0 && c.drawn > 0 && c.pieces >= 1);
}

/// The early-Torque profile (thesis 4.6) on an open pit and a closed surface: every
/// coordinate a whole number within +-4096 of its piece's origin, and every piece keeps
/// map2dif's rules on those rounded points.
#[test]
fn the_integer_profile_keeps_map2dif_rules_open_and_closed() {
    for rel in ["dxf/kirra_pitshell_3dface_r2000.dxf", "dxf/jscad_sphere_r12_3dface.dxf"] {
        let Some(bytes) = data(rel) else { return };
        let mut opts = default_options();
        opts.torque_profile = quarry_core::write::torque::TorqueProfile::Integer;
        let inputs = with_strings(rel, bytes);
        let p = convert(&inputs, &opts, &mut quarry_core::NoProgress).unwrap();
        let files = pieces(p.torque_zip.as_ref().unwrap());
        assert!(!files.is_empty() && files.len() == p.stats.torque_pieces, "{rel}");
        let (mut brushes, mut drawn) = (0, 0);
        for (file, text) in &files {
            let r = map2dif::check_piece(text).unwrap();
            assert!(r.violations.is_empty(), "{rel} {file}: {}", r.summary(12));
            for line in text.lines().filter(|l| l.starts_with("( ")) {
                let coords = &line[..line.rfind(')').unwrap()];
                for x in coords.split_whitespace().filter(|w| *w != "(" && *w != ")") {
                    let v: f64 = x.parse().unwrap();
                    assert!(v == v.round() && v.abs() <= 4096.0, "{rel} {file}: {line}");
                }
            }
            brushes += r.brushes;
            drawn += r.textures.get("rock").copied().unwrap_or(0);
        }
        assert!(brushes > 0 && drawn > 0, "{rel}");
        assert!(p.stats.torque_skipped * 200 <= drawn, "{rel}: {} left out", p.stats.torque_skipped);
    }
}

/// The pit scan: many pieces written in parallel (with the default options' auto
/// tolerance, which meets q3map2's triangle budget since 2026-12-16 17:21, 9,038
/// brushes in 18 pieces; 155,300 brushes in 321 pieces before). Since 2026-12-17 07:14
/// auto also fits the level under bspc's 65,536 brush sides when the bots get a floor
/// (1,952 brushes in 2 pieces), so the bots' floor is off here to keep the many pieces.
#[test]
fn the_pit_scan_keeps_map2dif_rules() {
    // The scan's prisms overlap in 7 places by default (pipeline_corpus): deformed as there.
    let mut opts = default_options();
    opts.overlap = Some(quarry_core::solid::OverlapHandler::Deform);
    opts.bot_clip = quarry_core::solid::BotClip::Off;
    let Some(c) = check_with("points/kirra_pit_cloud_semicolon.xyz", opts, Some(false)) else { return };
    assert!(c.pieces >= 16 && c.brushes > 9000, "{} pieces, {} brushes", c.pieces, c.brushes);
}

/// Corpus levels whose Torque pieces still break a check here (docs/torque.md): none.
/// The Surpac DTM passes with prisms since 2026-12-16 16:00 (piece 099: a face 9.6e-5
/// off another brush's plane, in a hash bucket the writer did not search) and with the
/// default options (polygon brushes) since 17:45: a merged polygon's drawn side through
/// three nearly collinear points was tilted 0.19 map units at its far corner by the
/// rounding of its points (now written through its corners), and a hidden side snapped
/// onto another side of its own brush gave it one plane twice. Since merging is held to a
/// quarter of the brush depth (18:00) the DTM's level changed, and one drawn side of
/// piece 23 (brush 445 side 0, three nearly collinear points) had map2dif's plane 1.3e-6
/// off its points (CSGPlane::construct): the writer judged that plane on coordinates one
/// unit in the last place off the text's (`k * 1e-4` for `k / 1e4`), where it was 1.8e-7
/// off; on the text's very bits it is 8.4e-7 and the brush is left out (since 19:40,
/// `group::tests::planes_are_judged_on_the_bits_map2dif_reads_from_the_text`).
const KNOWN_BROKEN: &[&str] = &[];

/// Every other corpus file that converts to a level with the default settings (the
/// page's and the CLI's): its Torque pieces keep map2dif's rules too. Files that make
/// no level at all are named with the reason; at least the listed ones must convert.
#[test]
fn every_other_corpus_level_keeps_map2dif_rules() {
    let files = [
        "dxf/dxfrs_diamond-bin.dxf",
        "dxf/ezdxf_3dface_r2018.dxf",
        "dxf/ezdxf_Leica_Disto_S910_r12_points.dxf",
        "dxf/ezdxf_bin_dxf_r12.dxf",
        "dxf/ezdxf_bin_dxf_r2000.dxf",
        "dxf/ezdxf_cc_dxflib_r12.dxf",
        "dxf/ezdxf_minimal_r10_3dface.dxf",
        "dxf/jscad_circle10_malformed_lwpolyline.dxf",
        "dxf/jscad_pyramid-base_polygonmesh_r2000.dxf",
        "dxf/kirra_holes_3dpolyline_r12_duphandles.dxf",
        "mesh/pymeshlab_bunny_watertight.obj",
        "mesh/trimesh_busted.STL",
        "points/pdal_1.2-with-color.las",
        "points/pdal_4_6_crop.las",
        "points/pdal_autzen_bmx_2010_pf7.las",
        "points/pdal_gdal_grid_terrain.xyz",
        "points/pdal_simple.laz",
        "points/pdal_test1_4_pf6.las",
        "surpac/mka_pd_stg4_202406_v1.dtm",
        "surpac/test310binary.str",
        "surpac/test310text.str",
    ];
    let (mut checked, mut broken) = (Vec::new(), Vec::new());
    for rel in files {
        let Some(bytes) = data(rel) else { return };
        let inputs = with_strings(rel, bytes);
        match convert(&inputs, &default_options(), &mut quarry_core::NoProgress) {
            Ok(p) if p.torque_zip.is_some() => {
                let run = std::panic::catch_unwind(|| check_inputs(rel, &inputs, default_options(), None));
                match run {
                    Ok(c) => {
                        assert!(c.brushes > 0 && c.drawn > 0, "{rel}");
                        checked.push(rel);
                    }
                    Err(_) => broken.push(rel),
                }
            }
            Ok(_) => panic!("{rel}: converted without its Torque package"),
            Err(e) => eprintln!("{rel}: makes no level with the default settings: {e}"),
        }
    }
    eprintln!("Torque rules held on {} more corpus levels: {checked:?}", checked.len());
    // Known defects (issue 11, open): pieces that break a rule (the panic above says
    // which brush and rule). When one is fixed, take it off this list.
    assert_eq!(broken, KNOWN_BROKEN, "Torque pieces breaking map2dif's rules");
    for must in [
        "points/pdal_gdal_grid_terrain.xyz",
        "points/pdal_test1_4_pf6.las",
        "surpac/test310text.str",
        "dxf/kirra_holes_3dpolyline_r12_duphandles.dxf",
    ] {
        assert!(checked.contains(&must), "{must} should convert: {checked:?}");
    }
}

/// The input of corpus file `rel`: a DTM with its string file from beside it.
fn with_strings(rel: &str, bytes: Vec<u8>) -> Vec<Input> {
    let name = rel.rsplit('/').next().unwrap().to_string();
    let mut inputs = vec![Input::new(name, bytes)];
    if rel.ends_with(".dtm") {
        let strings = rel.replace(".dtm", ".str");
        inputs.push(Input::new(strings.rsplit('/').next().unwrap().to_string(), data(&strings).unwrap()));
    }
    inputs
}

/// Diagnostics: every piece's report, for the files in `EXPLORE`.
#[test]
#[ignore = "diagnostics, run by hand"]
fn explore_corpus() {
    let files = std::env::var("EXPLORE").unwrap_or_else(|_| "dxf/kirra_pitshell_3dface_r2000.dxf dxf/ezdxf_uncommon_mesh_polyface_r2018.dxf dxf/jscad_sphere_r12_3dface.dxf dxf/kirra_pitshell_contours_r12.dxf".into());
    // EXPLORE_OPTIONS=default: the default options (polygon brushes), else prisms.
    let opts = match std::env::var("EXPLORE_OPTIONS").as_deref() {
        Ok("default") => ConvertOptions::default(),
        _ => prism_options(),
    };
    for rel in files.split_whitespace() {
        explore(rel, &opts);
    }
}
