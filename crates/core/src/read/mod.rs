//! Readers: bytes of a survey file -> [`Survey`].
//!
//! [`read`] picks the format from the file's name and its first bytes ([`detect`]):
//! a name that says which format it is (`.dxf`, `.las`, `.str` ...) is believed, and the
//! reader says so when the content is something else; a generic name (`.txt`, `.csv`,
//! `.xyz`, none at all) leaves the choice to the content. [`read_set`] reads several
//! files at once and pairs a Surpac DTM with the string file its header names.
//!
//! Every error names the file, the 1-based line (or byte offset for binary input), the
//! entity where there is one, what is wrong and what to do, and shows the input only
//! as printable text ([`shown`]).

use crate::progress::{NoProgress, Progress, Stage};
use crate::survey::{Survey, Warning};
use serde::{Deserialize, Serialize};

pub mod dxf;
pub mod las;
pub mod obj;
pub mod ply;
pub mod points;
pub mod stl;
pub mod surpac;

/// Input formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// AutoCAD DXF, ASCII or binary.
    Dxf,
    /// Text points: x y z per line, the column layout detected (or given).
    Points,
    /// PLY, ASCII or binary (the `.points` and `.tss` files).
    Ply,
    /// Wavefront OBJ (`v` and `f` lines).
    Obj,
    /// STL, ASCII or binary.
    Stl,
    /// LAS 1.0-1.4 and LAZ point clouds.
    Las,
    /// Surpac string file, text or binary.
    Str,
    /// Surpac DTM (triangles on the points of a string file), text or binary.
    Dtm,
}

impl Format {
    /// Lower-case name, as in options and messages.
    pub fn name(self) -> &'static str {
        match self {
            Format::Dxf => "dxf",
            Format::Points => "points",
            Format::Ply => "ply",
            Format::Obj => "obj",
            Format::Stl => "stl",
            Format::Las => "las",
            Format::Str => "str",
            Format::Dtm => "dtm",
        }
    }

    /// Every format.
    pub const ALL: [Format; 8] = [
        Format::Dxf,
        Format::Points,
        Format::Ply,
        Format::Obj,
        Format::Stl,
        Format::Las,
        Format::Str,
        Format::Dtm,
    ];

    /// The format a file extension names (`None`: generic text or unknown).
    pub fn of_extension(name: &str) -> Option<Format> {
        let ext = name.rsplit_once('.').map(|(_, e)| e.to_ascii_lowercase())?;
        Some(match ext.as_str() {
            "dxf" => Format::Dxf,
            "ply" | "tss" | "points" => Format::Ply,
            "obj" => Format::Obj,
            "stl" => Format::Stl,
            "las" | "laz" => Format::Las,
            "str" => Format::Str,
            "dtm" => Format::Dtm,
            _ => return None,
        })
    }
}

impl std::str::FromStr for Format {
    type Err = String;
    fn from_str(s: &str) -> Result<Format, String> {
        let s = s.trim().to_ascii_lowercase();
        Format::ALL.into_iter().find(|f| f.name() == s).ok_or_else(|| {
            let names: Vec<&str> = Format::ALL.iter().map(|f| f.name()).collect();
            format!("'{s}': expected one of {}", names.join(", "))
        })
    }
}

/// Which LAS points are kept, by classification.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Classes {
    /// Every point.
    #[default]
    All,
    /// Ground points only (ASPRS class 2).
    Ground,
}

/// Which columns of a text point file hold x, y and z (1-based).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Columns(pub [usize; 3]);

impl std::str::FromStr for Columns {
    type Err = String;
    fn from_str(s: &str) -> Result<Columns, String> {
        let v: Vec<usize> = s
            .split([',', ' ', ';'])
            .filter(|p| !p.is_empty())
            .map(|p| p.trim().parse::<usize>())
            .collect::<Result<_, _>>()
            .map_err(|_| format!("'{s}': expected three column numbers, e.g. 2,3,4"))?;
        match v.as_slice() {
            &[x, y, z] if x >= 1 && y >= 1 && z >= 1 && x != y && y != z && x != z => Ok(Columns([x, y, z])),
            _ => Err(format!("'{s}': expected three different column numbers from 1, e.g. 2,3,4 (x, y, z)")),
        }
    }
}

impl std::fmt::Display for Columns {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{},{},{}", self.0[0], self.0[1], self.0[2])
    }
}

/// Options for [`read`]: part of the page's URL vocabulary (`pipeline::ConvertOptions::read`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
#[non_exhaustive]
pub struct ReadOptions {
    /// Force a format instead of taking it from the name and content.
    pub format: Option<Format>,
    /// LAS classification filter.
    pub classes: Classes,
    /// Keep every n-th point of a point cloud (LAS, text points, PLY points); 1 keeps all.
    pub thin: u32,
    /// Curves (ARC, CIRCLE, ELLIPSE, SPLINE, polyline bulges) become points no farther
    /// than this from the curve (file units); `None` skips them with one counted warning.
    pub chord: Option<f64>,
    /// Text points: the columns that hold x, y and z; `None` detects them (and refuses a
    /// file whose layout is not clear).
    pub columns: Option<Columns>,
    /// Refuse an input with more points than this (the caller's memory budget).
    pub max_points: Option<u64>,
}

/// Largest coordinate a reader accepts (file units): a millimetre grid of the whole
/// Earth fits; anything larger is a damaged value, and would overflow the later stages.
pub const MAX_COORDINATE: f64 = 1.0e12;

/// Whether `v` is a finite number no larger than [`MAX_COORDINATE`].
pub(crate) fn survey_sized(v: f64) -> bool {
    v.is_finite() && v.abs() <= MAX_COORDINATE
}

impl ReadOptions {
    /// Keep every point.
    pub const DEFAULT_THIN: u32 = 1;
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            format: None,
            classes: Classes::All,
            thin: Self::DEFAULT_THIN,
            chord: None,
            columns: None,
            max_points: None,
        }
    }
}

/// A file that cannot be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{file}{}{}: {message}", line.map(|l| format!(":{l}")).unwrap_or_default(), entity.as_ref().map(|e| format!(" ({e})")).unwrap_or_default())]
pub struct ReadError {
    /// The file.
    pub file: String,
    /// 1-based line of a text file (byte offset + 1 for binary files).
    pub line: Option<usize>,
    /// Entity type and handle or index.
    pub entity: Option<String>,
    /// What is wrong and what to do.
    pub message: String,
}

/// Up to 80 characters of an input line or value as printable text, for a message:
/// control characters and bytes that are not UTF-8 are written `\xNN`, so no raw
/// binary ever reaches a terminal or the page.
pub fn shown(s: &[u8]) -> String {
    let mut out = String::new();
    let mut count = 0;
    for chunk in s.utf8_chunks() {
        for c in chunk.valid().chars() {
            if count == 80 {
                out.push_str("...");
                return out;
            }
            if c.is_control() {
                if (c as u32) < 0x100 {
                    out.push_str(&format!("\\x{:02x}", c as u32));
                } else {
                    out.push_str(&format!("\\u{{{:x}}}", c as u32));
                }
            } else {
                out.push(c);
            }
            count += 1;
        }
        for &b in chunk.invalid() {
            if count == 80 {
                out.push_str("...");
                return out;
            }
            out.push_str(&format!("\\x{b:02x}"));
            count += 1;
        }
    }
    out
}

/// What `bytes` look like, for messages about files that are not what their name says
/// (`a LAS point cloud`, `a ZIP archive` ...); `None` when nothing is recognised.
pub fn sniff(bytes: &[u8]) -> Option<&'static str> {
    let head = &bytes[..bytes.len().min(4096)];
    let what = if head.starts_with(b"LASF") {
        "a LAS/LAZ point cloud"
    } else if head.starts_with(b"ply\n") || head.starts_with(b"ply\r\n") {
        "a PLY file"
    } else if head.starts_with(b"AutoCAD Binary DXF") {
        "a binary DXF"
    } else if head.starts_with(b"AC10") || head.starts_with(b"AC1.") {
        "an AutoCAD DWG drawing (save it as DXF)"
    } else if head.starts_with(b"PK\x03\x04") {
        "a ZIP archive"
    } else if head.starts_with(&[0x1f, 0x8b]) {
        "a gzip archive"
    } else if head.starts_with(b"%PDF") {
        "a PDF document"
    } else if head.starts_with(b"\x89PNG") || head.starts_with(&[0xFF, 0xD8, 0xFF]) {
        "an image"
    } else if dxf_text(head) {
        "an ASCII DXF"
    } else if surpac::looks_like_dtm(bytes) {
        "a Surpac DTM"
    } else if surpac::looks_like_strings(bytes) {
        "a Surpac string file"
    } else if head.trim_ascii_start().starts_with(b"solid") && head.windows(5).any(|w| w == b"facet") {
        "an ASCII STL"
    } else if head.iter().filter(|&&b| b == 0).count() * 8 > head.len() && !head.is_empty() {
        "binary data"
    } else {
        return None;
    };
    Some(what)
}

/// Whether `head` starts like an ASCII DXF: `0` then `SECTION` (or `EOF`), perhaps
/// after a `999` comment.
fn dxf_text(head: &[u8]) -> bool {
    let text = String::from_utf8_lossy(head);
    let mut lines = text.lines().map(str::trim).filter(|l| !l.is_empty());
    let mut first = (lines.next(), lines.next());
    if first.0 == Some("999") {
        first = (lines.next(), lines.next());
    }
    matches!(first, (Some("0"), Some(b)) if b == "SECTION" || b == "EOF")
}

/// The format the content alone shows, when it is unmistakable.
fn by_content(bytes: &[u8]) -> Option<Format> {
    let head = &bytes[..bytes.len().min(4096)];
    if head.starts_with(b"LASF") {
        Some(Format::Las)
    } else if head.starts_with(b"ply\n") || head.starts_with(b"ply\r\n") {
        Some(Format::Ply)
    } else if head.starts_with(b"AutoCAD Binary DXF") || dxf_text(head) {
        Some(Format::Dxf)
    } else if surpac::looks_like_dtm(bytes) {
        Some(Format::Dtm)
    } else if surpac::looks_like_strings(bytes) {
        Some(Format::Str)
    } else if head.trim_ascii_start().starts_with(b"solid") && head.windows(5).any(|w| w == b"facet") {
        Some(Format::Stl)
    } else {
        None
    }
}

/// The format of a file: its extension when that names a format, else its content,
/// else text points.
pub fn detect(name: &str, bytes: &[u8]) -> Format {
    Format::of_extension(name).or_else(|| by_content(bytes)).unwrap_or(Format::Points)
}

/// Read one file.
///
/// # Errors
/// [`ReadError`] naming the place in the file when it cannot be read; a Surpac DTM read
/// alone is an error naming the string file it needs ([`read_set`] pairs them).
pub fn read(name: &str, bytes: &[u8], opts: &ReadOptions) -> Result<Survey, ReadError> {
    read_with(name, bytes, opts, &mut NoProgress)
}

/// [`read`], reporting progress ([`Stage::Read`], 0 to 1 over this file).
///
/// # Errors
/// As [`read`].
pub fn read_with(
    name: &str,
    bytes: &[u8],
    opts: &ReadOptions,
    progress: &mut dyn Progress,
) -> Result<Survey, ReadError> {
    let format = opts.format.unwrap_or_else(|| detect(name, bytes));
    let mut survey = match format {
        Format::Dxf => dxf::read_with(name, bytes, opts, progress)?,
        Format::Points => points::read_with(name, bytes, opts, progress)?,
        Format::Ply => ply::read(name, bytes)?,
        Format::Obj => obj::read(name, bytes)?,
        Format::Stl => stl::read(name, bytes)?,
        Format::Las => return las::read(name, bytes, opts, progress),
        Format::Str => surpac::read_str(name, bytes)?,
        Format::Dtm => return Err(surpac::missing_companion(name, bytes)),
    };
    check_coordinates(&survey)?;
    thin(&mut survey, opts.thin);
    if let Some(max) = opts.max_points
        && survey.vertices.len() as u64 > max
    {
        return Err(too_many(name, survey.vertices.len() as u64, max));
    }
    progress.report(Stage::Read, 1.0);
    Ok(survey)
}

pub(crate) fn too_many(name: &str, n: u64, max: u64) -> ReadError {
    ReadError {
        file: name.into(),
        line: None,
        entity: None,
        message: format!(
            "{n} points are more than the {max} this conversion may hold (its memory limit): thin \
             the cloud with the `thin` setting"
        ),
    }
}

/// The readers without their own bound check it here: the first vertex beyond
/// [`MAX_COORDINATE`] is an error.
fn check_coordinates(s: &Survey) -> Result<(), ReadError> {
    match s.vertices.iter().position(|v| v.abs().max_element() > MAX_COORDINATE) {
        None => Ok(()),
        Some(i) => {
            let v = s.vertices[i];
            Err(ReadError {
                file: s.name.clone(),
                line: None,
                entity: Some(format!("vertex {}", i + 1)),
                message: format!(
                    "vertex {} is ({:e}, {:e}, {:e}): beyond +-{MAX_COORDINATE:e}, larger than any \
                     survey; the file is damaged",
                    i + 1,
                    v.x,
                    v.y,
                    v.z
                ),
            })
        }
    }
}

/// Keeps every `every`-th vertex of a point survey (one without faces).
fn thin(survey: &mut Survey, every: u32) {
    if every <= 1 || !survey.triangles.is_empty() {
        return;
    }
    let before = survey.vertices.len();
    let mut i = 0usize;
    survey.vertices.retain(|_| {
        let keep = i.is_multiple_of(every as usize);
        i += 1;
        keep
    });
    survey.counts.left_out += before - survey.vertices.len();
}

/// How a set of inputs is read: each file alone, or a DTM with its string file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    /// Input `i` alone.
    One(usize),
    /// The DTM at `dtm` on the points of the string file at `strings`.
    Pair {
        /// Index of the DTM.
        dtm: usize,
        /// Index of its string file.
        strings: usize,
    },
}

impl Part {
    /// The input indices this part reads (the DTM first).
    pub fn inputs(self) -> Vec<usize> {
        match self {
            Part::One(i) => vec![i],
            Part::Pair { dtm, strings } => vec![dtm, strings],
        }
    }
}

fn base_name(name: &str) -> &str {
    name.rsplit(['/', '\\']).next().unwrap_or(name)
}

/// Pairs every DTM among `files` (name, bytes) with the string file its header names
/// (file names compared without folders, ignoring case); a string file used by a DTM
/// is not read again alone.
///
/// # Errors
/// A DTM whose string file is not among `files`, with the name it needs.
pub fn plan(files: &[(&str, &[u8])], opts: &ReadOptions) -> Result<Vec<Part>, ReadError> {
    let formats: Vec<Format> =
        files.iter().map(|(n, b)| opts.format.unwrap_or_else(|| detect(n, b))).collect();
    let mut used = vec![false; files.len()];
    let mut parts: Vec<(usize, Part)> = Vec::new();
    for (i, (name, bytes)) in files.iter().enumerate() {
        if formats[i] != Format::Dtm {
            continue;
        }
        let wanted = surpac::companion(bytes);
        let stem_str = base_name(name).rsplit_once('.').map(|(s, _)| format!("{s}.str"));
        let find = |want: &str| {
            files.iter().enumerate().position(|(j, (n, _))| {
                j != i && formats[j] == Format::Str && base_name(n).eq_ignore_ascii_case(want)
            })
        };
        let j = wanted.as_deref().and_then(find).or_else(|| stem_str.as_deref().and_then(find));
        let Some(j) = j else {
            return Err(surpac::missing_companion(name, bytes));
        };
        used[j] = true;
        parts.push((i, Part::Pair { dtm: i, strings: j }));
    }
    for i in 0..files.len() {
        if formats[i] != Format::Dtm && !used[i] {
            parts.push((i, Part::One(i)));
        }
    }
    parts.sort_by_key(|p| p.0);
    Ok(parts.into_iter().map(|p| p.1).collect())
}

/// Reads one [`Part`] of `files`.
///
/// # Errors
/// As [`read`] and [`surpac::read_pair`].
pub fn read_part(
    files: &[(&str, &[u8])],
    part: Part,
    opts: &ReadOptions,
    progress: &mut dyn Progress,
) -> Result<Survey, ReadError> {
    match part {
        Part::One(i) => read_with(files[i].0, files[i].1, opts, progress),
        Part::Pair { dtm, strings } => {
            let (dn, db) = files[dtm];
            let (sn, sb) = files[strings];
            let mut s = surpac::read_pair(dn, db, sn, sb)?;
            if base_name(sn) != surpac::companion(db).unwrap_or_default() {
                s.warnings.push(Warning::new(
                    dn,
                    format!(
                        "its header names '{}', and {sn} (same name as the DTM) was taken as its string file",
                        surpac::companion(db).map(|c| shown(c.as_bytes())).unwrap_or_default()
                    ),
                ));
            }
            progress.report(Stage::Read, 1.0);
            Ok(s)
        }
    }
}

/// Reads a set of files: each alone, a DTM with its string file (see [`plan`]). Returns
/// every survey with the inputs it came from.
///
/// # Errors
/// The first file that cannot be read.
pub fn read_set(files: &[(&str, &[u8])], opts: &ReadOptions) -> Result<Vec<(Part, Survey)>, ReadError> {
    let parts = plan(files, opts)?;
    parts.into_iter().map(|p| read_part(files, p, opts, &mut NoProgress).map(|s| (p, s))).collect()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // tests may unwrap what they built
mod tests {
    use super::*;

    #[test]
    fn shown_is_printable() {
        assert_eq!(shown(b"abc"), "abc");
        assert_eq!(shown(b"a\x00b\x1b[2J\xff"), "a\\x00b\\x1b[2J\\xff");
        assert_eq!(shown("é😀".as_bytes()), "é😀");
        let long = shown(&[b'x'; 200]);
        assert_eq!(long.len(), 83);
        let bin = shown(&[0u8; 200]);
        assert!(bin.ends_with("...") && bin.starts_with("\\x00"));
    }

    #[test]
    fn format_from_extension_then_content() {
        assert_eq!(detect("a.DXF", b"LASF"), Format::Dxf);
        assert_eq!(detect("a.laz", b""), Format::Las);
        assert_eq!(detect("a.txt", b"LASF...."), Format::Las);
        assert_eq!(detect("<stdin>", b"0\nSECTION\n"), Format::Dxf);
        assert_eq!(detect("a.csv", b"x,y,z\n1,2,3\n"), Format::Points);
        let strings = b"pit,05-Jan-26,TEST,310\n0, 1.0, 2.0, 3.0, 0, 0, 0\n1, 6772122.1, 478337.7, 310.0\n";
        assert_eq!(detect("a.txt", strings), Format::Str);
        assert_eq!(detect("a.dtm", b""), Format::Dtm);
        assert_eq!(detect("x", b"pit.str,date\n0, 0.000, 0.000, 0.000, END\nTRISOLATION, 1\n"), Format::Dtm);
    }

    #[test]
    fn columns_parse() {
        assert_eq!("2,3,4".parse::<Columns>(), Ok(Columns([2, 3, 4])));
        assert_eq!("3 2 4".parse::<Columns>(), Ok(Columns([3, 2, 4])));
        assert!("1,1,2".parse::<Columns>().is_err());
        assert!("0,1,2".parse::<Columns>().is_err());
        assert!("a,b,c".parse::<Columns>().is_err());
    }

    #[test]
    fn a_dtm_alone_names_its_string_file() {
        let dtm = b"mine.str,x\n0, 0.000, 0.000, 0.000, END\nOBJECT, 1,\nTRISOLATION, 1, neighbours=no\n1, 1, 2, 3, 0, 0, 0,\nEND\n";
        let e = read("mine.dtm", dtm, &ReadOptions::default()).unwrap_err();
        assert!(e.message.contains("'mine.str'") && e.message.contains("give both files together"), "{e}");
        let e = plan(&[("mine.dtm", dtm), ("other.str", b"")], &ReadOptions::default()).unwrap_err();
        assert!(e.message.contains("'mine.str'"), "{e}");
        let strings = b"mine,x\n0, 0, 0, 0, 0, 0, 0\n1, 10, 0, 5\n1, 0, 10, 5\n1, 10, 10, 6\n0, 0.000, 0.000, 0.000, END\n";
        let files: [(&str, &[u8]); 3] =
            [("a.xyz", b"1 2 3\n4 5 6\n7 8 10\n"), ("dir/MINE.dtm", dtm), ("other/mine.str", strings)];
        let parts = plan(&files, &ReadOptions::default()).unwrap();
        assert_eq!(parts, [Part::One(0), Part::Pair { dtm: 1, strings: 2 }]);
        let set = read_set(&files, &ReadOptions::default()).unwrap();
        assert_eq!(set[1].1.triangles.len(), 1);
        assert_eq!(set[1].1.vertices.len(), 3);
    }
}
