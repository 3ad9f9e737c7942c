//! DXF group-code pairs ("tags") from ASCII or binary bytes.
//!
//! ASCII: a group code on one line, its value on the next; LF or CRLF; codes may be
//! padded with spaces; `999` comments are dropped. Binary: the sentinel
//! `AutoCAD Binary DXF\r\n\x1a\0` (some writers drop the `\r`), then codes of 1 byte
//! (pre-R13; 255 escapes a following 2-byte code) or 2 bytes (R13 and later), told
//! apart by the bytes after the sentinel, and values typed by their group code.

use super::super::ReadError;
use crate::read::shown;

/// Sentinel of a binary DXF without its line end.
const SENTINEL: &[u8] = b"AutoCAD Binary DXF";

/// A tag's value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Val<'a> {
    /// A text value (ASCII files: every value, trimmed).
    Str(&'a [u8]),
    /// A binary double.
    F64(f64),
    /// A binary integer (i16, i32, i64 or a 1-byte bool).
    Int(i64),
    /// A binary chunk (310-319, 1004).
    Bytes(&'a [u8]),
}

/// One group-code/value pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Tag<'a> {
    /// The group code.
    pub code: i32,
    /// Its value.
    pub val: Val<'a>,
    /// 1-based line of the group code (ASCII) or byte offset + 1 of the code (binary).
    pub pos: usize,
}

impl<'a> Tag<'a> {
    /// The value as text (empty for non-text values).
    pub fn text(&self) -> &'a [u8] {
        match self.val {
            Val::Str(s) => s,
            _ => b"",
        }
    }

    /// Whether the value is the text `s` (ASCII case-insensitive).
    pub fn is(&self, s: &str) -> bool {
        self.text().eq_ignore_ascii_case(s.as_bytes())
    }

    /// The value as a number, if it is one (non-finite values included).
    pub fn number(&self) -> Option<f64> {
        match self.val {
            Val::F64(x) => Some(x),
            Val::Int(i) => Some(i as f64),
            Val::Str(s) => std::str::from_utf8(s).ok()?.parse::<f64>().ok(),
            Val::Bytes(_) => None,
        }
    }

    /// The value as an integer, if it is one (an integral real is accepted).
    pub fn int(&self) -> Option<i64> {
        match self.val {
            Val::Int(i) => Some(i),
            Val::Str(s) => {
                let s = std::str::from_utf8(s).ok()?;
                s.parse::<i64>().ok().or_else(|| {
                    let x = s.parse::<f64>().ok()?;
                    (x.is_finite() && x.fract() == 0.0 && x.abs() < 9.0e15).then_some(x as i64)
                })
            }
            Val::F64(x) => (x.is_finite() && x.fract() == 0.0 && x.abs() < 9.0e15).then_some(x as i64),
            Val::Bytes(_) => None,
        }
    }
}

/// Whether `bytes` start like a binary DXF.
pub(super) fn is_binary(bytes: &[u8]) -> bool {
    bytes.starts_with(SENTINEL)
}

/// Reads tags one by one.
pub(super) struct Tags<'a> {
    file: &'a str,
    bytes: &'a [u8],
    at: usize,
    /// ASCII: the 1-based number of the next line.
    line: usize,
    /// `None` for ASCII, else whether group codes take 2 bytes.
    binary: Option<bool>,
    /// Whether a tag was read (an error before the first one means: not a DXF).
    started: bool,
}

impl<'a> Tags<'a> {
    /// A tag reader over a whole file.
    pub fn new(file: &'a str, bytes: &'a [u8]) -> Result<Tags<'a>, ReadError> {
        if is_binary(bytes) {
            let mut at = SENTINEL.len();
            if bytes.get(at) == Some(&b'\r') {
                at += 1;
            }
            if bytes.get(at..at + 3) != Some(b"\n\x1a\0") {
                return Err(ReadError {
                    file: file.into(),
                    line: Some(at + 1),
                    entity: None,
                    message: format!(
                        "at byte offset {at}: the binary DXF sentinel \"AutoCAD Binary DXF\\r\\n\\x1a\\0\" \
                         is damaged; the file is truncated or was changed by a text-mode transfer \
                         (copy it again in binary mode)"
                    ),
                });
            }
            at += 3;
            // The first record is (0, "SECTION") or (0, "EOF"), perhaps after 999 comments:
            // take the code width that reads it so. Failing that, a 2-byte code 0 is two
            // zero bytes, a 1-byte one is followed by text.
            let reads_as = |two: bool| {
                let mut t = Tags { file, bytes, at, line: 0, binary: Some(two), started: true };
                matches!(t.next_tag(), Ok(Some(tag)) if tag.code == 0 && (tag.is("SECTION") || tag.is("EOF")))
            };
            let two = if reads_as(true) {
                true
            } else if reads_as(false) {
                false
            } else {
                bytes.get(at + 1) == Some(&0)
            };
            Ok(Tags { file, bytes, at, line: 0, binary: Some(two), started: true })
        } else {
            let at = if bytes.starts_with(b"\xEF\xBB\xBF") { 3 } else { 0 };
            Ok(Tags { file, bytes, at, line: 1, binary: None, started: false })
        }
    }

    /// Whether the file is binary.
    pub fn binary(&self) -> bool {
        self.binary.is_some()
    }

    /// Bytes read so far.
    pub fn offset(&self) -> usize {
        self.at
    }

    /// Where the reader stands: the next line (ASCII) or byte offset + 1 (binary).
    pub fn pos(&self) -> usize {
        if self.binary.is_some() { self.at + 1 } else { self.line }
    }

    /// Total bytes.
    pub fn len(&self) -> usize {
        self.bytes.len()
    }

    fn err(&self, pos: usize, message: String) -> ReadError {
        ReadError { file: self.file.into(), line: Some(pos), entity: None, message }
    }

    /// The next tag, `None` at the end of the bytes.
    pub fn next_tag(&mut self) -> Result<Option<Tag<'a>>, ReadError> {
        match self.binary {
            None => self.next_ascii(),
            Some(two) => self.next_binary(two),
        }
    }

    fn next_line(&mut self) -> Option<&'a [u8]> {
        let rest = self.bytes.get(self.at..).filter(|r| !r.is_empty())?;
        let (line, used) = match rest.iter().position(|&b| b == b'\n') {
            Some(i) => (&rest[..i], i + 1),
            None => (rest, rest.len()),
        };
        self.at += used;
        self.line += 1;
        Some(line.strip_suffix(b"\r").unwrap_or(line))
    }

    fn next_ascii(&mut self) -> Result<Option<Tag<'a>>, ReadError> {
        loop {
            let pos = self.line;
            let Some(code_line) = self.next_line() else {
                return Ok(None);
            };
            let code_text = code_line.trim_ascii();
            if code_text.is_empty() {
                // Blank lines at the very end are harmless; elsewhere they break the pairs.
                if self.bytes[self.at.min(self.bytes.len())..].iter().all(u8::is_ascii_whitespace) {
                    return Ok(None);
                }
                return Err(self.err(
                    pos,
                    format!(
                        "line {pos}: empty line where a group code was expected; the code/value \
                         lines are out of step (a value line was lost or added): fix the file near \
                         this line"
                    ),
                ));
            }
            let Some(code) = std::str::from_utf8(code_text)
                .ok()
                .and_then(|s| s.parse::<i32>().ok())
                .filter(|c| (-5..=1071).contains(c))
            else {
                if !self.started {
                    return Err(self.err(
                        pos,
                        format!(
                            "line {pos}: the file is not a DXF: a DXF starts with group code 0 and \
                             SECTION, this one with '{}'{}",
                            shown(code_text),
                            crate::read::sniff(self.bytes)
                                .map(|k| format!(" (it looks like {k})"))
                                .unwrap_or_default()
                        ),
                    ));
                }
                return Err(self.err(
                    pos,
                    format!(
                        "line {pos}: expected a DXF group code (an integer), found '{}'; the file is \
                         not an ASCII DXF or its code/value lines are out of step",
                        shown(code_text)
                    ),
                ));
            };
            let Some(value) = self.next_line() else {
                return Err(self.err(
                    pos,
                    format!(
                        "line {pos}: group code {code} has no value line: the file is truncated; \
                         export it again"
                    ),
                ));
            };
            self.started = true;
            if code == 999 {
                continue;
            }
            return Ok(Some(Tag { code, val: Val::Str(value.trim_ascii()), pos }));
        }
    }

    fn take(&mut self, n: usize, code: i32, start: usize) -> Result<&'a [u8], ReadError> {
        match self.bytes.get(self.at..self.at.saturating_add(n)) {
            Some(s) => {
                self.at += n;
                Ok(s)
            }
            None => Err(self.err(
                start + 1,
                format!(
                    "at byte offset {start}: the value of group code {code} runs past the end of the \
                     file: the binary DXF is truncated; export it again"
                ),
            )),
        }
    }

    fn next_binary(&mut self, two: bool) -> Result<Option<Tag<'a>>, ReadError> {
        loop {
            match self.one_binary(two)? {
                Some(tag) if tag.code == 999 => continue,
                other => return Ok(other),
            }
        }
    }

    fn one_binary(&mut self, two: bool) -> Result<Option<Tag<'a>>, ReadError> {
        let start = self.at;
        let Some(&first) = self.bytes.get(self.at) else {
            return Ok(None);
        };
        let code = if two {
            let b = self.take(2, 0, start)?;
            i32::from(i16::from_le_bytes([b[0], b[1]]))
        } else {
            self.at += 1;
            if first == 255 {
                let b = self.take(2, 255, start)?;
                i32::from(i16::from_le_bytes([b[0], b[1]]))
            } else {
                i32::from(first)
            }
        };
        let val = match code {
            10..=59 | 110..=149 | 210..=239 | 460..=469 | 1010..=1059 => {
                let b = self.take(8, code, start)?;
                let mut a = [0u8; 8];
                a.copy_from_slice(b);
                Val::F64(f64::from_le_bytes(a))
            }
            60..=79 | 170..=179 | 270..=289 | 370..=389 | 400..=409 | 1060..=1070 => {
                let b = self.take(2, code, start)?;
                Val::Int(i64::from(i16::from_le_bytes([b[0], b[1]])))
            }
            90..=99 | 420..=429 | 440..=459 | 1071 => {
                let b = self.take(4, code, start)?;
                Val::Int(i64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]])))
            }
            160..=169 => {
                let b = self.take(8, code, start)?;
                let mut a = [0u8; 8];
                a.copy_from_slice(b);
                Val::Int(i64::from_le_bytes(a))
            }
            290..=299 => Val::Int(i64::from(self.take(1, code, start)?[0])),
            310..=319 | 1004 => {
                let n = usize::from(self.take(1, code, start)?[0]);
                Val::Bytes(self.take(n, code, start)?)
            }
            _ => {
                let rest = self.bytes.get(self.at..).unwrap_or_default();
                let Some(n) = rest.iter().position(|&b| b == 0) else {
                    return Err(self.err(
                        start + 1,
                        format!(
                            "at byte offset {start}: the text value of group code {code} has no \
                             terminating zero byte: the binary DXF is truncated; export it again"
                        ),
                    ));
                };
                let s = &rest[..n];
                self.at += n + 1;
                Val::Str(s)
            }
        };
        if !(0..=1071).contains(&code) {
            return Err(self.err(
                start + 1,
                format!(
                    "at byte offset {start}: group code {code} is not a DXF group code: the binary \
                     DXF is damaged (or uses a layout this reader does not know); export it again \
                     or as ASCII DXF"
                ),
            ));
        }
        Ok(Some(Tag { code, val, pos: start + 1 }))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // tests may unwrap what they built
mod tests {
    use super::*;

    fn all(bytes: &[u8]) -> Result<Vec<Tag<'_>>, ReadError> {
        let mut t = Tags::new("t.dxf", bytes)?;
        let mut out = Vec::new();
        while let Some(tag) = t.next_tag()? {
            out.push(tag);
        }
        Ok(out)
    }

    #[test]
    fn ascii_crlf_and_padding() {
        let tags = all(b"  0\r\nSECTION\r\n  2\r\nENTITIES\r\n999\r\ncomment\r\n 10\r\n1.5\r\n").unwrap();
        assert_eq!(tags.len(), 3);
        assert_eq!(tags[0].code, 0);
        assert!(tags[0].is("SECTION"));
        assert_eq!(tags[2].code, 10);
        assert_eq!(tags[2].number(), Some(1.5));
        assert_eq!(tags[2].pos, 7);
    }

    #[test]
    fn ascii_errors_name_the_line() {
        let e = all(b"0\nSECTION\nabc\nx\n").unwrap_err();
        assert_eq!(e.line, Some(3));
        assert!(e.message.contains("'abc'"), "{}", e.message);
        let e = all(b"0\nSECTION\n2\n").unwrap_err();
        assert_eq!(e.line, Some(3));
        assert!(e.message.contains("truncated"));
    }

    #[test]
    fn binary_one_and_two_byte_codes() {
        let mut one = b"AutoCAD Binary DXF\r\n\x1a\0".to_vec();
        one.extend_from_slice(b"\0SECTION\0\x0a");
        one.extend_from_slice(&2.5f64.to_le_bytes());
        one.extend_from_slice(b"\x46\x07\x00\xff\x2f\x04\x09\x00\x00\x00");
        let t = all(&one).unwrap();
        assert_eq!(t.len(), 4);
        assert!(t[0].is("SECTION"));
        assert_eq!(t[1].val, Val::F64(2.5));
        assert_eq!(t[2].val, Val::Int(7));
        assert_eq!((t[3].code, t[3].val), (1071, Val::Int(9)));

        let mut two = b"AutoCAD Binary DXF\n\x1a\0".to_vec();
        two.extend_from_slice(b"\0\0SECTION\0\x5a\x00\x05\x00\x00\x00\x22\x01\x01");
        let t = all(&two).unwrap();
        assert_eq!(t[1].val, Val::Int(5));
        assert_eq!((t[2].code, t[2].val), (290, Val::Int(1)));
    }

    #[test]
    fn binary_truncated_value_is_an_error() {
        let mut b = b"AutoCAD Binary DXF\r\n\x1a\0".to_vec();
        b.extend_from_slice(b"\0SECTION\0\x0a\0\0");
        let e = all(&b).unwrap_err();
        assert_eq!(e.line, Some(32));
        assert!(e.message.contains("byte offset 31"), "{}", e.message);
    }
}
