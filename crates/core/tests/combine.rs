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

/// A curved wall of `n` x `n` quads on UTM-sized coordinates: (vertices, triangles).
fn wall(n: usize) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    wall_of(n, 7.5, 6.0)
}

/// The same with quads of `dx` x `dy`.
fn wall_of(n: usize, dx: f64, dy: f64) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let mut v = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (i as f64 * dx, j as f64 * dy);
            v.push(DVec3::new(
                478_000.0 + x,
                6_771_700.0 + y,
                250.0 + 0.02 * x * x - 0.5 * y + (x * 0.1).sin(),
            ));
        }
    }
    let at = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    let mut t = Vec::new();
    for j in 0..n {
        for i in 0..n {
            t.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            t.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    (v, t)
}

/// 3DFACE DXF of the triangles (4th corner = 3rd).
fn dxf(v: &[DVec3], t: &[[u32; 3]]) -> Vec<u8> {
    let mut s = String::from("0\nSECTION\n2\nENTITIES\n");
    for tri in t {
        s.push_str("0\n3DFACE\n8\nwall\n");
        for (k, &i) in [tri[0], tri[1], tri[2], tri[2]].iter().enumerate() {
            let p = v[i as usize];
            s.push_str(&format!("1{k}\n{:.17}\n2{k}\n{:.17}\n3{k}\n{:.17}\n", p.x, p.y, p.z));
        }
    }
    s.push_str("0\nENDSEC\n0\nEOF\n");
    s.into_bytes()
}

/// A text Surpac pair: the string file (northing before easting, one string with a
/// segment end in the middle) and the DTM numbering its points without segment ends.
fn surpac_text(v: &[DVec3], t: &[[u32; 3]]) -> (Vec<u8>, Vec<u8>) {
    let mut s = String::from("wall,16-Dec-26,test,\n0, 0.000, 0.000, 0.000, 0.000, 0.000, 0.000\n");
    for (i, p) in v.iter().enumerate() {
        if i == v.len() / 2 {
            s.push_str("0, 0.000, 0.000, 0.000,\n");
        }
        s.push_str(&format!("1, {:.17}, {:.17}, {:.17}, wall\n", p.y, p.x, p.z));
    }
    s.push_str("0, 0.000, 0.000, 0.000,\n0, 0.000, 0.000, 0.000, END\n");
    let mut d = String::from(
        "wall.str,16-Dec-26;algorithm=standard\n0, 0.000, 0.000, 0.000, END\nOBJECT, 1,\nTRISOLATION, 1, neighbours=no,validated=true,closed=no\n",
    );
    for (k, tri) in t.iter().enumerate() {
        d.push_str(&format!("{}, {}, {}, {}, 0, 0, 0,\n", k + 1, tri[0] + 1, tri[1] + 1, tri[2] + 1));
    }
    d.push_str("END\n");
    (s.into_bytes(), d.into_bytes())
}

/// The binary pair, numbering every string record (segment ends included).
fn surpac_binary(v: &[DVec3], t: &[[u32; 3]]) -> (Vec<u8>, Vec<u8>) {
    let record = |b: &mut Vec<u8>, string: u32, p: [f64; 3], d: &str| {
        b.extend_from_slice(&string.to_be_bytes());
        for x in p {
            b.extend_from_slice(&x.to_be_bytes());
        }
        b.extend_from_slice(d.as_bytes());
        b.push(0);
    };
    let mut s = b"wall,16-Dec-26,test,\r\n0, 0.000, 0.000, 0.000, 0.000, 0.000, 0.000\r\n".to_vec();
    s.extend_from_slice(&[0; 5]);
    let mut number = Vec::new();
    let mut records = 0u32;
    for (i, p) in v.iter().enumerate() {
        if i == v.len() / 2 {
            record(&mut s, 0, [0.0; 3], "");
            records += 1;
        }
        record(&mut s, 1, [p.y, p.x, p.z], "");
        records += 1;
        number.push(records);
    }
    record(&mut s, 0, [0.0; 3], "");
    record(&mut s, 0, [0.0; 3], "END");
    let mut d = b"wall.str,0;algorithm=standard;fields=x,y\r\n".to_vec();
    d.extend_from_slice(&[0; 5]);
    record(&mut d, 0, [0.0; 3], "");
    record(&mut d, 0, [0.0; 3], "END");
    for (kind, id, text) in [(1u32, 1u32, ""), (2, 1, "neighbours=no")] {
        d.extend_from_slice(&kind.to_be_bytes());
        d.extend_from_slice(&id.to_be_bytes());
        d.extend_from_slice(text.as_bytes());
        d.push(0);
    }
    for (k, tri) in t.iter().enumerate() {
        d.extend_from_slice(&3u32.to_be_bytes());
        d.extend_from_slice(&(k as u32 + 1).to_be_bytes());
        for &i in tri {
            d.extend_from_slice(&number[i as usize].to_be_bytes());
        }
        d.extend_from_slice(&[0; 12]);
        d.push(0);
    }
    d.extend_from_slice(&[0xFF; 8]);
    (s, d)
}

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
