//! Surpac (and Vulcan) string files (`.str`) and their triangulations (`.dtm`), text and
//! binary.
//!
//! A string file holds points in strings: a header record (name, date, purpose, styles),
//! an axis record `0, y1, x1, z1, y2, x2, z2`, then one point a record
//! `string, Y, X, Z[, description...]`: northing before easting. A record whose string
//! number is 0 ends a segment; `0, 0.000, 0.000, 0.000, END` ends the file. The binary
//! form keeps the two text records, then the records as big-endian fields: a `u32`
//! string number, `f64` Y, X, Z and a zero-terminated description.
//!
//! A DTM is the triangulation of a string file: its header record names that file
//! (`pit.str,...`), then `OBJECT` and `TRISOLATION` records and one triangle a record,
//! `id, p1, p2, p3, n1, n2, n3`: p1..p3 are 1-based point numbers in the string file,
//! n1..n3 the neighbouring triangles. A text DTM numbers the points of the string file
//! without its segment-end records, the binary one counts every record (checked on a
//! real pair: read so, none of its 18,528 triangles touches a segment end); the reader
//! takes the numbering under which every triangle names a point and warns when it had
//! to use the other one. The binary DTM also carries the boundary string of the
//! triangulation (points of the string file): it is checked, not added again.
//!
//! A DTM without its string file cannot be read: [`companion`] gives the name the DTM
//! asks for, [`read_pair`] reads the two together.

mod binary;
mod text;

pub(crate) use text::cut_note;

use super::{ReadError, shown};
use crate::geom::DVec3;
use crate::survey::{Survey, SurveyCounts, Warning};

/// One record of a string file: a point, or the end of a segment (`string == 0`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Record {
    /// String number; 0 ends a segment.
    pub string: u32,
    /// x = easting (the file's second field), y = northing (its first), z.
    pub p: DVec3,
    /// 1-based line (text) or byte offset + 1 (binary) of the record.
    pub pos: usize,
}

/// A string file as read.
#[derive(Debug, Default)]
pub(crate) struct Strings {
    /// Every record after the axis record, up to (not including) the END record.
    pub records: Vec<Record>,
    /// Recoverable problems.
    pub warnings: Vec<Warning>,
}

/// One triangle of a DTM.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Triangle {
    /// Its number in the file.
    pub id: i64,
    /// 1-based point numbers.
    pub points: [i64; 3],
    /// 1-based line (text) or byte offset + 1 (binary).
    pub pos: usize,
}

/// A DTM as read.
#[derive(Debug, Default)]
pub(crate) struct Tin {
    /// The string file named in the header (as written there).
    pub companion: String,
    /// Every triangle of every TRISOLATION.
    pub triangles: Vec<Triangle>,
    /// Points of the boundary string a binary DTM carries.
    pub boundary: Vec<DVec3>,
    /// Whether the file was binary.
    pub binary: bool,
    /// Recoverable problems.
    pub warnings: Vec<Warning>,
}

/// Whether `bytes` start like a binary Surpac file: a zero byte among the first 4 KB.
pub(crate) fn is_binary(bytes: &[u8]) -> bool {
    bytes.iter().take(4096).any(|&b| b == 0)
}

/// Whether `bytes` look like a Surpac string file whatever its name: a header line, then
/// an axis record that starts with `0,` and holds only numbers.
pub fn looks_like_strings(bytes: &[u8]) -> bool {
    let mut lines = bytes.split(|&b| b == b'\n');
    let (Some(_), Some(axis)) = (lines.next(), lines.next()) else {
        return false;
    };
    let fields: Vec<&[u8]> = axis.trim_ascii().split(|&b| b == b',').map(<[u8]>::trim_ascii).collect();
    fields.len() >= 4
        && fields[0] == b"0"
        && fields[1..].iter().all(|f| f.is_empty() || text::number(f).is_some())
        && (binary_records_follow(bytes) || text_records_follow(bytes))
}

fn binary_records_follow(bytes: &[u8]) -> bool {
    binary::after_lines(bytes, 2).is_some_and(|at| bytes.get(at..at + 5) == Some(&[0u8; 5][..]))
}

fn text_records_follow(bytes: &[u8]) -> bool {
    // The third line is a record whose first field is an integer and next three numbers.
    bytes.split(|&b| b == b'\n').nth(2).is_some_and(|l| {
        let f: Vec<&[u8]> = l.trim_ascii().split(|&b| b == b',').map(<[u8]>::trim_ascii).collect();
        f.len() >= 4 && text::integer(f[0]).is_some() && f[1..4].iter().all(|v| text::number(v).is_some())
    })
}

/// Whether `bytes` look like a Surpac DTM: a first line naming a `.str` file, and
/// `TRISOLATION` or binary records after it.
pub fn looks_like_dtm(bytes: &[u8]) -> bool {
    let first = bytes.split(|&b| b == b'\n').next().unwrap_or_default();
    let named = first.split(|&b| b == b',').next().unwrap_or_default().trim_ascii();
    let str_named = named.len() > 4 && named[named.len() - 4..].eq_ignore_ascii_case(b".str");
    let head = &bytes[..bytes.len().min(4096)];
    str_named && (head.windows(11).any(|w| w.eq_ignore_ascii_case(b"TRISOLATION")) || is_binary(bytes))
}

/// The string file a DTM needs (the first field of its header record, without any
/// folder), or `None` when `bytes` are not a DTM that names one.
pub fn companion(bytes: &[u8]) -> Option<String> {
    let first = bytes.split(|&b| b == b'\n').next()?;
    let named = first.split(|&b| b == b',').next()?.trim_ascii();
    let named = std::str::from_utf8(named).ok()?;
    let base = named.rsplit(['/', '\\']).next()?.trim();
    (!base.is_empty()).then(|| base.to_string())
}

/// Parse a string file.
fn strings(name: &str, bytes: &[u8]) -> Result<Strings, ReadError> {
    if is_binary(bytes) { binary::strings(name, bytes) } else { text::strings(name, bytes) }
}

/// Parse a DTM.
fn tin(name: &str, bytes: &[u8]) -> Result<Tin, ReadError> {
    if is_binary(bytes) { binary::tin(name, bytes) } else { text::tin(name, bytes) }
}

/// The points (x = easting, y = northing) of the string records and the counts:
/// one-point segments are spot heights (`points`), the others polylines whose
/// segments are counted.
fn survey_of(name: &str, s: &Strings) -> Survey {
    let mut vertices = Vec::with_capacity(s.records.len());
    let mut counts = SurveyCounts::default();
    let mut run = 0usize;
    let end_run = |run: &mut usize, counts: &mut SurveyCounts| {
        match *run {
            0 => {}
            1 => counts.points += 1,
            n => {
                counts.polylines += 1;
                counts.segments += n - 1;
            }
        }
        *run = 0;
    };
    let mut last_string = None;
    for r in &s.records {
        if r.string == 0 {
            end_run(&mut run, &mut counts);
            last_string = None;
            continue;
        }
        if last_string.is_some_and(|l| l != r.string) {
            // A new string number starts a new string even without a segment end.
            end_run(&mut run, &mut counts);
        }
        last_string = Some(r.string);
        vertices.push(r.p);
        run += 1;
    }
    end_run(&mut run, &mut counts);
    let mut warnings = s.warnings.clone();
    if vertices.is_empty() {
        warnings.push(Warning::new(name, "the string file holds no points: no survey data"));
    }
    Survey { name: name.into(), vertices, triangles: Vec::new(), counts, warnings }
}

/// Read a string file alone: its points, with the segments counted.
///
/// # Errors
/// [`ReadError`] naming the line (text) or byte offset (binary): a record without a
/// string number and three coordinates, a coordinate that is not a finite number, a
/// binary record cut off, a file that ends inside a string.
pub fn read_str(name: &str, bytes: &[u8]) -> Result<Survey, ReadError> {
    let s = strings(name, bytes)?;
    Ok(survey_of(name, &s))
}

/// The error for a DTM read without its string file.
pub fn missing_companion(name: &str, bytes: &[u8]) -> ReadError {
    let message = match companion(bytes) {
        Some(c) => format!(
            "this Surpac DTM holds only triangles: their points are in the string file '{c}' \
             (named on line 1), which was not given; give both files together"
        ),
        None => "this Surpac DTM holds only triangles and its first line names no string file \
                 (.str): give the DTM together with its string file"
            .into(),
    };
    ReadError { file: name.into(), line: Some(1), entity: None, message }
}

/// Which point numbering a DTM uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Numbering {
    /// Point records only (segment-end records are not counted): text DTMs.
    Points,
    /// Every record, segment ends included: binary DTMs.
    Records,
}

impl Numbering {
    fn describe(self) -> &'static str {
        match self {
            Numbering::Points => "counting points only (segment-end records not counted)",
            Numbering::Records => "counting every record (segment-end records included)",
        }
    }
}

/// Record index (0-based) -> vertex index, or `None` for a segment end.
fn index_map(s: &Strings, numbering: Numbering) -> Vec<Option<u32>> {
    let mut out = Vec::with_capacity(s.records.len());
    let mut v = 0u32;
    for r in &s.records {
        if r.string == 0 {
            if numbering == Numbering::Records {
                out.push(None);
            }
        } else {
            out.push(Some(v));
            v += 1;
        }
    }
    out
}

/// The first triangle that names no point under `map`: (triangle, the bad number).
fn first_bad(t: &Tin, map: &[Option<u32>]) -> Option<(Triangle, i64)> {
    for tri in &t.triangles {
        for &p in &tri.points {
            let ok = usize::try_from(p - 1).ok().and_then(|i| map.get(i).copied().flatten()).is_some();
            if !ok {
                return Some((*tri, p));
            }
        }
    }
    None
}

/// Read a DTM with its string file: the string file's points and the DTM's triangles.
///
/// # Errors
/// [`ReadError`] of either file, or of the DTM when a triangle names a point the string
/// file does not have under either numbering.
pub fn read_pair(dtm_name: &str, dtm: &[u8], str_name: &str, str_bytes: &[u8]) -> Result<Survey, ReadError> {
    let t = tin(dtm_name, dtm)?;
    let s = strings(str_name, str_bytes)?;
    let mut survey = survey_of(dtm_name, &s);
    survey.warnings.extend(t.warnings.iter().cloned());
    let preferred = if t.binary { Numbering::Records } else { Numbering::Points };
    let other = if t.binary { Numbering::Points } else { Numbering::Records };
    let mut map = index_map(&s, preferred);
    if let Some((tri, p)) = first_bad(&t, &map) {
        let alt = index_map(&s, other);
        if first_bad(&t, &alt).is_none() {
            survey.warnings.push(Warning::new(
                dtm_name,
                format!(
                    "point numbers read {} (the usual numbering of a {} DTM names no point for \
                     triangle {}: {p})",
                    other.describe(),
                    if t.binary { "binary" } else { "text" },
                    tri.id
                ),
            ));
            map = alt;
        } else {
            let points = s.records.iter().filter(|r| r.string != 0).count();
            let place = if t.binary {
                format!("at byte offset {}", tri.pos - 1)
            } else {
                format!("line {}", tri.pos)
            };
            return Err(ReadError {
                file: dtm_name.into(),
                line: Some(tri.pos),
                entity: Some(format!("triangle {}", tri.id)),
                message: format!(
                    "{place}: triangle {} uses point {p}, but {str_name} has {points} points in {} \
                     records: the DTM does not belong to this string file (its header names '{}')",
                    tri.id,
                    s.records.len(),
                    shown(t.companion.as_bytes())
                ),
            });
        }
    }
    let mut degenerate = 0usize;
    let mut first_degenerate = None;
    survey.triangles.reserve(t.triangles.len());
    for tri in &t.triangles {
        let idx = tri.points.map(|p| map[(p - 1) as usize].unwrap_or(0));
        let [a, b, c] = idx.map(|i| survey.vertices[i as usize]);
        if (b - a).cross(c - a) == DVec3::ZERO {
            degenerate += 1;
            first_degenerate.get_or_insert((tri.id, tri.pos));
            continue;
        }
        survey.triangles.push(idx);
    }
    survey.counts.faces = t.triangles.len();
    if let Some((id, pos)) = first_degenerate {
        survey.warnings.push(Warning {
            source: dtm_name.into(),
            line: Some(pos),
            entity: Some(format!("triangle {id}")),
            message: format!(
                "dropped {degenerate} triangle(s) with no area (repeated or collinear points), the \
                 first is triangle {id}"
            ),
        });
    }
    // The boundary a binary DTM carries should be points of the string file.
    if !t.boundary.is_empty() {
        let mut have: Vec<[u64; 3]> = survey.vertices.iter().map(key).collect();
        have.sort_unstable();
        let missing = t.boundary.iter().filter(|p| have.binary_search(&key(p)).is_err()).count();
        if missing > 0 {
            survey.warnings.push(Warning::new(
                dtm_name,
                format!(
                    "{missing} of the {} boundary points the DTM carries are not points of {str_name}: \
                     is it the string file this DTM was made from?",
                    t.boundary.len()
                ),
            ));
        }
    }
    if survey.triangles.is_empty() {
        survey.warnings.push(Warning::new(dtm_name, "the DTM holds no triangles with area"));
    }
    Ok(survey)
}

fn key(p: &DVec3) -> [u64; 3] {
    [(p.x + 0.0).to_bits(), (p.y + 0.0).to_bits(), (p.z + 0.0).to_bits()]
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // tests may unwrap what they built
mod tests;
