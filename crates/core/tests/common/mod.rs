//! Generators shared by the integration tests: a wall of faces, and the same wall as a
//! 3DFACE DXF and as Surpac string/DTM pairs (text and binary), written in the layouts
//! the readers document (northing before easting).

#![allow(dead_code)] // each test file uses some of them
#![allow(clippy::unwrap_used)] // test generators: a failure should stop the test

use quarry_core::DVec3;

pub mod broken;
pub mod mutate;

/// The bytes of `rel` under ../shared/data (read in place), or `None` after saying on
/// stderr that the test skips because the folder or the file is absent.
pub fn data(rel: &str) -> Option<Vec<u8>> {
    let path =
        std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data")).join(rel);
    match std::fs::read(&path) {
        Ok(b) => Some(b),
        Err(_) => {
            eprintln!("skipped: ../shared/data is absent ({} not found)", path.display());
            None
        }
    }
}

/// A DXF of blocks (nested, one unused), an INSERT with scale, rotation, array and
/// extrusion, a polyface mesh with invisible edges, a polygon mesh, LWPOLYLINE, MESH,
/// POINT and CIRCLE.
pub const ENTITIES_DXF: &str = "0\nSECTION\n2\nBLOCKS\n0\nBLOCK\n2\nB\n10\n1\n20\n1\n30\n0\n0\n3DFACE\n10\n0\n20\n0\n30\n0\n\
    11\n1\n21\n0\n31\n0\n12\n1\n22\n1\n32\n0\n13\n0\n23\n1\n33\n1\n0\nINSERT\n2\nC\n0\nENDBLK\n\
    0\nBLOCK\n2\nC\n0\nLINE\n10\n0\n11\n1\n0\nENDBLK\n0\nENDSEC\n0\nSECTION\n2\nENTITIES\n\
    0\nINSERT\n2\nB\n10\n5\n20\n5\n41\n2\n50\n30\n70\n3\n71\n2\n44\n10\n45\n10\n210\n0\n220\n1\n230\n1\n\
    0\nPOLYLINE\n66\n1\n70\n64\n0\nVERTEX\n10\n0\n70\n192\n0\nVERTEX\n10\n1\n70\n192\n0\nVERTEX\n20\n1\n70\n192\n\
    0\nVERTEX\n70\n128\n71\n1\n72\n-2\n73\n3\n0\nSEQEND\n\
    0\nPOLYLINE\n66\n1\n70\n16\n71\n2\n72\n2\n0\nVERTEX\n10\n0\n0\nVERTEX\n10\n1\n0\nVERTEX\n20\n1\n0\nVERTEX\n10\n1\n20\n1\n0\nSEQEND\n\
    0\nLWPOLYLINE\n100\nAcDbPolyline\n90\n2\n38\n3\n10\n1\n20\n2\n10\n3\n20\n4\n\
    0\nMESH\n100\nAcDbSubDMesh\n92\n3\n10\n0\n20\n0\n30\n0\n10\n1\n20\n0\n30\n0\n10\n0\n20\n1\n30\n0\n93\n4\n90\n3\n90\n0\n90\n1\n90\n2\n\
    0\nPOINT\n10\n1\n20\n2\n30\n3\n0\nCIRCLE\n10\n0\n40\n1\n0\nENDSEC\n0\nEOF\n";

/// A curved wall of `n` x `n` quads on UTM-sized coordinates: (vertices, triangles).
pub fn wall(n: usize) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    wall_of(n, 7.5, 6.0)
}

/// The same with quads of `dx` x `dy`.
pub fn wall_of(n: usize, dx: f64, dy: f64) -> (Vec<DVec3>, Vec<[u32; 3]>) {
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
pub fn dxf(v: &[DVec3], t: &[[u32; 3]]) -> Vec<u8> {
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
pub fn surpac_text(v: &[DVec3], t: &[[u32; 3]]) -> (Vec<u8>, Vec<u8>) {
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
pub fn surpac_binary(v: &[DVec3], t: &[[u32; 3]]) -> (Vec<u8>, Vec<u8>) {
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
