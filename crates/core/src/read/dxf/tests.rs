//! Small inline DXF inputs: every entity type, binary codes, errors at the right line.

use super::read;
use crate::geom::DVec3;
use crate::survey::Survey;

/// ASCII DXF from (code, value) pairs, codes padded as AutoCAD writes them.
fn ascii(pairs: &[(i32, &str)]) -> Vec<u8> {
    let mut s = String::new();
    for (c, v) in pairs {
        s.push_str(&format!("{c:>3}\r\n{v}\r\n"));
    }
    s.into_bytes()
}

/// Binary DXF from the same pairs; `two`: R13+ 2-byte group codes.
fn binary(pairs: &[(i32, &str)], two: bool) -> Vec<u8> {
    let mut b = b"AutoCAD Binary DXF\r\n\x1a\0".to_vec();
    for &(c, v) in pairs {
        if two {
            b.extend_from_slice(&(c as i16).to_le_bytes());
        } else if c < 255 {
            b.push(c as u8);
        } else {
            b.push(255);
            b.extend_from_slice(&(c as i16).to_le_bytes());
        }
        match c {
            10..=59 | 110..=149 | 210..=239 | 460..=469 | 1010..=1059 => {
                b.extend_from_slice(&v.parse::<f64>().unwrap().to_le_bytes())
            }
            60..=79 | 170..=179 | 270..=289 | 370..=389 | 400..=409 | 1060..=1070 => {
                b.extend_from_slice(&v.parse::<i16>().unwrap().to_le_bytes())
            }
            90..=99 | 420..=429 | 440..=459 | 1071 => {
                b.extend_from_slice(&v.parse::<i32>().unwrap().to_le_bytes())
            }
            160..=169 => b.extend_from_slice(&v.parse::<i64>().unwrap().to_le_bytes()),
            290..=299 => b.push(v.parse::<u8>().unwrap()),
            310..=319 | 1004 => {
                b.push(v.len() as u8);
                b.extend_from_slice(v.as_bytes());
            }
            _ => {
                b.extend_from_slice(v.as_bytes());
                b.push(0);
            }
        }
    }
    b
}

/// Wraps entity pairs in an ENTITIES section and EOF.
fn entities(body: &[(i32, &'static str)]) -> Vec<(i32, &'static str)> {
    let mut p = vec![(0, "SECTION"), (2, "ENTITIES")];
    p.extend_from_slice(body);
    p.extend_from_slice(&[(0, "ENDSEC"), (0, "EOF")]);
    p
}

fn ok(pairs: &[(i32, &str)]) -> Survey {
    match read("t.dxf", &ascii(pairs)) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

fn close(a: DVec3, b: DVec3) -> bool {
    (a - b).length() < 1e-9 * (1.0 + b.length())
}

fn warned(s: &Survey, needle: &str) -> bool {
    s.warnings.iter().any(|w| w.message.contains(needle))
}

const LINE_AND_FACES: &[(i32, &str)] = &[
    (0, "LINE"),
    (5, "1A"),
    (8, "0"),
    (10, "45"),
    (20, "45"),
    (30, "0"),
    (11, "45"),
    (21, "-45"),
    (31, "0"),
    (0, "3DFACE"),
    (5, "1B"),
    (10, "0"),
    (20, "0"),
    (30, "0"),
    (11, "1"),
    (21, "0"),
    (31, "0"),
    (12, "1"),
    (22, "1"),
    (32, "0"),
    (13, "1"),
    (23, "1"),
    (33, "0"),
    (0, "3DFACE"),
    (5, "1C"),
    (10, "0"),
    (20, "0"),
    (30, "0"),
    (11, "1"),
    (21, "1"),
    (31, "0"),
    (12, "0"),
    (22, "1"),
    (32, "0"),
    (13, "-1"),
    (23, "1"),
    (33, "2"),
    (0, "POINT"),
    (5, "1D"),
    (10, "7"),
    (20, "8"),
    (30, "9"),
];

#[test]
fn point_line_3dface() {
    let s = ok(&entities(LINE_AND_FACES));
    assert_eq!(s.counts.segments, 1);
    assert_eq!(s.counts.faces, 2);
    assert_eq!(s.counts.points, 1);
    assert_eq!(s.vertices[0], DVec3::new(45.0, 45.0, 0.0));
    assert_eq!(s.vertices[1], DVec3::new(45.0, -45.0, 0.0));
    // Face 1 is a triangle (4th = 3rd); face 2 a quad split a,b,c + a,c,d; corners merge.
    assert_eq!(s.triangles, vec![[2, 3, 4], [2, 4, 5], [2, 5, 6]]);
    assert_eq!(s.vertices.len(), 8);
    assert_eq!(s.vertices[7], DVec3::new(7.0, 8.0, 9.0));
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
}

#[test]
fn binary_one_and_two_byte_codes_read_like_ascii() {
    let pairs = entities(LINE_AND_FACES);
    let a = ok(&pairs);
    for two in [false, true] {
        let b = match read("t.dxf", &binary(&pairs, two)) {
            Ok(b) => b,
            Err(e) => panic!("two-byte codes {two}: {e}"),
        };
        assert_eq!(a.vertices, b.vertices);
        assert_eq!(a.triangles, b.triangles);
        assert_eq!(a.counts, b.counts);
    }
    // A NaN in a binary file names the byte offset.
    let mut bad = entities(&[(0, "POINT"), (10, "1"), (20, "NaN"), (30, "0")]);
    bad.insert(0, (999, "comment"));
    let e = read("t.dxf", &binary(&bad, true)).unwrap_err();
    assert!(e.message.starts_with("at byte offset "), "{}", e.message);
    assert!(e.message.contains("group 20"), "{}", e.message);
    assert_eq!(e.entity.as_deref(), Some("POINT, entity 1"));
}

#[test]
fn zero_area_faces_are_dropped_with_one_warning() {
    let mut body = Vec::new();
    for _ in 0..3 {
        body.extend_from_slice(&[
            (0, "3DFACE"),
            (10, "0"),
            (20, "0"),
            (30, "0"),
            (11, "1"),
            (21, "1"),
            (31, "1"),
            (12, "2"),
            (22, "2"),
            (32, "2"),
        ]);
    }
    let s = ok(&entities(&body));
    assert_eq!(s.counts.faces, 3);
    assert!(s.triangles.is_empty());
    assert_eq!(s.warnings.len(), 1, "{:?}", s.warnings);
    assert!(warned(&s, "zero-area triangle of a 3DFACE"));
    assert!(warned(&s, "(3 times; the first is shown)"));
    assert_eq!(s.warnings[0].line, Some(5));
}

fn polyline(
    flags: &'static str,
    extra: &[(i32, &'static str)],
    verts: &[(i32, &'static str)],
) -> Vec<(i32, &'static str)> {
    let mut p = vec![(0, "POLYLINE"), (5, "A1"), (66, "1"), (70, flags)];
    p.extend_from_slice(extra);
    p.extend_from_slice(verts);
    p.push((0, "SEQEND"));
    entities(&p)
}

fn v(x: &'static str, y: &'static str, z: &'static str, flags: &'static str) -> [(i32, &'static str); 5] {
    [(0, "VERTEX"), (10, x), (20, y), (30, z), (70, flags)]
}

#[test]
fn polyline_3d_and_2d() {
    let verts: Vec<(i32, &str)> =
        [v("0", "0", "1", "32"), v("1", "0", "2", "32"), v("1", "1", "3", "32")].concat();
    let s = ok(&polyline("9", &[], &verts));
    assert_eq!(
        s.vertices,
        vec![DVec3::new(0.0, 0.0, 1.0), DVec3::new(1.0, 0.0, 2.0), DVec3::new(1.0, 1.0, 3.0)]
    );
    assert_eq!(s.counts.segments, 3);

    // 2D: z is the elevation (group 30 of the POLYLINE) in the OCS of extrusion (0,0,-1):
    // the arbitrary axis algorithm gives Ax = (-1,0,0), Ay = (0,1,0), so (x,y,z) -> (-x,y,-z).
    let verts: Vec<(i32, &str)> = [v("1", "2", "0", "0"), v("3", "4", "0", "0")].concat();
    let s =
        ok(&polyline("0", &[(10, "0"), (20, "0"), (30, "5"), (210, "0"), (220, "0"), (230, "-1")], &verts));
    assert_eq!(s.vertices, vec![DVec3::new(-1.0, 2.0, -5.0), DVec3::new(-3.0, 4.0, -5.0)]);
    assert_eq!(s.counts.segments, 1);

    // A 2D polyline without elevation but with vertex heights keeps them (contours).
    let verts: Vec<(i32, &str)> = [v("1", "2", "238", "0"), v("3", "4", "238", "0")].concat();
    let s = ok(&polyline("1", &[], &verts));
    assert_eq!(s.vertices[1], DVec3::new(3.0, 4.0, 238.0));
    assert!(s.warnings.is_empty());
}

#[test]
fn polygon_mesh_grid() {
    // 3 x 2 grid in M (rows) x N (columns).
    let verts: Vec<(i32, &str)> = [
        v("0", "0", "0", "64"),
        v("0", "1", "0", "64"),
        v("1", "0", "0", "64"),
        v("1", "1", "0", "64"),
        v("2", "0", "1", "64"),
        v("2", "1", "1", "64"),
    ]
    .concat();
    let s = ok(&polyline("16", &[(71, "3"), (72, "2")], &verts));
    assert_eq!(s.vertices.len(), 6);
    assert_eq!(s.counts.faces, 2);
    assert_eq!(s.triangles, vec![[0, 1, 3], [0, 3, 2], [2, 3, 5], [2, 5, 4]]);
    // Closed in M: the last row joins the first.
    let s = ok(&polyline("17", &[(71, "3"), (72, "2")], &verts));
    assert_eq!(s.counts.faces, 3);
    assert_eq!(s.triangles.len(), 6);
    // Too few vertices: a warning, vertices kept.
    let s = ok(&polyline("16", &[(71, "4"), (72, "2")], &verts));
    assert!(s.triangles.is_empty());
    assert_eq!(s.vertices.len(), 6);
    assert!(warned(&s, "M x N = 4 x 2"));
}

#[test]
fn polyface_mesh() {
    let mut verts: Vec<(i32, &str)> =
        [v("0", "0", "0", "192"), v("1", "0", "0", "192"), v("1", "1", "0", "192"), v("0", "1", "0", "192")]
            .concat();
    // A quad with an invisible edge (negative index), a triangle, a bad index, an edge.
    verts.extend_from_slice(&[
        (0, "VERTEX"),
        (10, "0"),
        (20, "0"),
        (30, "0"),
        (70, "128"),
        (71, "1"),
        (72, "-2"),
        (73, "3"),
        (74, "4"),
    ]);
    verts.extend_from_slice(&[(0, "VERTEX"), (70, "128"), (71, "1"), (72, "2"), (73, "3")]);
    verts.extend_from_slice(&[(0, "VERTEX"), (5, "F3"), (70, "128"), (71, "1"), (72, "2"), (73, "9")]);
    verts.extend_from_slice(&[(0, "VERTEX"), (70, "128"), (71, "1"), (72, "2")]);
    let s = ok(&polyline("64", &[(71, "4"), (72, "4")], &verts));
    assert_eq!(s.vertices.len(), 4);
    assert_eq!(s.counts.faces, 4);
    assert_eq!(s.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 1, 2]]);
    let w = s.warnings.iter().find(|w| w.message.contains("uses vertex 9")).unwrap();
    assert_eq!(w.entity.as_deref(), Some("POLYLINE #A1 face 3 (VERTEX #F3)"));
    assert!(warned(&s, "has 2 vertices (an edge"));
    // No faces at all is fine.
    let verts: Vec<(i32, &str)> = [v("0", "0", "0", "192"), v("1", "0", "0", "192")].concat();
    let s = ok(&polyline("64", &[], &verts));
    assert_eq!((s.vertices.len(), s.triangles.len(), s.counts.faces), (2, 0, 0));
}

#[test]
fn lwpolyline_elevation_extrusion_and_malformed() {
    let s = ok(&entities(&[
        (0, "LWPOLYLINE"),
        (5, "B0"),
        (100, "AcDbEntity"),
        (100, "AcDbPolyline"),
        (90, "3"),
        (70, "1"),
        (38, "5"),
        (10, "1"),
        (20, "2"),
        (10, "3"),
        (20, "4"),
        (42, "0.5"),
        (10, "5"),
        (20, "6"),
        (210, "0"),
        (220, "0"),
        (230, "-1"),
    ]));
    assert_eq!(
        s.vertices,
        vec![DVec3::new(-1.0, 2.0, -5.0), DVec3::new(-3.0, 4.0, -5.0), DVec3::new(-5.0, 6.0, -5.0)]
    );
    assert_eq!(s.counts.segments, 3);
    assert_eq!(s.warnings.len(), 1);
    assert!(warned(&s, "bulge"));
    // Without the subclass marker, with per-vertex 30 and a wrong count: read, warned.
    let s = ok(&entities(&[
        (0, "LWPOLYLINE"),
        (90, "5"),
        (10, "1"),
        (20, "2"),
        (30, "3"),
        (10, "4"),
        (20, "5"),
        (30, "6"),
    ]));
    assert_eq!(s.vertices, vec![DVec3::new(1.0, 2.0, 3.0), DVec3::new(4.0, 5.0, 6.0)]);
    assert!(warned(&s, "'AcDbPolyline' subclass marker"));
    assert!(warned(&s, "declares 5 vertices (group 90) but has 2"));
    assert!(warned(&s, "group 30 (z) per vertex"));
}

#[test]
fn mesh_level_zero() {
    let s = ok(&entities(&[
        (0, "MESH"),
        (5, "C0"),
        (100, "AcDbEntity"),
        (92, "12345"),
        (100, "AcDbSubDMesh"),
        (71, "2"),
        (72, "0"),
        (91, "0"),
        (92, "4"),
        (10, "0"),
        (20, "0"),
        (30, "0"),
        (10, "1"),
        (20, "0"),
        (30, "0"),
        (10, "1"),
        (20, "1"),
        (30, "0"),
        (10, "0"),
        (20, "1"),
        (30, "1"),
        (93, "9"),
        (90, "4"),
        (90, "0"),
        (90, "1"),
        (90, "2"),
        (90, "3"),
        (90, "3"),
        (90, "0"),
        (90, "2"),
        (90, "7"),
        (94, "0"),
        (95, "0"),
        (90, "0"),
    ]));
    assert_eq!(s.vertices.len(), 4);
    assert_eq!(s.counts.faces, 2);
    assert_eq!(s.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    assert!(warned(&s, "uses vertex index 7"));
}

/// BLOCKS with nested INSERTs; expected values from ezdxf 1.4.5: the product of its
/// `Insert.matrix44()` (its `virtual_entities()` cannot represent a rotated
/// non-uniform scale of a nested INSERT and approximates it) and, for the
/// LWPOLYLINE, `virtual_entities()` / `vertices_in_wcs()`.
const BLOCKS: &[(i32, &str)] = &[
    (0, "SECTION"),
    (2, "BLOCKS"),
    (0, "BLOCK"),
    (2, "INNER"),
    (70, "0"),
    (10, "1"),
    (20, "2"),
    (30, "3"),
    (0, "POINT"),
    (10, "1"),
    (20, "2"),
    (30, "3"),
    (0, "LINE"),
    (10, "2"),
    (20, "2"),
    (30, "3"),
    (11, "1"),
    (21, "5"),
    (31, "7"),
    (0, "ENDBLK"),
    (0, "BLOCK"),
    (2, "OUTER"),
    (70, "0"),
    (10, "10"),
    (20, "0"),
    (30, "0"),
    (0, "INSERT"),
    (2, "INNER"),
    (10, "10"),
    (20, "1"),
    (30, "0"),
    (41, "2"),
    (42, "3"),
    (43, "-1"),
    (50, "30"),
    (0, "LWPOLYLINE"),
    (100, "AcDbPolyline"),
    (90, "3"),
    (70, "0"),
    (38, "2"),
    (10, "10"),
    (20, "0"),
    (10, "11"),
    (20, "0"),
    (10, "11"),
    (20, "1"),
    (210, "0"),
    (220, "1"),
    (230, "0"),
    (0, "ENDBLK"),
    (0, "ENDSEC"),
];

#[test]
fn insert_nested_transform_matches_ezdxf() {
    let mut p = BLOCKS.to_vec();
    p.extend_from_slice(&entities(&[
        (0, "INSERT"),
        (2, "outer"),
        (10, "100"),
        (20, "200"),
        (30, "300"),
        (41, "0.5"),
        (42, "1.5"),
        (43, "2"),
        (50, "45"),
        (210, "0.3"),
        (220, "-0.4"),
        (230, "0.866"),
    ]));
    let s = ok(&p);
    let want = [
        DVec3::new(64.68003446219437, 78.65885376410775, 360.33825761476123),
        DVec3::new(63.45207740508138, 79.54898361345177, 361.17479232246507),
        DVec3::new(50.92462168161528, 80.56937390560836, 356.7481974446804),
        DVec3::new(61.29772859350592, 69.61571494961697, 357.33298767805263),
        DVec3::new(61.19859626445643, 69.15863573736081, 357.1562070935403),
        DVec3::new(61.79860946489205, 68.35861813677998, 358.8882451987978),
    ];
    assert_eq!(s.vertices.len(), want.len());
    for (a, b) in s.vertices.iter().zip(want) {
        assert!(close(*a, b), "{a} vs {b}");
    }
    assert_eq!((s.counts.points, s.counts.segments), (1, 3));
}

#[test]
fn minsert_array() {
    let mut p = BLOCKS.to_vec();
    p.extend_from_slice(&entities(&[
        (0, "INSERT"),
        (2, "INNER"),
        (10, "0"),
        (20, "0"),
        (30, "0"),
        (50, "90"),
        (70, "2"),
        (71, "2"),
        (44, "10"),
        (45, "20"),
    ]));
    let s = ok(&p);
    let want = [
        (0.0, 0.0, 0.0),
        (0.0, 1.0, 0.0),
        (-3.0, 0.0, 4.0),
        (0.0, 10.0, 0.0),
        (0.0, 11.0, 0.0),
        (-3.0, 10.0, 4.0),
        (-20.0, 0.0, 0.0),
        (-20.0, 1.0, 0.0),
        (-23.0, 0.0, 4.0),
        (-20.0, 10.0, 0.0),
        (-20.0, 11.0, 0.0),
        (-23.0, 10.0, 4.0),
    ];
    assert_eq!(s.vertices.len(), 12);
    for (a, b) in s.vertices.iter().zip(want) {
        assert!((*a - DVec3::from(b)).length() < 1e-12, "{a} vs {b:?}");
    }
}

#[test]
fn mirrored_insert_keeps_face_sides() {
    let p = [
        vec![(0, "SECTION"), (2, "BLOCKS"), (0, "BLOCK"), (2, "F"), (10, "0"), (20, "0"), (30, "0")],
        LINE_AND_FACES[9..23].to_vec(),
        vec![(0, "ENDBLK"), (0, "ENDSEC")],
        entities(&[(0, "INSERT"), (2, "F"), (41, "-1"), (0, "INSERT"), (2, "F")]),
    ]
    .concat();
    let s = ok(&p);
    assert_eq!(s.triangles, vec![[0, 2, 1], [0, 3, 4]]);
    let n = |t: [u32; 3]| {
        let v = |i: u32| s.vertices[i as usize];
        (v(t[1]) - v(t[0])).cross(v(t[2]) - v(t[0]))
    };
    assert_eq!(n(s.triangles[0]), n(s.triangles[1]));
}

#[test]
fn block_cycles_depth_and_bombs_end() {
    // A inserts B, B inserts A; model space inserts A.
    let p = [
        vec![(0, "SECTION"), (2, "BLOCKS")],
        vec![(0, "BLOCK"), (2, "A"), (0, "POINT"), (10, "1"), (0, "INSERT"), (2, "B"), (0, "ENDBLK")],
        vec![(0, "BLOCK"), (2, "B"), (0, "INSERT"), (5, "77"), (2, "A"), (0, "ENDBLK")],
        vec![(0, "ENDSEC")],
        entities(&[(0, "INSERT"), (2, "A"), (0, "INSERT"), (2, "MISSING")]),
    ]
    .concat();
    let s = ok(&p);
    assert_eq!(s.vertices.len(), 1);
    let w = s.warnings.iter().find(|w| w.message.contains("inserts itself")).unwrap();
    assert_eq!(w.entity.as_deref(), Some("INSERT #77"));
    assert!(warned(&s, "'MISSING', which is not defined"));

    // A chain of 40 blocks, each inserting the next: cut at depth 32.
    let names: Vec<String> = (0..40).map(|i| format!("B{i}")).collect();
    let mut text = String::from("0\nSECTION\n2\nBLOCKS\n");
    for i in 0..40 {
        text.push_str(&format!("0\nBLOCK\n2\n{}\n0\nPOINT\n10\n{i}\n", names[i]));
        if i + 1 < 40 {
            text.push_str(&format!("0\nINSERT\n2\n{}\n", names[i + 1]));
        }
        text.push_str("0\nENDBLK\n");
    }
    text.push_str("0\nENDSEC\n0\nSECTION\n2\nENTITIES\n0\nINSERT\n2\nB0\n0\nENDSEC\n0\nEOF\n");
    let s = read("t.dxf", text.as_bytes()).unwrap();
    assert_eq!(s.vertices.len(), 32);
    assert!(warned(&s, "nested more than 32 blocks deep"));

    // 10 x 10 arrays nested 7 deep would be 10^14 instances: refused, quickly.
    let mut text = String::from("0\nSECTION\n2\nBLOCKS\n");
    for i in 0..7 {
        text.push_str(&format!("0\nBLOCK\n2\nN{i}\n0\nPOINT\n"));
        text.push_str(&format!("0\nINSERT\n2\nN{}\n70\n10\n71\n10\n", i + 1));
        text.push_str("0\nENDBLK\n");
    }
    text.push_str("0\nBLOCK\n2\nN7\n0\nPOINT\n0\nENDBLK\n0\nENDSEC\n0\nSECTION\n2\nENTITIES\n0\nINSERT\n2\nN0\n0\nENDSEC\n0\nEOF\n");
    let e = read("t.dxf", text.as_bytes()).unwrap_err();
    assert!(e.message.contains("block instances"), "{e}");

    // 10 INSERTs a block, 30 blocks deep: 10^30 paths, sized up in linear time.
    let mut text = String::from("0\nSECTION\n2\nBLOCKS\n");
    for i in 0..30 {
        text.push_str(&format!("0\nBLOCK\n2\nW{i}\n0\nPOINT\n"));
        for _ in 0..10 {
            text.push_str(&format!("0\nINSERT\n2\nW{}\n", i + 1));
        }
        text.push_str("0\nENDBLK\n");
    }
    text.push_str("0\nENDSEC\n0\nSECTION\n2\nENTITIES\n0\nINSERT\n2\nW0\n0\nENDSEC\n0\nEOF\n");
    let t = std::time::Instant::now();
    let e = read("t.dxf", text.as_bytes()).unwrap_err();
    assert!(e.message.contains("block instances"), "{e}");
    assert!(t.elapsed().as_secs() < 2);
}

#[test]
fn unsupported_entities_are_grouped() {
    let s = ok(&entities(&[
        (0, "3DSOLID"),
        (0, "RAY"),
        (0, "3DSOLID"),
        (0, "DIMENSION"),
        (0, "3DSOLID"),
        (0, "DIMENSION"),
        (0, "POINT"),
        (0, "TEXT"),
        (67, "1"),
        (0, "POINT"),
        (67, "1"),
    ]));
    assert_eq!(s.counts.skipped, 8);
    assert_eq!(s.vertices.len(), 1);
    assert!(
        s.warnings[0].message.starts_with("skipped 3 3DSOLID, 1 RAY, 2 DIMENSION (not supported"),
        "{:?}",
        s.warnings
    );
    assert!(warned(&s, "skipped 2 entities in paper space"));
}

#[test]
fn many_unknown_types_stay_one_short_warning() {
    let mut text = String::from("0\nSECTION\n2\nENTITIES\n");
    for i in 0..20_000 {
        text.push_str(&format!("0\nJUNK{i}\n"));
    }
    text.push_str("0\nENDSEC\n0\nEOF\n");
    let s = read("t.dxf", text.as_bytes()).unwrap();
    assert_eq!(s.counts.skipped, 20_000);
    assert!(s.warnings[0].message.contains("19976 of 19976 other types"), "{}", s.warnings[0]);
    assert!(s.warnings[0].message.len() < 1000);
}

#[test]
fn headerless_and_unterminated_files() {
    // Only an ENTITIES section, LF line ends, no EOF: read, with a warning.
    let s = read("t.dxf", b"0\nSECTION\n2\nENTITIES\n0\nPOINT\n10\n1\n20\n2\n30\n3\n0\nENDSEC\n").unwrap();
    assert_eq!(s.vertices, vec![DVec3::new(1.0, 2.0, 3.0)]);
    assert!(warned(&s, "no '0 EOF' record"));
    // Cut inside a section: an error that says so, at the end of the file.
    let e = read("t.dxf", b"0\nSECTION\n2\nENTITIES\n0\nPOINT\n10\n1\n").unwrap_err();
    assert_eq!(e.line, Some(9));
    assert!(e.message.starts_with("line 9: the file ends inside its ENTITIES section"), "{e}");
    // A POLYLINE cut off before SEQEND keeps its vertices.
    let s = read("t.dxf", b"0\nSECTION\n2\nENTITIES\n0\nPOLYLINE\n70\n8\n0\nVERTEX\n10\n1\n0\nVERTEX\n10\n2\n0\nENDSEC\n0\nEOF\n").unwrap();
    assert_eq!(s.vertices.len(), 2);
    assert!(warned(&s, "not closed by SEQEND (ENDSEC follows"));
    // Duplicate handles do not matter.
    let s = ok(&entities(&[(0, "POINT"), (5, "1"), (10, "1"), (0, "POINT"), (5, "1"), (10, "2")]));
    assert_eq!(s.vertices.len(), 2);
    // Empty input, or only comments: an error.
    assert!(read("t.dxf", b"").unwrap_err().message.starts_with("the file is empty"));
    assert!(read("t.dxf", b" \r\n").unwrap_err().message.starts_with("the file is empty"));
    let e = read("t.dxf", b"999\njust a comment\n").unwrap_err();
    assert!(e.message.contains("no DXF sections or entities"), "{e}");
}

#[test]
fn errors_name_line_entity_and_code() {
    let mut p = entities(&[(0, "LINE"), (5, "2F"), (10, "1"), (20, "nan"), (30, "0")]);
    p.insert(0, (999, "made by hand"));
    let e = read("t.dxf", &ascii(&p)).unwrap_err();
    assert_eq!(e.line, Some(13));
    assert_eq!(e.entity.as_deref(), Some("LINE #2F"));
    assert!(e.message.starts_with("line 13: group 20 is 'nan': coordinates must be finite"), "{}", e.message);
    assert_eq!(
        e.to_string(),
        "t.dxf:13 (LINE #2F): line 13: group 20 is 'nan': coordinates must be finite numbers (NaN \
         and infinity are not allowed); fix the value or delete the entity"
    );
    let e = read("t.dxf", b"0\nSECTION\n2\nENTITIES\n0\nPOINT\n10\nabc\n").unwrap_err();
    assert_eq!(e.line, Some(7));
    assert!(e.message.contains("'abc', not a number"));
    let e = read("t.dxf", b"0\nSECTION\n2\nENTITIES\n0\nPOINT\n10\n1e999\n").unwrap_err();
    assert!(e.message.contains("finite"));
    let e = read("t.dxf", b"0\nSECTION\n2\nENTITIES\n0\nPOINT\nten\n1\n").unwrap_err();
    assert_eq!(e.line, Some(7));
    assert!(e.message.contains("expected a DXF group code"));
    let e = read("t.dxf", b"AutoCAD Binary DXF\r\n\x1a").unwrap_err();
    assert!(e.message.contains("sentinel"));
}

#[test]
fn a_3dface_with_any_repeated_corner_is_one_triangle() {
    let face = |c: [[&'static str; 3]; 4]| {
        let mut v = vec![(0, "3DFACE")];
        for (i, p) in c.iter().enumerate() {
            for (k, x) in p.iter().enumerate() {
                v.push((10 * (k as i32 + 1) + i as i32, *x));
            }
        }
        v
    };
    let (a, b, c) = (["0", "0", "0"], ["4", "0", "0"], ["0", "3", "1"]);
    for corners in [[a, b, c, c], [a, b, c, a], [a, b, b, c], [a, a, b, c], [a, b, a, c]] {
        let s = ok(&entities(&face(corners)));
        assert_eq!(s.counts.faces, 1);
        assert_eq!(s.triangles.len(), 1, "{corners:?}");
        assert_eq!(s.vertices.len(), 3);
        assert!(s.warnings.is_empty(), "{corners:?}: {:?}", s.warnings);
    }
    // Two distinct corners: no area, one warning.
    let s = ok(&entities(&face([a, b, a, b])));
    assert!(s.triangles.is_empty());
    assert!(warned(&s, "zero-area triangle of a 3DFACE"));
}

#[test]
fn curves_become_points_at_the_chord_tolerance_or_are_counted_and_skipped() {
    let body = [
        (0, "CIRCLE"),
        (10, "100"),
        (20, "200"),
        (30, "5"),
        (40, "10"),
        (0, "ARC"),
        (10, "0"),
        (20, "0"),
        (30, "0"),
        (40, "10"),
        (50, "0"),
        (51, "90"),
        // A circle in a plane facing +x: its OCS (x, y) span world (y, z).
        (0, "CIRCLE"),
        (10, "0"),
        (20, "0"),
        (30, "7"),
        (40, "2"),
        (210, "1"),
        (220, "0"),
        (230, "0"),
        (0, "ELLIPSE"),
        (10, "0"),
        (20, "0"),
        (30, "0"),
        (11, "10"),
        (21, "0"),
        (31, "0"),
        (40, "0.5"),
        (41, "0"),
        (42, "6.283185307179586"),
        (0, "LWPOLYLINE"),
        (100, "AcDbPolyline"),
        (90, "2"),
        (10, "0"),
        (20, "0"),
        (42, "1"),
        (10, "2"),
        (20, "0"),
    ];
    let skipped = ok(&entities(&body));
    assert_eq!(skipped.counts.curves, 4);
    assert_eq!(skipped.counts.skipped, 4);
    assert_eq!(skipped.vertices.len(), 2, "the polyline's two vertices");
    assert!(
        warned(&skipped, "skipped 4 curves (2 CIRCLE, 1 ARC, 1 ELLIPSE): give a chord tolerance"),
        "{:?}",
        skipped.warnings
    );
    assert!(warned(&skipped, "arcs read as straight segments"));

    let opts = crate::read::ReadOptions { chord: Some(0.01), ..Default::default() };
    let s = super::read_with("t.dxf", &ascii(&entities(&body)), &opts, &mut crate::NoProgress).unwrap();
    assert_eq!(s.counts.curves, 4);
    assert_eq!(s.counts.skipped, 0);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let near = |p: DVec3, c: DVec3, r: f64| ((p - c).length() - r).abs() < 1e-9;
    let circle: Vec<&DVec3> = s.vertices.iter().filter(|v| v.z == 5.0).collect();
    assert!(circle.len() > 50 && circle.iter().all(|v| near(**v, DVec3::new(100.0, 200.0, 5.0), 10.0)));
    let facing_x: Vec<&DVec3> = s.vertices.iter().filter(|v| (v.x - 7.0).abs() < 1e-12).collect();
    assert!(facing_x.len() > 10 && facing_x.iter().all(|v| near(**v, DVec3::new(7.0, 0.0, 0.0), 2.0)));
    // The bulge of 1 from (0,0) to (2,0) is a half circle through (1,-1).
    assert!(s.vertices.iter().any(|v| (*v - DVec3::new(1.0, -1.0, 0.0)).length() < 0.01));
    let e = super::read_with(
        "t.dxf",
        &ascii(&entities(&body)),
        &{
            let mut o = opts.clone();
            o.chord = Some(0.0);
            o
        },
        &mut crate::NoProgress,
    )
    .unwrap_err();
    assert!(e.message.contains("chord tolerance 0"), "{e}");
}

#[test]
fn not_a_dxf_says_so_printably() {
    let e = read("t.dxf", b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR").unwrap_err();
    assert_eq!(e.line, Some(1));
    assert!(e.message.contains("the file is not a DXF") && e.message.contains("looks like an image"), "{e}");
    assert!(e.message.chars().all(|c| !c.is_control()), "{e:?}");
    let e = read("t.dxf", b"LASF\x01\x02 whatever").unwrap_err();
    assert!(e.message.contains("LAS/LAZ"), "{e}");
    let e = read("t.dxf", b"1.0 2.0 3.0\n4 5 6\n").unwrap_err();
    assert!(e.message.contains("not a DXF"), "{e}");
    let e = read("t.dxf", b"0\nSECTION\n2\nENTITIES\n0\nPOINT\n10\n1e300\n").unwrap_err();
    assert!(e.message.contains("beyond +-1e12"), "{e}");
}
