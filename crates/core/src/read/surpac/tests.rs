use super::*;

const TEXT: &str = "pit,05-Jan-26,TEST,310\n\
0,     6772156.548,      478296.203,         310.000,           0.000,           0.000,           0.000\n\
511, 6772122.145, 478337.755, 310.000, S4_310_511,132414.6 BCM\n\
511, 6772221.268, 478419.824, 311.000, S4_310_511,132414.6 BCM\n\
511, 6772290.873, 478376.293, 312.000, S4_310_511\n\
0, 0.000, 0.000, 0.000,\n\
7, 6772000.0, 478000.0, 300.0\n\
0, 0.000, 0.000, 0.000,\n\
0, 0.000, 0.000, 0.000, END\n";

#[test]
fn text_strings_keep_northing_before_easting() {
    let s = read_str("pit.str", TEXT.as_bytes()).unwrap();
    assert_eq!(s.vertices.len(), 4);
    assert_eq!(s.vertices[0], DVec3::new(478337.755, 6772122.145, 310.0));
    assert_eq!(s.counts.polylines, 1);
    assert_eq!(s.counts.segments, 2);
    assert_eq!(s.counts.points, 1, "a one-point string is a spot height");
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
}

/// The binary form of a list of records (string, Y, X, Z, description).
pub(crate) fn binary_strings(records: &[(u32, [f64; 3], &str)]) -> Vec<u8> {
    let mut b = b"pit,05-Jan-26,TEST,310\r\n0, 0.000, 0.000, 0.000, 0.000, 0.000, 0.000\r\n".to_vec();
    b.extend_from_slice(&[0; 5]);
    for (s, p, d) in records {
        b.extend_from_slice(&s.to_be_bytes());
        for v in p {
            b.extend_from_slice(&v.to_be_bytes());
        }
        b.extend_from_slice(d.as_bytes());
        b.push(0);
    }
    b.extend_from_slice(&[0; 28]);
    b.extend_from_slice(b"END\0");
    b
}

#[test]
fn binary_strings_match_text() {
    let recs = [
        (511, [6772122.145, 478337.755, 310.0], "S4_310_511,132414.6 BCM"),
        (511, [6772221.268, 478419.824, 311.0], "S4"),
        (511, [6772290.873, 478376.293, 312.0], ""),
        (0, [0.0; 3], ""),
        (7, [6772000.0, 478000.0, 300.0], ""),
        (0, [0.0; 3], ""),
    ];
    let b = binary_strings(&recs);
    assert!(looks_like_strings(&b));
    let s = read_str("pit.str", &b).unwrap();
    let t = read_str("pit.str", TEXT.as_bytes()).unwrap();
    assert_eq!(s.vertices, t.vertices);
    assert_eq!(s.counts, t.counts);
    // Cut in the middle of a record: the byte offset of that record.
    let cut = &b[..b.len() - 60];
    let e = read_str("pit.str", cut).unwrap_err();
    assert!(e.message.contains("is cut off") || e.message.contains("ends inside"), "{e}");
    assert!(e.message.starts_with("at byte offset "), "{e}");
    let mut nan = b.clone();
    let at = nan.len() - 32 - 29 - 29 + 4; // Y of string 7's point
    nan[at..at + 8].copy_from_slice(&f64::NAN.to_be_bytes());
    let e = read_str("pit.str", &nan).unwrap_err();
    assert!(e.message.contains("not a finite number"), "{e}");
}

#[test]
fn text_errors_name_the_line() {
    let e = read_str("pit.str", b"pit\n0, 0, 0, 0\n511, 1, abc, 3\n").unwrap_err();
    assert_eq!(e.line, Some(3));
    assert!(e.message.contains("northing before easting"), "{e}");
    let e = read_str("pit.str", b"pit\n0, 0, 0, 0\n511, 1, 2, 3\n511, 1, 2, 4\n").unwrap_err();
    assert!(e.message.contains("ends inside string 511"), "{e}");
    let e = read_str("pit.str", b"").unwrap_err();
    assert_eq!(e.line, Some(1));
    let e = read_str("pit.str", b"pit\n1, 2, 3, 4\n").unwrap_err();
    assert!(e.message.contains("axis record"), "{e}");
    let e = read_str("pit.str", b"pit\n0, 0, 0, 0\n511, 1, nan, 3\n").unwrap_err();
    assert!(e.message.contains("X (easting) is not a finite number"), "{e}");
}

const DTM: &str = "pit.str,05-Jan-26\n0, 0.000, 0.000, 0.000, END\nOBJECT, 1,\nTRISOLATION, 1, neighbours=no,validated=true,closed=no\n1, 1, 2, 3, 0, 0, 0,\n2, 1, 3, 4, 0, 0, 0,\nEND\n";

#[test]
fn a_text_pair_gives_the_faces_on_the_string_points() {
    let s = read_pair("pit.dtm", DTM.as_bytes(), "pit.str", TEXT.as_bytes()).unwrap();
    assert_eq!(s.vertices.len(), 4);
    assert_eq!(s.counts.faces, 2);
    // Point 4 is string 7's point: counted without the segment end before it.
    assert_eq!(s.triangles, [[0, 1, 2], [0, 2, 3]]);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    assert_eq!(companion(DTM.as_bytes()).as_deref(), Some("pit.str"));
    // Numbering every record: the reader notices and warns.
    let rec = DTM.replace("2, 1, 3, 4,", "2, 1, 3, 5,");
    let s = read_pair("pit.dtm", rec.as_bytes(), "pit.str", TEXT.as_bytes()).unwrap();
    assert_eq!(s.triangles, [[0, 1, 2], [0, 2, 3]]);
    assert!(s.warnings[0].message.contains("segment-end records included"), "{:?}", s.warnings);
    let wrong = DTM.replace("2, 1, 3, 4,", "2, 1, 3, 99,");
    let e = read_pair("pit.dtm", wrong.as_bytes(), "pit.str", TEXT.as_bytes()).unwrap_err();
    assert!(e.message.contains("uses point 99") && e.message.contains("does not belong"), "{e}");
    assert_eq!(e.line, Some(6));
    let cut = &DTM[..DTM.len() - 4];
    let e = read_pair("pit.dtm", cut.as_bytes(), "pit.str", TEXT.as_bytes()).unwrap_err();
    assert!(e.message.contains("truncated"), "{e}");
}
