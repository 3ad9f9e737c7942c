//! The text forms: comma-separated records, one a line.

use super::{Record, Strings, Tin, Triangle};
use crate::geom::DVec3;
use crate::read::{ReadError, shown};
use crate::survey::Warning;

/// A plain number (`6772156.548`, `1e5`); `None` for text.
pub(super) fn number(f: &[u8]) -> Option<f64> {
    std::str::from_utf8(f).ok()?.trim().parse::<f64>().ok()
}

/// An integer (`511`, also `511.0`).
pub(super) fn integer(f: &[u8]) -> Option<i64> {
    let s = std::str::from_utf8(f).ok()?.trim();
    s.parse::<i64>().ok().or_else(|| {
        let x = s.parse::<f64>().ok()?;
        (x.is_finite() && x.fract() == 0.0 && x.abs() < 9.0e15).then_some(x as i64)
    })
}

/// Lines of `bytes` (BOM and `\r` dropped) with their 1-based numbers.
fn lines(bytes: &[u8]) -> impl Iterator<Item = (usize, &[u8])> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    bytes.split(|&b| b == b'\n').enumerate().map(|(i, l)| (i + 1, l.strip_suffix(b"\r").unwrap_or(l)))
}

fn fields(line: &[u8]) -> Vec<&[u8]> {
    line.split(|&b| b == b',').map(<[u8]>::trim_ascii).collect()
}

fn err(file: &str, line: usize, message: String) -> ReadError {
    ReadError {
        file: file.into(),
        line: Some(line),
        entity: None,
        message: format!("line {line}: {message}"),
    }
}

/// The number of the last line when the file does not end with a line end (it may
/// have been cut there).
fn cut_line(bytes: &[u8]) -> Option<usize> {
    (!bytes.is_empty() && !bytes.ends_with(b"\n")).then(|| bytes.iter().filter(|&&b| b == b'\n').count() + 1)
}

/// `message`, plus that the file was cut, when `line` is its unfinished last line.
pub(crate) fn cut_note(bytes: &[u8], line: usize, message: String) -> String {
    if cut_line(bytes) == Some(line) {
        format!("{message}; the file ends in the middle of this record: it is truncated, export it again")
    } else {
        message
    }
}

/// A text string file.
pub(super) fn strings(name: &str, bytes: &[u8]) -> Result<Strings, ReadError> {
    let mut out = Strings::default();
    let mut it = lines(bytes);
    match it.next() {
        Some((_, h)) if !h.trim_ascii().is_empty() => {}
        _ => {
            return Err(ReadError {
                file: name.into(),
                line: Some(1),
                entity: None,
                message: "line 1: the file is empty where a Surpac string file starts with its header \
                          record (name, date, purpose, styles)"
                    .into(),
            });
        }
    }
    match it.next() {
        Some((n, axis)) => {
            let f = fields(axis);
            if f.len() < 4 || f[0] != b"0" || f[1..4].iter().any(|v| number(v).is_none()) {
                return Err(err(
                    name,
                    n,
                    format!(
                        "expected the axis record of a Surpac string file ('0, y1, x1, z1, y2, x2, \
                         z2'), found '{}'",
                        shown(axis)
                    ),
                ));
            }
        }
        None => {
            return Err(err(
                name,
                2,
                "the file ends after its header record: a Surpac string file goes on with its axis \
                 record and the points (it is truncated)"
                    .into(),
            ));
        }
    }
    let mut ended = false;
    let mut last = 2;
    for (n, line) in it.by_ref() {
        last = n;
        if line.trim_ascii().is_empty() {
            continue;
        }
        let f = fields(line);
        let string = f.first().and_then(|s| integer(s));
        let coords = if f.len() >= 4 { [number(f[1]), number(f[2]), number(f[3])] } else { [None; 3] };
        let Some(string) = string.filter(|s| (0..=i64::from(u32::MAX)).contains(s)) else {
            return Err(err(
                name,
                n,
                cut_note(
                    bytes,
                    n,
                    format!(
                        "expected a string record 'string, Y, X, Z[, description]' (a string number from \
                     0, then northing, easting and height), found '{}'",
                        shown(line)
                    ),
                ),
            ));
        };
        if string == 0 {
            if f.get(4).is_some_and(|d| d.eq_ignore_ascii_case(b"END")) {
                ended = true;
                break;
            }
            out.records.push(Record { string: 0, p: DVec3::ZERO, pos: n });
            continue;
        }
        let [Some(y), Some(x), Some(z)] = coords else {
            return Err(err(
                name,
                n,
                cut_note(
                    bytes,
                    n,
                    format!(
                        "string {string}: expected Y, X and Z numbers after the string number \
                         (northing before easting), found '{}'",
                        shown(line)
                    ),
                ),
            ));
        };
        if let Some(bad) = [y, x, z].iter().position(|&v| !crate::read::survey_sized(v)) {
            return Err(err(
                name,
                n,
                format!(
                    "string {string}: {} is not a finite number of survey size in '{}' (NaN, \
                     infinity and values beyond 1e12 are not allowed); fix or delete the record",
                    ["Y (northing)", "X (easting)", "Z"][bad],
                    shown(line)
                ),
            ));
        }
        out.records.push(Record { string: string as u32, p: DVec3::new(x, y, z), pos: n });
    }
    if ended {
        if let Some((n, _)) = it.find(|(_, l)| !l.trim_ascii().is_empty()) {
            out.warnings.push(Warning {
                source: name.into(),
                line: Some(n),
                entity: None,
                message: "text after the END record (0, 0.000, 0.000, 0.000, END) was ignored".into(),
            });
        }
    } else {
        match out.records.last() {
            Some(r) if r.string != 0 => {
                return Err(err(
                    name,
                    last,
                    format!(
                        "the file ends inside string {} without its END record (0, 0.000, 0.000, \
                         0.000, END): it is truncated; export it again",
                        r.string
                    ),
                ));
            }
            _ => out.warnings.push(Warning::new(
                name,
                "the file has no END record (0, 0.000, 0.000, 0.000, END) after its last segment: \
                 it may be truncated",
            )),
        }
    }
    Ok(out)
}

/// A text DTM.
pub(super) fn tin(name: &str, bytes: &[u8]) -> Result<Tin, ReadError> {
    let mut out = Tin::default();
    let mut it = lines(bytes);
    let Some((_, header)) = it.next() else {
        return Err(err(name, 1, "the file is empty".into()));
    };
    out.companion = super::companion(header).unwrap_or_default();
    let mut in_tris = false;
    let mut ended = false;
    let mut last = 1;
    for (n, line) in it.by_ref() {
        last = n;
        let t = line.trim_ascii();
        if t.is_empty() {
            continue;
        }
        let f = fields(t);
        let head = f[0].to_ascii_uppercase();
        match head.as_slice() {
            b"OBJECT" => continue,
            b"TRISOLATION" => {
                in_tris = true;
                continue;
            }
            b"END" => {
                ended = true;
                break;
            }
            _ => {}
        }
        if !in_tris {
            // String records before the first TRISOLATION (a boundary string and the
            // `0, 0.000, 0.000, 0.000, END` record that closes it).
            if f.len() >= 4 && integer(f[0]).is_some() && f[1..4].iter().all(|v| number(v).is_some()) {
                continue;
            }
            return Err(err(
                name,
                n,
                format!(
                    "expected OBJECT or TRISOLATION before the triangles of a Surpac DTM, found '{}'",
                    shown(t)
                ),
            ));
        }
        let ints: Vec<Option<i64>> = f.iter().take(4).map(|v| integer(v)).collect();
        let (Some(id), Some(a), Some(b), Some(c)) = (
            ints.first().copied().flatten(),
            ints.get(1).copied().flatten(),
            ints.get(2).copied().flatten(),
            ints.get(3).copied().flatten(),
        ) else {
            return Err(err(
                name,
                n,
                format!(
                    "expected a triangle record 'id, p1, p2, p3, n1, n2, n3' (integers), found '{}'",
                    shown(t)
                ),
            ));
        };
        if id == 0 {
            // `0, ...` between TRISOLATIONs: a separator, no triangle.
            continue;
        }
        out.triangles.push(Triangle { id, points: [a, b, c], pos: n });
    }
    if !ended {
        return Err(err(
            name,
            last,
            "the DTM ends without its END record: it is truncated; export it again".into(),
        ));
    }
    if !in_tris {
        out.warnings.push(Warning::new(name, "the DTM has no TRISOLATION: it holds no triangles"));
    }
    Ok(out)
}
