//! Several inputs through the pipeline: a Surpac DTM/STR pair and a 3DFACE DXF of the
//! same wall give the same surface; inputs that do not overlap are reported by name;
//! registrations place data sets at read time.
//!
//! The walls are our own (written here in the documented layouts); the Kirra pit shell
//! from `../shared/data` is used as well when it is there.

#![allow(clippy::unwrap_used)] // tests may unwrap what they built

use quarry_core::demo::{PitOptions, pit};
use quarry_core::pipeline::{ConvertOptions, Input, MeshSource, Products, convert};
use quarry_core::read::{self, ReadOptions};
use quarry_core::register::{Frame, Kind, Registration};
use quarry_core::{DVec3, NoProgress, Survey};

mod common;

use common::{dxf, surpac_binary, surpac_text, wall, wall_of};

/// The surface's triangles as sorted absolute corner triples (rotated to start at the
/// smallest corner, keeping the winding).
fn triangles(p: &Products) -> Vec<[[i64; 3]; 3]> {
    let key = |v: DVec3| {
        let a = v + DVec3::from_array(p.stats.origin);
        [(a.x * 1e6).round() as i64, (a.y * 1e6).round() as i64, (a.z * 1e6).round() as i64]
    };
    let mut out: Vec<[[i64; 3]; 3]> = p
        .surface
        .triangles
        .iter()
        .map(|t| {
            let c = t.map(|i| key(p.surface.vertices[i as usize]));
            let m = (0..3).min_by_key(|&k| c[k]).unwrap_or(0);
            [c[m], c[(m + 1) % 3], c[(m + 2) % 3]]
        })
        .collect();
    out.sort_unstable();
    out
}

fn keep() -> ConvertOptions {
    let mut o = ConvertOptions::default();
    o.mesh = MeshSource::Keep;
    o.torque = false;
    o
}

fn same_surface(name: &str, a: &Products, b: &Products) {
    assert_eq!(a.stats.faces, b.stats.faces, "{name}");
    assert!(
        (a.stats.area - b.stats.area).abs() <= 1e-9 * a.stats.area,
        "{name}: area {} vs {}",
        a.stats.area,
        b.stats.area
    );
    assert_eq!(triangles(a), triangles(b), "{name}: the same triangles, wound the same way");
    assert!(a.map == b.map, "{name}: the same map");
}

#[test]
fn a_surpac_pair_and_a_3dface_dxf_of_the_same_wall_give_the_same_surface() {
    let (v, t) = wall(12);
    let from_dxf = convert(&[Input::new("wall.dxf", dxf(&v, &t))], &keep(), &mut NoProgress).unwrap();
    assert_eq!(from_dxf.stats.faces, 288);
    let (s, d) = surpac_text(&v, &t);
    // Given in either order; the DTM finds its string file by the name in its header.
    let text = convert(
        &[Input::new("wall.str", s.clone()), Input::new("wall.dtm", d.clone())],
        &keep(),
        &mut NoProgress,
    )
    .unwrap();
    same_surface("text pair", &from_dxf, &text);
    assert_eq!(text.stats.inputs.len(), 1);
    assert_eq!(text.stats.inputs[0].files, ["wall.dtm", "wall.str"]);
    let (s, d) = surpac_binary(&v, &t);
    let binary =
        convert(&[Input::new("wall.dtm", d), Input::new("wall.str", s)], &keep(), &mut NoProgress).unwrap();
    same_surface("binary pair", &from_dxf, &binary);
    // And with the default mesh choice (every input has faces: they are kept).
    let auto = convert(
        &[Input::new("wall.dtm", surpac_text(&v, &t).1), Input::new("wall.str", surpac_text(&v, &t).0)],
        &ConvertOptions::default(),
        &mut NoProgress,
    )
    .unwrap();
    assert_eq!(auto.stats.faces, 288);
}

#[test]
fn the_kirra_shell_as_a_surpac_pair_is_the_same_surface_as_its_dxf() {
    let path =
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data/dxf/kirra_pitshell_3dface_r2000.dxf");
    let Ok(bytes) = std::fs::read(path) else {
        eprintln!("skipped: ../shared/data is absent");
        return;
    };
    let shell: Survey = read::read("shell.dxf", &bytes, &ReadOptions::default()).unwrap();
    let from_dxf = convert(&[Input::new("shell.dxf", bytes)], &keep(), &mut NoProgress).unwrap();
    let (s, d) = surpac_text(&shell.vertices, &shell.triangles);
    let pair =
        convert(&[Input::new("wall.dtm", d), Input::new("wall.str", s)], &keep(), &mut NoProgress).unwrap();
    same_surface("kirra shell", &from_dxf, &pair);
    assert!((pair.stats.area - 273_702.0).abs() < 300.0, "area {}", pair.stats.area);
}

#[test]
fn inputs_that_do_not_overlap_are_reported_by_name() {
    // A coarse wall of faces (60 m quads) far from a dense scan of points (4 m): the
    // 2.5D re-mesh of both peels the wall off as long border triangles (longer than 8
    // times the scan's median edge). That is said, naming the wall.
    let (v, t) = wall_of(6, 60.0, 50.0);
    let scan = pit(&PitOptions { grid: 100, ..Default::default() });
    let mut o = ConvertOptions::default();
    o.torque = false;
    let p = convert(
        &[Input::new("scan.xyz", scan), Input::new("pit-wall.dxf", dxf(&v, &t))],
        &o,
        &mut NoProgress,
    )
    .unwrap();
    let said = |source: &str, needle: &str| {
        p.warnings.iter().any(|w| w.source == source && w.message.contains(needle))
    };
    assert!(said("scan.xyz", "does not overlap pit-wall.dxf in plan view"), "{:#?}", p.warnings);
    assert!(said("pit-wall.dxf", "of its 49 points are in no face of the surface"), "{:#?}", p.warnings);
    assert!(said("pit-wall.dxf", "its 72 faces were re-meshed"), "{:#?}", p.warnings);
    let wall_stats = &p.stats.inputs[1];
    assert_eq!(wall_stats.name, "pit-wall.dxf");
    assert!(wall_stats.unused > 40, "{wall_stats:?}");
    assert_eq!(p.stats.inputs[0].unused, 0);
}

#[test]
fn a_registered_input_lands_on_its_twin() {
    // The demo pit, and the same points in a local frame of rotated axes in feet.
    let scan = pit(&PitOptions { grid: 20, ..Default::default() });
    let global = read::read("pit.xyz", &scan, &ReadOptions::default()).unwrap();
    let ft = 0.3048;
    let local: String = global
        .vertices
        .iter()
        .map(|p| format!("{:.6} {:.6} {:.6}\n", (p.y - 6_999_000.0) / ft, (499_000.0 - p.x) / ft, p.z / ft))
        .collect();
    // Local coordinates of the global origin and of the global unit ends.
    let to_local = |g: DVec3| [(g.y - 6_999_000.0) / ft, (499_000.0 - g.x) / ft, g.z / ft];
    let frame = Frame {
        origin: to_local(DVec3::ZERO),
        x: to_local(DVec3::X),
        y: to_local(DVec3::Y),
        z: to_local(DVec3::Z),
    };
    let mut twin = Input::new("local.xyz", local.into_bytes());
    twin.registration = Some(Registration::Frame(frame));
    let mut o = ConvertOptions::default();
    o.torque = false;
    o.merge_distance = 0.005;
    let p = convert(&[Input::new("pit.xyz", scan), twin], &o, &mut NoProgress).unwrap();
    assert_eq!(p.stats.duplicates_removed, 400, "every registered point meets its twin");
    assert_eq!(p.stats.inputs[1].registration, Some(Kind::Frame));
    assert!(p.warnings.iter().all(|w| !w.message.contains("overlap")), "{:?}", p.warnings);
}
