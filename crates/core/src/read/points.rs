//! ASCII point files (`.xyz`, `.csv`, `.txt`, `.pts`): `x y z` per line.
//!
//! The separator is found per line: `;` if the line has one, else `,`, else runs of
//! spaces and tabs. Header lines before the first point (`//X;Y;Z`, `x,y,z`, a point
//! count) and comment lines (`#`, `//`, `%`) are skipped; columns after z are ignored.
//! A decimal comma is accepted when the separator is not a comma (`1,5;2,5;3`).
//! A line with fewer than 3 numbers, or a non-numeric line once points have started,
//! is an error naming the line and showing it.

use super::{ReadError, shown};
use crate::geom::DVec3;
use crate::survey::{Survey, SurveyCounts, Warning};

/// What one line holds.
enum Row {
    /// Three numbers (perhaps not finite): x y z.
    Point([f64; 3]),
    /// Only `n` fields, all numbers (n = 1 or 2).
    Short(usize),
    /// Not numbers; `numeric` when some of its first three fields are numbers.
    Text { numeric: bool },
}

/// Read a points file.
///
/// # Errors
/// [`ReadError`] naming the line: fewer than 3 numbers, text after the points
/// started, NaN or infinite coordinates, or a file with no points at all.
pub fn read(name: &str, bytes: &[u8]) -> Result<Survey, ReadError> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let err = |line: usize, message: String| ReadError {
        file: name.into(),
        line: Some(line),
        entity: None,
        message,
    };
    let mut vertices: Vec<DVec3> = Vec::with_capacity(bytes.len() / 32);
    let mut odd_header: Option<(usize, String)> = None;
    let mut headers = 0usize;
    for (i, raw) in bytes.split(|&b| b == b'\n').enumerate() {
        let line_no = i + 1;
        let line = raw.trim_ascii();
        if line.is_empty() || line[0] == b'#' || line[0] == b'%' || line.starts_with(b"//") {
            continue;
        }
        match parse_line(line) {
            Row::Point(p) => {
                if let Some(bad) = p.iter().position(|v| !v.is_finite()) {
                    return Err(err(
                        line_no,
                        format!(
                            "line {line_no}: coordinate {} is not a finite number in '{}' (NaN and \
                             infinity are not allowed); fix or delete the line",
                            ["x", "y", "z"][bad],
                            shown(line)
                        ),
                    ));
                }
                vertices.push(DVec3::from_array(p));
            }
            Row::Short(1) if vertices.is_empty() => headers += 1,
            Row::Short(_) => {
                return Err(err(
                    line_no,
                    format!(
                        "line {line_no}: expected 3 numbers (x y z), found '{}'; fix or delete the \
                         line",
                        shown(line)
                    ),
                ));
            }
            Row::Text { numeric } if vertices.is_empty() => {
                headers += 1;
                if numeric && odd_header.is_none() {
                    odd_header = Some((line_no, shown(line)));
                }
            }
            Row::Text { .. } => {
                return Err(err(
                    line_no,
                    format!(
                        "line {line_no}: expected 3 numbers (x y z), found '{}'; fix or delete the \
                         line (header lines may only come before the first point)",
                        shown(line)
                    ),
                ));
            }
        }
    }
    if vertices.is_empty() {
        let binary = bytes.iter().take(4096).any(|&b| b == 0);
        let message = if binary {
            "no points: the file is not text; expected lines of x y z numbers (is it another \
             format, e.g. LAS or binary PLY? give it the right extension)"
                .to_string()
        } else {
            format!(
                "no points: expected lines of x y z numbers separated by spaces, commas, semicolons \
                 or tabs ({headers} line(s) were read as a header)"
            )
        };
        return Err(ReadError { file: name.into(), line: None, entity: None, message });
    }
    let mut warnings = Vec::new();
    if let Some((line, text)) = odd_header {
        warnings.push(Warning {
            source: name.into(),
            line: Some(line),
            entity: None,
            message: format!(
                "'{text}' before the first point was skipped as a header line, though it holds \
                 numbers: check that no data row was lost"
            ),
        });
    }
    let counts = SurveyCounts { points: vertices.len(), ..SurveyCounts::default() };
    Ok(Survey { name: name.into(), vertices, triangles: Vec::new(), counts, warnings })
}

/// Splits and parses one trimmed, non-empty line.
fn parse_line(line: &[u8]) -> Row {
    let sep = if line.contains(&b';') {
        Some(b';')
    } else if line.contains(&b',') {
        Some(b',')
    } else {
        None
    };
    let decimal_comma = sep != Some(b',');
    let mut xyz = [0.0; 3];
    let mut n = 0;
    let mut numeric = false;
    let mut fields = 0;
    let mut take = |field: &[u8]| -> bool {
        fields += 1;
        match number(field.trim_ascii(), decimal_comma) {
            Some(v) => {
                xyz[n] = v;
                n += 1;
                numeric = true;
                n < 3
            }
            None => false,
        }
    };
    match sep {
        Some(s) => {
            for f in line.split(|&b| b == s) {
                if !take(f) {
                    break;
                }
            }
        }
        None => {
            for f in line.split(|&b| b == b' ' || b == b'\t').filter(|f| !f.is_empty()) {
                if !take(f) {
                    break;
                }
            }
        }
    }
    if n == 3 {
        Row::Point(xyz)
    } else if n == fields {
        Row::Short(n)
    } else {
        Row::Text { numeric }
    }
}

/// Exact powers of ten (every one up to 10^22 is exact in f64).
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18,
    1e19, 1e20, 1e21, 1e22,
];

/// Plain decimals (`-477791.06843567`): digits, one optional point, no exponent, at
/// most 2^53 as an integer mantissa and 22 decimals. Then `m / 10^k` is one correctly
/// rounded IEEE division of two exact values (Clinger's fast path), so the result has
/// the same bits as `str::parse`. Anything else gives `None` (the caller falls back).
fn fast_decimal(f: &[u8]) -> Option<f64> {
    let (neg, digits) = match f.first()? {
        b'-' => (true, &f[1..]),
        b'+' => (false, &f[1..]),
        _ => (false, f),
    };
    let mut m: u64 = 0;
    let mut frac: Option<usize> = None;
    let mut any = false;
    for &c in digits {
        match c {
            b'0'..=b'9' => {
                m = m.checked_mul(10)?.checked_add(u64::from(c - b'0'))?;
                any = true;
                if let Some(k) = frac.as_mut() {
                    *k += 1;
                }
            }
            b'.' if frac.is_none() => frac = Some(0),
            _ => return None,
        }
    }
    let k = frac.unwrap_or(0);
    if !any || m > 1 << 53 || k >= POW10.len() {
        return None;
    }
    let v = m as f64 / POW10[k];
    Some(if neg { -v } else { v })
}

/// A number, accepting a decimal comma when `comma` is set.
fn number(f: &[u8], comma: bool) -> Option<f64> {
    if f.is_empty() {
        return None;
    }
    if let Some(v) = fast_decimal(f) {
        return Some(v);
    }
    if let Some(v) = std::str::from_utf8(f).ok().and_then(|s| s.parse::<f64>().ok()) {
        return Some(v);
    }
    if comma && f.len() <= 64 && f.iter().filter(|&&b| b == b',').count() == 1 {
        let mut buf = [0u8; 64];
        for (d, &s) in buf.iter_mut().zip(f) {
            *d = if s == b',' { b'.' } else { s };
        }
        return std::str::from_utf8(&buf[..f.len()]).ok()?.parse::<f64>().ok();
    }
    None
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // tests may unwrap what they built
mod tests {
    use super::*;

    fn ok(text: &str) -> Survey {
        read("t.xyz", text.as_bytes()).unwrap()
    }

    fn bad(text: &str) -> ReadError {
        read("t.xyz", text.as_bytes()).unwrap_err()
    }

    #[test]
    fn separators_headers_comments() {
        let s = ok("//X;Y;Z\n1;2;3\n4.5;5;6\r\n");
        assert_eq!(s.vertices, vec![DVec3::new(1.0, 2.0, 3.0), DVec3::new(4.5, 5.0, 6.0)]);
        assert_eq!(s.counts.points, 2);
        assert!(s.warnings.is_empty());
        let s = ok("x,y,z\n1, 2, 3\n# note\n% matlab\n\n7,8,9,255,0,0\n");
        assert_eq!(s.vertices.len(), 2);
        assert_eq!(s.vertices[1], DVec3::new(7.0, 8.0, 9.0));
        let s = ok("1 2 3\n4\t\t5  6 extra words\n  7\t8 9\n");
        assert_eq!(s.vertices[1], DVec3::new(4.0, 5.0, 6.0));
        assert_eq!(s.vertices[2], DVec3::new(7.0, 8.0, 9.0));
        // A point count first (PTS) is a header.
        assert_eq!(ok("2\n1 2 3\n4 5 6\n").vertices.len(), 2);
    }

    #[test]
    fn fast_path_matches_std_bit_for_bit() {
        let mut x: u64 = 0x1234_5678_9abc_def0;
        let mut texts: Vec<String> = vec![
            "0".into(),
            "-0".into(),
            "-0.0".into(),
            ".5".into(),
            "5.".into(),
            "+7.25".into(),
            "9007199254740992".into(),
            "9007199254740993".into(),
            "0.1".into(),
            "477791.06843567".into(),
            "6771773.94158936".into(),
            "1.0000000000000000000001".into(),
        ];
        for _ in 0..20_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let int = x % 10_000_000;
            let frac = (x >> 24) % 100_000_000;
            let width = ((x >> 56) % 9) as usize;
            let sign = if x & 1 == 1 { "-" } else { "" };
            texts.push(format!("{sign}{int}.{frac:0width$}"));
        }
        for t in &texts {
            let want: f64 = t.parse().unwrap();
            let got = number(t.as_bytes(), false).unwrap();
            assert_eq!(got.to_bits(), want.to_bits(), "{t}");
        }
        for bad in ["", "-", ".", "1.2.3", "1e5x", "--1", "1-"] {
            assert_eq!(fast_decimal(bad.as_bytes()), None, "{bad}");
        }
        assert_eq!(number(b"1e5", false), Some(1e5));
    }

    #[test]
    fn decimal_comma_with_semicolons() {
        let s = ok("1,5;2,25;-3\n");
        assert_eq!(s.vertices[0], DVec3::new(1.5, 2.25, -3.0));
    }

    #[test]
    fn errors_name_the_line_and_show_it() {
        let e = bad("//X;Y;Z\n1;2;3\n4;5;6\nabc;1\n");
        assert_eq!(e.line, Some(4));
        assert_eq!(
            e.message,
            "line 4: expected 3 numbers (x y z), found 'abc;1'; fix or delete the line (header lines may only come before the first point)"
        );
        let e = bad("1 2 3\n1 2\n");
        assert_eq!(e.line, Some(2));
        assert!(e.message.starts_with("line 2: expected 3 numbers (x y z), found '1 2'"));
        let e = bad("1 2\n");
        assert_eq!(e.line, Some(1));
        let e = bad("1 2 3\n1 nan 3\n");
        assert_eq!(e.line, Some(2));
        assert!(e.message.contains("coordinate y is not a finite number"), "{}", e.message);
        let e = bad("1 2 3\n1e400 0 0\n");
        assert!(e.message.contains("coordinate x"), "{}", e.message);
        let e = bad("x y z\n# nothing\n");
        assert_eq!(e.line, None);
        assert!(e.message.starts_with("no points"));
        assert!(bad("").message.starts_with("no points"));
    }

    #[test]
    fn header_with_numbers_is_warned() {
        let s = ok("1 abc 3\n1 2 3\n");
        assert_eq!(s.vertices.len(), 1);
        assert_eq!(s.warnings.len(), 1);
        assert_eq!(s.warnings[0].line, Some(1));
    }
}
