//! Readers: bytes of a survey file -> [`Survey`].
//!
//! `read` picks the format from the file name and the first bytes.
//! Every error names the file, the 1-based line (or byte offset for binary
//! input), the entity where there is one, what is wrong and what to do.

use crate::survey::Survey;

pub mod dxf;
pub mod obj;
pub mod ply;
pub mod points;
pub mod stl;

/// Input formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// AutoCAD DXF, ASCII or binary.
    Dxf,
    /// ASCII points: x y z per line, space, comma, semicolon or tab separated.
    Points,
    /// PLY, ASCII or binary (the `.points` and `.tss` files).
    Ply,
    /// Wavefront OBJ (`v` and `f` lines).
    Obj,
    /// STL, ASCII or binary.
    Stl,
}

/// Options for [`read`].
#[derive(Clone, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct ReadOptions {
    /// Force a format instead of guessing it from the name and content.
    pub format: Option<Format>,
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

/// Up to 80 characters of an input line or value, for an error message.
pub(crate) fn shown(s: &[u8]) -> String {
    let s = String::from_utf8_lossy(s);
    let mut out: String = s.chars().take(80).collect();
    if s.chars().count() > 80 {
        out.push_str("...");
    }
    out
}

/// Guess the format from the file name, then from the content.
pub fn detect(name: &str, bytes: &[u8]) -> Format {
    let lower = name.to_ascii_lowercase();
    if lower.ends_with(".dxf") {
        return Format::Dxf;
    }
    if lower.ends_with(".ply") || lower.ends_with(".tss") || bytes.starts_with(b"ply") {
        return Format::Ply;
    }
    if lower.ends_with(".obj") {
        return Format::Obj;
    }
    if lower.ends_with(".stl") {
        return Format::Stl;
    }
    if bytes.starts_with(b"AutoCAD Binary DXF") {
        return Format::Dxf;
    }
    let head = &bytes[..bytes.len().min(4096)];
    let text = String::from_utf8_lossy(head);
    let mut lines = text.lines().map(str::trim).filter(|l| !l.is_empty());
    let mut first = (lines.next(), lines.next());
    if first.0 == Some("999") {
        // A DXF comment (group 999) before the first section.
        first = (lines.next(), lines.next());
    }
    if let (Some("0"), Some(b)) = first
        && (b == "SECTION" || b == "EOF")
    {
        return Format::Dxf;
    }
    if text.trim_start().starts_with("solid") && text.contains("facet") {
        return Format::Stl;
    }
    Format::Points
}

/// Read one file.
///
/// # Errors
/// [`ReadError`] naming the place in the file when it cannot be read.
pub fn read(name: &str, bytes: &[u8], opts: &ReadOptions) -> Result<Survey, ReadError> {
    match opts.format.unwrap_or_else(|| detect(name, bytes)) {
        Format::Dxf => dxf::read(name, bytes),
        Format::Points => points::read(name, bytes),
        Format::Ply => ply::read(name, bytes),
        Format::Obj => obj::read(name, bytes),
        Format::Stl => stl::read(name, bytes),
    }
}
