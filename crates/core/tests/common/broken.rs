//! The corpus of broken files (generated from good ones of our own), shared by the core's
//! reader and pipeline test and the command-line test.

use super::{dxf, surpac_binary, surpac_text, wall};
use quarry_core::demo::{self, PitOptions};

/// One broken file: its name, bytes, and words its message must hold.
pub struct Case {
    /// File name.
    pub name: String,
    /// Its bytes.
    pub bytes: Vec<u8>,
    /// Words its message must hold.
    pub expect: Vec<&'static str>,
    /// Inputs given with it (a DTM's string file).
    pub with: Vec<(String, Vec<u8>)>,
}

fn case(name: &str, bytes: impl Into<Vec<u8>>, expect: &[&'static str]) -> Case {
    Case { name: name.into(), bytes: bytes.into(), expect: expect.to_vec(), with: Vec::new() }
}

/// Cut `b` at byte `n` (from the start).
fn cut(b: &[u8], n: usize) -> Vec<u8> {
    b[..n.min(b.len())].to_vec()
}

/// `b` with its first `from` replaced by `to`.
fn replace(b: &[u8], from: &str, to: &str) -> Vec<u8> {
    let s = String::from_utf8_lossy(b);
    assert!(s.contains(from), "the base file holds no '{from}'");
    s.replacen(from, to, 1).into_bytes()
}

/// Bytes that look random (xorshift), seeded.
fn noise(n: usize, mut x: u64) -> Vec<u8> {
    (0..n)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 29) as u8
        })
        .collect()
}

/// Binary DXF of the wall's first faces (2-byte group codes, R2000 style).
fn binary_dxf(ascii: &[u8]) -> Vec<u8> {
    let text = String::from_utf8_lossy(ascii);
    let lines: Vec<&str> = text.lines().collect();
    let mut b = b"AutoCAD Binary DXF\r\n\x1a\0".to_vec();
    for pair in lines.chunks(2) {
        let code: i16 = pair[0].trim().parse().unwrap();
        b.extend_from_slice(&code.to_le_bytes());
        match code {
            10..=39 => b.extend_from_slice(&pair[1].trim().parse::<f64>().unwrap().to_le_bytes()),
            _ => {
                b.extend_from_slice(pair[1].as_bytes());
                b.push(0);
            }
        }
    }
    b
}

/// The broken files.
pub fn cases() -> Vec<Case> {
    let (v, t) = wall(4);
    let good_dxf = dxf(&v, &t);
    let n = good_dxf.len();
    let bin = binary_dxf(&good_dxf);
    let pit = demo::pit(&PitOptions { grid: 12, ..Default::default() });
    let pts = demo::pit_points(&PitOptions { grid: 12, ..Default::default() });
    let las = demo::las(&pts, &[], false).unwrap();
    let laz = demo::las(&pts, &[], true).unwrap();
    let (str_text, dtm_text) = surpac_text(&v, &t);
    let (str_bin, dtm_bin) = surpac_binary(&v, &t);
    let mut out = vec![
        // DXF, ASCII
        case("empty.dxf", b"".to_vec(), &["empty", "expected a DXF"]),
        case(
            "cut-in-entities.dxf",
            cut(&good_dxf, n / 2),
            &["ends inside its ENTITIES section", "truncated"],
        ),
        case("cut-in-header.dxf", cut(&good_dxf, 12), &["truncated"]),
        case(
            "cut-after-a-code.dxf",
            b"0\nSECTION\n2\nENTITIES\n0\n3DFACE\n10\n".to_vec(),
            &["group code 10 has no value line", "truncated"],
        ),
        case(
            "wrong-code.dxf",
            replace(&good_dxf, "\n20\n", "\nX20\n"),
            &["expected a DXF group code", "'X20'"],
        ),
        case(
            "code-out-of-range.dxf",
            replace(&good_dxf, "\n20\n", "\n99999\n"),
            &["expected a DXF group code"],
        ),
        case(
            "nan.dxf",
            replace(&good_dxf, "\n20\n6771700.00000000000000000", "\n20\nnan"),
            &["group 20 is 'nan'", "finite"],
        ),
        case(
            "huge.dxf",
            replace(&good_dxf, "\n20\n6771700.00000000000000000", "\n20\n1e300"),
            &["beyond +-1e12"],
        ),
        case(
            "text-in-number.dxf",
            replace(&good_dxf, "\n20\n6771700.00000000000000000", "\n20\nsix million"),
            &["'six million', not a number"],
        ),
        case("random.dxf", noise(3000, 7), &["not a DXF"]),
        case("las-named.dxf", las.clone(), &["not a DXF", "LAS"]),
        // DXF, binary
        case("cut-mid-record.dxf", cut(&bin, bin.len() / 2 + 3), &["byte offset", "truncated"]),
        case("cut-sentinel.dxf", cut(&bin, 20), &["sentinel", "truncated"]),
        // Text points
        case("empty.xyz", b"".to_vec(), &["no points"]),
        case("nan.xyz", replace(&pit, "\n", "\n1.0 nan 2.0\n"), &["coordinate y is not a finite number"]),
        case("huge.xyz", replace(&pit, "\n", "\n1.0 1e300 2.0\n"), &["beyond +-1e12"]),
        case("text-in-number.xyz", replace(&pit, "300.0", "three"), &["expected 3 numbers"]),
        case(
            "ids.xyz",
            b"1 477791.1 6771773.9 297.1\n2 477790.8 6771773.9 297.2\n3 477790.1 6771773.1 297.3\n".to_vec(),
            &["small integers", "columns"],
        ),
        case(
            "binary.xyz",
            noise(2000, 3).iter().map(|&b| if b < 8 { 0 } else { b }).collect::<Vec<u8>>(),
            &["not text"],
        ),
        case(
            "ply-named.xyz",
            b"ply\nformat binary_little_endian 1.0\nelement vertex 1\nend_header\n\0\0\0\0".to_vec(),
            &["expected"],
        ),
        // LAS / LAZ
        case("empty.las", b"".to_vec(), &["expected a LAS file"]),
        case("cut-header.las", cut(&las, 100), &["inside the LAS header", "truncated"]),
        case("cut-points.las", cut(&las, las.len() - 7), &["truncated", "point record 144"]),
        case("not.las", b"x y z\n1 2 3\n".to_vec(), &["expected a LAS file", "LASF"]),
        case("dxf-named.las", good_dxf.clone(), &["expected a LAS file", "ASCII DXF"]),
        case("cut.laz", cut(&laz, laz.len() - 40), &["LAZ", "truncated"]),
        case(
            "nan-scale.las",
            {
                let mut b = las.clone();
                b[131..139].copy_from_slice(&f64::NAN.to_le_bytes());
                b
            },
            &["not a finite number", "damaged"],
        ),
        case(
            "many-points.las",
            {
                let mut b = las.clone();
                b[107..111].copy_from_slice(&1_000_000u32.to_le_bytes());
                b
            },
            &["declares 1000000 points", "truncated"],
        ),
        // Surpac
        case("empty.str", b"".to_vec(), &["empty"]),
        case(
            "cut.str",
            cut(&str_text, str_text.len() / 2),
            &["ends in the middle of this record", "truncated"],
        ),
        case(
            "cut-at-line.str",
            cut(&str_text, str_text.len() / 2 - 60)
                .split_inclusive(|&b| b == b'\n')
                .rev()
                .skip(1)
                .collect::<Vec<_>>()
                .into_iter()
                .rev()
                .flatten()
                .copied()
                .collect::<Vec<u8>>(),
            &["ends inside string 1", "truncated"],
        ),
        case(
            "nan.str",
            replace(&str_text, "1, 6771700.00000000000000000", "1, nan"),
            &["Y (northing) is not a finite number"],
        ),
        case(
            "text-in-number.str",
            replace(&str_text, "1, 6771700.00000000000000000", "1, north"),
            &["expected Y, X and Z numbers"],
        ),
        case("cut-mid-record.str", cut(&str_bin, str_bin.len() / 2), &["byte offset", "truncated"]),
        case("lonely.dtm", dtm_text.clone(), &["'wall.str'", "give both files together"]),
    ];
    let mut bad_id = case(
        "bad-id.dtm",
        replace(&dtm_text, "\n1, 1, 2,", "\n1, 1, 9999,"),
        &["uses point 9999", "does not belong"],
    );
    bad_id.with.push(("wall.str".into(), str_text.clone()));
    out.push(bad_id);
    let mut cut_dtm = case("cut.dtm", cut(&dtm_bin, dtm_bin.len() - 50), &["byte offset", "truncated"]);
    cut_dtm.with.push(("wall.str".into(), str_bin.clone()));
    out.push(cut_dtm);
    // PLY, OBJ, STL
    out.push(case("cut.tss", cut(&quarry_core::write::ply::write_mesh(&v, &t, ""), 300), &["truncated"]));
    out.push(case("empty.ply", b"".to_vec(), &["ply"]));
    out.push(case("nan.obj", b"v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n".to_vec(), &["finite"]));
    out.push(case(
        "cut.stl",
        cut(&[vec![b' '; 80], 5u32.to_le_bytes().to_vec(), vec![0; 120]].concat(), 150),
        &["truncated"],
    ));
    out
}

/// Whether `m` gives a place: a line or a byte offset.
pub fn placed(m: &str) -> bool {
    m.contains("line ") || m.contains("byte offset") || m.contains(":1:") || m.contains("vertex ")
}
