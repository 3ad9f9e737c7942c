use super::*;

/// A bspc .aas of a level we wrote: `quarry convert ezdxf_minimal_r10_3dface.dxf`
/// (default settings, ../shared/data/dxf), `compile.sh` (q3map2 bsp -meta), then bspc as
/// load.sh runs it (`-forcesidesvisible -threads 1 -bsp2aas`); 2026-12-17, Quarry d284b72
/// (scripts/compare/botfloor.sh keeps the .aas). Its player start is at (75, -75, -192).
const MINIMAL: &[u8] = include_bytes!("../../../tests/aas/ezdxf_minimal_r10_3dface.aas");
const MINIMAL_START: DVec3 = DVec3::new(75.0, -75.0, -192.0);

/// Lumps (as raw records) into an .aas file, version 5, header encoded.
fn encode(lumps: &[Vec<u8>; 14]) -> Vec<u8> {
    let mut header = Vec::new();
    header.extend_from_slice(&1234i32.to_le_bytes());
    let mut offset = HEADER;
    for l in lumps {
        header.extend_from_slice(&(offset as i32).to_le_bytes());
        header.extend_from_slice(&(l.len() as i32).to_le_bytes());
        offset += l.len();
    }
    for (i, b) in header.iter_mut().enumerate() {
        *b ^= (i as u8).wrapping_mul(119);
    }
    let mut out = b"EAAS".to_vec();
    out.extend_from_slice(&5i32.to_le_bytes());
    out.extend(header);
    for l in lumps {
        out.extend_from_slice(l);
    }
    out
}

fn ints(v: &[i32]) -> Vec<u8> {
    v.iter().flat_map(|i| i.to_le_bytes()).collect()
}
fn floats(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|f| f.to_le_bytes()).collect()
}

/// Two grounded boxes side by side (areas 1: x 0-100, 2: x 100-200, y 0-100, z 0-50), a
/// node tree splitting at x = 100, area 1's floor face, and one walk from 1 to 2 (and
/// `back` walks from 2 to 1 when set). Area 3, grounded, is in the file but in no node.
fn two_rooms(back: bool) -> Vec<u8> {
    let mut l: [Vec<u8>; 14] = Default::default();
    l[0] = [ints(&[2, 0]), floats(&[-15.0, -15.0, -24.0, 15.0, 15.0, 32.0])].concat();
    l[1] = floats(&[0.0, 0.0, 0.0, 100.0, 0.0, 0.0, 100.0, 100.0, 0.0, 0.0, 100.0, 0.0]);
    l[2] = [floats(&[1.0, 0.0, 0.0, 100.0]), ints(&[0])].concat();
    l[3] = ints(&[0, 0, 0, 1, 1, 2, 2, 3, 3, 0]);
    l[4] = ints(&[1, 2, 3, 4]);
    // face 0 dummy; face 1: area 1's floor (ground), solid behind
    l[5] = ints(&[0, 0, 0, 0, 0, 0, 0, FACE_GROUND, 4, 0, 1, 0]);
    l[6] = ints(&[1]);
    let area = |n: i32, faces: i32, x0: f32| {
        [ints(&[n, faces, 0]), floats(&[x0, 0.0, 0.0, x0 + 100.0, 100.0, 50.0, x0 + 50.0, 50.0, 25.0])]
            .concat()
    };
    l[7] = [area(0, 0, 0.0), area(1, 1, 0.0), area(2, 0, 100.0), area(3, 0, 500.0)].concat();
    let (reach2, first3) = if back { (1, 2) } else { (0, 1) };
    l[8] = ints(&[
        0,
        0,
        0,
        0,
        0,
        0,
        0, //
        0,
        AREA_GROUNDED,
        2,
        1,
        1,
        1,
        0, //
        0,
        AREA_GROUNDED,
        2,
        1,
        2,
        reach2,
        1, //
        0,
        AREA_GROUNDED,
        2,
        1,
        3,
        0,
        first3,
    ]);
    let walk = |to: i32, from: [f32; 3], end: [f32; 3]| {
        let mut r = [ints(&[to, 0, 0]), floats(&from), floats(&end), ints(&[2])].concat();
        r.extend_from_slice(&[50, 0, 0, 0]);
        r
    };
    l[9] = walk(2, [100.0, 50.0, 24.0], [110.0, 50.0, 24.0]);
    if back {
        l[9].extend(walk(1, [100.0, 50.0, 24.0], [90.0, 50.0, 24.0]));
    }
    l[10] = ints(&[0, 0, 0, 0, -2, -1]);
    l[13] = ints(&[3, 3, 0, 0]);
    encode(&l)
}

#[test]
fn reads_a_written_file_and_finds_areas_by_point() {
    let aas = Aas::read(&two_rooms(false)).unwrap();
    assert_eq!((aas.version, aas.bsp_checksum), (5, 1234));
    assert_eq!((aas.areas.len(), aas.faces.len(), aas.nodes.len(), aas.reach.len()), (4, 2, 2, 1));
    assert_eq!(aas.bboxes[0].mins, DVec3::new(-15.0, -15.0, -24.0));
    assert_eq!(aas.reach[0].time, 50);
    assert_eq!(aas.point_area(DVec3::new(50.0, 50.0, 24.0)), Some(1));
    assert_eq!(aas.point_area(DVec3::new(150.0, 50.0, 24.0)), Some(2));
    assert!((aas.floor_area(1) - 10_000.0).abs() < 1e-9);
    assert_eq!(aas.floor_area(2), 0.0);
}

#[test]
fn a_one_way_walk_reaches_forward_only() {
    let aas = Aas::read(&two_rooms(false)).unwrap();
    let r = analyse(&aas, DVec3::new(50.0, 50.0, 24.0)).unwrap();
    assert_eq!((r.start_area, r.drop), (1, 0.0));
    assert_eq!((r.areas, r.grounded, r.grounded_reached, r.reached), (3, 3, 2, 2));
    assert!((r.floor - 10_000.0).abs() < 1e-9 && (r.floor_fraction() - 1.0).abs() < 1e-12);
    let route = r.route(2).unwrap();
    // (50, 50, 24) to the walk's start, then 10 units across
    assert!((route.length - 60.0).abs() < 1e-9 && route.hops == 1 && route.time == 50);
    let (d, far) = r.farthest.clone().unwrap();
    assert_eq!(far.area, 2);
    assert!((d - DVec3::new(150.0, 50.0, 25.0).distance(DVec3::new(50.0, 50.0, 24.0))).abs() < 1e-9);
    // area 3 is left out, an island of its own
    assert_eq!(r.islands.len(), 1);
    assert_eq!((r.islands[0].areas, r.islands[0].bounds.min.x), (1, 500.0));
    // from area 2 there is no way back
    let r2 = analyse(&aas, DVec3::new(150.0, 50.0, 24.0)).unwrap();
    assert_eq!((r2.start_area, r2.grounded_reached), (2, 1));
    assert_eq!(r2.route_to(&aas, DVec3::new(50.0, 50.0, 200.0)), None);
    let back = Aas::read(&two_rooms(true)).unwrap();
    let r3 = analyse(&back, DVec3::new(150.0, 50.0, 24.0)).unwrap();
    assert_eq!(r3.route_to(&back, DVec3::new(50.0, 50.0, 40.0)).map(|r| r.hops), Some(1));
}

#[test]
fn a_start_in_solid_or_over_nothing_has_no_floor() {
    let mut l: [Vec<u8>; 14] = Default::default();
    l[2] = [floats(&[0.0, 0.0, 1.0, 0.0]), ints(&[2])].concat();
    l[10] = ints(&[0, 0, 0, 0, 0, 0]);
    let aas = Aas::read(&encode(&l)).unwrap();
    assert_eq!(aas.point_area(DVec3::ZERO), None);
    assert!(matches!(analyse(&aas, DVec3::ZERO), Err(ReachError::NoFloor { .. })));
}

#[test]
fn bad_files_name_the_lump_and_offset() {
    let good = two_rooms(false);
    assert_eq!(Aas::read(&good[..10]), Err(AasError::Short { len: 10 }));
    let mut v = good.clone();
    v[4] = 7;
    assert_eq!(Aas::read(&v), Err(AasError::Version(7)));
    // cut short: the nodes lump runs past the end
    let e = Aas::read(&good[..good.len() - 20]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "lump nodes at offset 680, 24 bytes: past the end of the file (the file has 700 bytes)"
    );
    // a reachability to area 9 of 4
    let mut l: [Vec<u8>; 14] = Default::default();
    l[9] = [ints(&[9, 0, 0]), floats(&[0.0; 6]), ints(&[2, 0])].concat();
    let e = Aas::read(&encode(&l)).unwrap_err();
    assert_eq!(e.to_string(), format!("lump reachability, record 0 at byte {HEADER}: area 9 of 0 areas"));
    // a node whose child loops to itself is checked, and never hangs the point query
    let mut l: [Vec<u8>; 14] = Default::default();
    l[2] = [floats(&[0.0, 0.0, 1.0, 0.0]), ints(&[2])].concat();
    l[10] = ints(&[0, 0, 0, 0, 1, 1]);
    assert_eq!(Aas::read(&encode(&l)).unwrap().point_area(DVec3::ZERO), None);
}

#[test]
fn every_truncation_and_byte_flip_gives_an_error_or_a_file() {
    // no panic on any prefix, nor on any single byte flipped in the header or lumps
    let good = two_rooms(true);
    for n in 0..good.len() {
        let _ = Aas::read(&good[..n]).map(|a| analyse(&a, DVec3::new(50.0, 50.0, 24.0)));
    }
    for i in 0..good.len() {
        for x in [0x01u8, 0x80, 0xff] {
            let mut v = good.clone();
            v[i] ^= x;
            if let Ok(a) = Aas::read(&v) {
                let _ = analyse(&a, DVec3::new(50.0, 50.0, 24.0));
                let _ = analyse(&a, DVec3::new(150.0, 50.0, 30.0));
            }
        }
    }
}

#[test]
fn reads_bspcs_file_of_a_small_level() {
    let aas = Aas::read(MINIMAL).unwrap();
    let counts = [
        aas.bboxes.len(),
        aas.vertexes.len(),
        aas.planes.len(),
        aas.edges.len(),
        aas.faces.len(),
        aas.areas.len(),
        aas.reach.len(),
        aas.nodes.len(),
        aas.clusters.len(),
    ];
    // bspc's log of the same run: "numareas = 22", "reachabilitysize = 9"
    assert_eq!(counts, [2, 86, 72, 179, 116, 22, 9, 47, 2]);
    assert_eq!((aas.version, aas.bboxes[0].presence, aas.bboxes[1].presence), (5, 2, 4));
    assert_eq!(aas.bboxes[0].mins, DVec3::new(-15.0, -15.0, -24.0));
    let r = analyse(&aas, MINIMAL_START).unwrap();
    assert_eq!(
        (r.start_area, r.drop, r.areas, r.grounded, r.grounded_reached, r.reached),
        (10, 0.0, 21, 5, 4, 4)
    );
    // the floor the reached areas stand on: 639,248 of 641,651 square units
    assert!((r.floor_reached - 639_248.0).abs() < 1.0 && (r.floor - 641_651.0).abs() < 1.0, "{r:?}");
    let (d, far) = r.farthest.clone().unwrap();
    assert_eq!((far.area, far.hops), (2, 1));
    assert!((d - 387.7).abs() < 0.1 && (far.length - 439.9).abs() < 0.1, "{d} {far:?}");
    // left out: one 30-unit-wide grounded area high up (z 248-533)
    assert_eq!(r.islands.len(), 1);
    assert_eq!((r.islands[0].areas, r.islands[0].bounds.min.z, r.islands[0].bounds.max.z), (1, 248.0, 533.0));
    assert_eq!(r.route_to(&aas, MINIMAL_START).map(|r| r.area), Some(10));
    assert_eq!(r.lines(5).len(), 5, "{:?}", r.lines(5));
}

#[test]
fn bsp_player_start_reads_the_entity_lump() {
    let ents = b"{\n\"classname\" \"worldspawn\"\n}\n{\n\"origin\" \"1 2 3.5\"\n\"classname\" \"info_player_start\"\n}\n\0";
    let mut bsp = b"IBSP".to_vec();
    bsp.extend_from_slice(&46i32.to_le_bytes());
    bsp.extend_from_slice(&16i32.to_le_bytes());
    bsp.extend_from_slice(&(ents.len() as i32).to_le_bytes());
    bsp.extend_from_slice(ents);
    assert_eq!(bsp_player_start(&bsp), Some(DVec3::new(1.0, 2.0, 3.5)));
    assert_eq!(bsp_player_start(&bsp[..20]), None);
    assert_eq!(bsp_player_start(b"IBSP"), None);
}
