//! The binary forms: text header lines, then big-endian records that each end with a
//! zero-terminated text field.
//!
//! Records (as found in the files Surpac writes): after the header lines a 5-byte start
//! record (`u32` 0 and an empty text); string records `u32` string, `f64` Y, X, Z, text;
//! in a DTM, after the string records' END, `u32` 1 OBJECT (`u32` id, text), `u32` 2
//! TRISOLATION (`u32` id, text), `u32` 3 triangle (`u32` id, 3 point numbers, 3
//! neighbours, text), and 8 bytes of 0xFF at the end.

use super::{Record, Strings, Tin, Triangle};
use crate::geom::DVec3;
use crate::read::{ReadError, shown};
use crate::survey::Warning;

/// The byte after the `n`-th line end, when the first `n` lines are text.
pub(super) fn after_lines(bytes: &[u8], n: usize) -> Option<usize> {
    let mut at = 0;
    for _ in 0..n {
        let rest = bytes.get(at..)?;
        let i = rest.iter().take(4096).position(|&b| b == b'\n')?;
        if rest[..i].contains(&0) {
            return None;
        }
        at += i + 1;
    }
    Some(at)
}

/// Reads big-endian fields, with errors that give the byte offset.
struct Cursor<'a> {
    file: &'a str,
    bytes: &'a [u8],
    at: usize,
    what: &'static str,
}

impl<'a> Cursor<'a> {
    fn err(&self, at: usize, message: String) -> ReadError {
        ReadError {
            file: self.file.into(),
            line: Some(at + 1),
            entity: None,
            message: format!("at byte offset {at}: {message}"),
        }
    }

    fn cut(&self, start: usize, record: &str, need: usize) -> ReadError {
        self.err(
            start,
            format!(
                "{record} is cut off: it needs {need} bytes, the file has {} left: the binary {} is \
                 truncated; export it again",
                self.bytes.len().saturating_sub(start),
                self.what
            ),
        )
    }

    fn take(&mut self, n: usize, start: usize, record: &str, need: usize) -> Result<&'a [u8], ReadError> {
        match self.bytes.get(self.at..self.at + n) {
            Some(s) => {
                self.at += n;
                Ok(s)
            }
            None => Err(self.cut(start, record, need)),
        }
    }

    fn u32(&mut self, start: usize, record: &str, need: usize) -> Result<u32, ReadError> {
        let b = self.take(4, start, record, need)?;
        Ok(u32::from_be_bytes([b[0], b[1], b[2], b[3]]))
    }

    fn f64(&mut self, start: usize, record: &str, need: usize) -> Result<f64, ReadError> {
        let b = self.take(8, start, record, need)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(f64::from_be_bytes(a))
    }

    /// A zero-terminated text field.
    fn text(&mut self, start: usize, record: &str) -> Result<&'a [u8], ReadError> {
        let rest = self.bytes.get(self.at..).unwrap_or_default();
        match rest.iter().position(|&b| b == 0) {
            Some(n) => {
                self.at += n + 1;
                Ok(&rest[..n])
            }
            None => Err(self.err(
                start,
                format!(
                    "the text field of {record} has no terminating zero byte: the binary {} is \
                     truncated; export it again",
                    self.what
                ),
            )),
        }
    }

    /// The 5-byte start record after the header lines.
    fn start(&mut self) -> Result<(), ReadError> {
        let at = self.at;
        let rec = "the start record";
        let v = self.u32(at, rec, 5)?;
        let t = self.text(at, rec)?;
        if v != 0 || !t.is_empty() {
            return Err(self.err(
                at,
                format!(
                    "expected the start record of a binary Surpac {} (5 zero bytes), found '{}'",
                    self.what,
                    shown(&self.bytes[at..self.bytes.len().min(at + 16)])
                ),
            ));
        }
        Ok(())
    }

    /// String records up to the END record (`u32` 0, zero coordinates, text `END`).
    fn records(&mut self, out: &mut Vec<Record>) -> Result<bool, ReadError> {
        while self.at < self.bytes.len() {
            let start = self.at;
            let k = out.len() + 1;
            let rec = format!("string record {k}");
            let string = self.u32(start, &rec, 28)?;
            let y = self.f64(start, &rec, 28)?;
            let x = self.f64(start, &rec, 28)?;
            let z = self.f64(start, &rec, 28)?;
            let d = self.text(start, &rec)?;
            if string == 0 {
                if d.starts_with(b"END") {
                    return Ok(true);
                }
                out.push(Record { string: 0, p: DVec3::ZERO, pos: start + 1 });
                continue;
            }
            if let Some(bad) = [y, x, z].iter().position(|&v| !crate::read::survey_sized(v)) {
                return Err(self.err(
                    start + 4 + 8 * bad,
                    format!(
                        "string record {k} (string {string}): {} is not a finite number of survey \
                         size (NaN, infinity or beyond 1e12): the file is damaged",
                        ["Y (northing)", "X (easting)", "Z"][bad]
                    ),
                ));
            }
            out.push(Record { string, p: DVec3::new(x, y, z), pos: start + 1 });
        }
        Ok(false)
    }
}

fn header_err(file: &str, what: &str, lines: usize) -> ReadError {
    ReadError {
        file: file.into(),
        line: Some(1),
        entity: None,
        message: format!(
            "at byte offset 0: expected {lines} text header line(s) before the binary records of a \
             Surpac {what}, found binary data: the file is not a Surpac {what}"
        ),
    }
}

/// A binary string file.
pub(super) fn strings(name: &str, bytes: &[u8]) -> Result<Strings, ReadError> {
    let what = "string file";
    let at = after_lines(bytes, 2).ok_or_else(|| header_err(name, what, 2))?;
    let mut c = Cursor { file: name, bytes, at, what };
    c.start()?;
    let mut out = Strings::default();
    let ended = c.records(&mut out.records)?;
    if !ended {
        let end = bytes.len();
        match out.records.last() {
            Some(r) if r.string != 0 => {
                return Err(c.err(
                    end,
                    format!(
                        "the file ends inside string {} without its END record: the binary string \
                         file is truncated; export it again",
                        r.string
                    ),
                ));
            }
            _ => out.warnings.push(Warning::new(
                name,
                "the file has no END record after its last segment: it may be truncated",
            )),
        }
    } else if c.at < bytes.len() {
        out.warnings.push(Warning {
            source: name.into(),
            line: Some(c.at + 1),
            entity: None,
            message: format!("{} bytes after the END record were ignored", bytes.len() - c.at),
        });
    }
    Ok(out)
}

/// A binary DTM.
pub(super) fn tin(name: &str, bytes: &[u8]) -> Result<Tin, ReadError> {
    let what = "DTM";
    let at = after_lines(bytes, 1).ok_or_else(|| header_err(name, what, 1))?;
    let mut out = Tin { binary: true, ..Tin::default() };
    out.companion = super::companion(&bytes[..at]).unwrap_or_default();
    let mut c = Cursor { file: name, bytes, at, what };
    c.start()?;
    let mut boundary = Vec::new();
    if !c.records(&mut boundary)? {
        return Err(c.err(
            bytes.len(),
            "the file ends inside the boundary string, before the triangles: the binary DTM is \
             truncated; export it again"
                .into(),
        ));
    }
    out.boundary = boundary.iter().filter(|r| r.string != 0).map(|r| r.p).collect();
    let mut seen_tris = false;
    loop {
        let start = c.at;
        if start == bytes.len() {
            out.warnings.push(Warning::new(
                name,
                "the DTM ends without its end marker (8 bytes 0xFF): it may be truncated",
            ));
            break;
        }
        if bytes[start..].len() >= 8 && bytes[start..start + 8] == [0xFF; 8] {
            break;
        }
        let kind = c.u32(start, "a record", 4)?;
        match kind {
            1 | 2 => {
                let rec = if kind == 1 { "an OBJECT record" } else { "a TRISOLATION record" };
                c.u32(start, rec, 9)?;
                c.text(start, rec)?;
                seen_tris |= kind == 2;
            }
            3 => {
                let k = out.triangles.len() + 1;
                let rec = format!("triangle record {k}");
                let mut v = [0u32; 7];
                for x in &mut v {
                    *x = c.u32(start, &rec, 33)?;
                }
                c.text(start, &rec)?;
                if !seen_tris {
                    return Err(c.err(
                        start,
                        format!("{rec} comes before any TRISOLATION record: the file is damaged"),
                    ));
                }
                out.triangles.push(Triangle {
                    id: i64::from(v[0]),
                    points: [i64::from(v[1]), i64::from(v[2]), i64::from(v[3])],
                    pos: start + 1,
                });
            }
            other => {
                return Err(c.err(
                    start,
                    format!(
                        "expected an OBJECT (1), TRISOLATION (2) or triangle (3) record, found record \
                         type {other}: the binary DTM is damaged"
                    ),
                ));
            }
        }
    }
    if !seen_tris {
        out.warnings.push(Warning::new(name, "the DTM has no TRISOLATION: it holds no triangles"));
    }
    Ok(out)
}
