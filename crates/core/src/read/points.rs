//! Text point files (`.xyz`, `.csv`, `.txt`, `.pts`): one point a line, the column
//! layout detected.
//!
//! The separator is the file's: `;` when every early data line has one, else `,` when
//! every one has one, else runs of spaces and tabs (a decimal comma is accepted when the
//! separator is not a comma: `1,5;2,5;3`). Lines before the first point are a header:
//! comments (`#`, `//`, `%`), a point count (PTS), or column names. Names give the
//! columns (`id,x,y,z,r,g,b`, `Easting;Northing;Elevation`); without them the first
//! three numbers are x y z and later columns (colour, intensity) are ignored.
//!
//! A file whose layout is not clear is refused rather than guessed: a first column of
//! small integers beside coordinates (a point number, or a Surpac string number), or a
//! record of zeros before points far from the origin (the header record of another
//! format). [`ReadOptions::columns`] then says which columns hold x, y and z. Any line
//! without numbers in those columns once the points have started is an error naming the
//! line and showing it.

use super::{Columns, MAX_COORDINATE, ReadError, ReadOptions, shown, too_many};
use crate::geom::DVec3;
use crate::progress::{NoProgress, Progress, Stage};
use crate::survey::{Survey, SurveyCounts, Warning};

/// Data lines looked at to find the layout.
const SAMPLE: usize = 64;

/// Read a points file with the default options (layout detected).
///
/// # Errors
/// As [`read_with`].
pub fn read(name: &str, bytes: &[u8]) -> Result<Survey, ReadError> {
    read_with(name, bytes, &ReadOptions::default(), &mut NoProgress)
}

/// The field separator of a file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Sep {
    Semicolon,
    Comma,
    Space,
}

impl Sep {
    fn split(self, line: &[u8]) -> impl Iterator<Item = &[u8]> {
        let (byte, space) = match self {
            Sep::Semicolon => (b';', false),
            Sep::Comma => (b',', false),
            Sep::Space => (b' ', true),
        };
        line.split(move |&b| if space { b == b' ' || b == b'\t' } else { b == byte })
            .map(<[u8]>::trim_ascii)
            .filter(move |f| !space || !f.is_empty())
    }
}

/// Whether a trimmed line is a comment.
fn comment(line: &[u8]) -> bool {
    line.is_empty() || line[0] == b'#' || line[0] == b'%' || line.starts_with(b"//")
}

/// The leading numbers of `line` split by `sep` (stops at the first field that is not one).
fn leading_numbers(line: &[u8], sep: Sep, out: &mut Vec<f64>) {
    out.clear();
    for f in sep.split(line) {
        match number(f, sep != Sep::Comma) {
            Some(v) => out.push(v),
            None => break,
        }
    }
}

/// Column names -> x, y, z columns (1-based), when the header names all three.
fn named_columns(header: &[u8], sep: Sep) -> Option<Columns> {
    let h = header.trim_ascii();
    let h = h.strip_prefix(b"//").or_else(|| h.strip_prefix(b"#")).unwrap_or(h);
    let mut cols = [0usize; 3];
    for (i, f) in sep.split(h).enumerate() {
        let word: String = f
            .iter()
            .map(|b| b.to_ascii_lowercase() as char)
            .take_while(|c| c.is_ascii_alphabetic())
            .collect();
        let axis = match word.as_str() {
            "x" | "east" | "easting" | "e" => 0,
            "y" | "north" | "northing" | "n" => 1,
            "z" | "elev" | "elevation" | "height" | "h" | "rl" | "alt" | "altitude" => 2,
            _ => continue,
        };
        if cols[axis] == 0 {
            cols[axis] = i + 1;
        }
    }
    (cols.iter().all(|&c| c > 0)).then_some(Columns(cols))
}

/// How the file's lines are laid out.
struct Layout {
    sep: Sep,
    cols: Columns,
    /// Where the columns came from, for messages.
    from: &'static str,
}

fn err(name: &str, line: usize, message: String) -> ReadError {
    ReadError {
        file: name.into(),
        line: Some(line),
        entity: None,
        message: format!("line {line}: {message}"),
    }
}

/// Finds the separator and the x y z columns from the first data lines.
fn layout(name: &str, lines: &[(usize, &[u8])], opts: &ReadOptions) -> Result<Layout, ReadError> {
    // Data lines start with a number; the ones before the first are the header.
    let starts_numeric = |l: &[u8]| {
        let first =
            l.split(|&b| b == b';' || b == b',' || b == b' ' || b == b'\t').next().unwrap_or_default();
        number(first.trim_ascii(), true).is_some()
    };
    let first_data = lines.iter().position(|(_, l)| starts_numeric(l));
    let data: Vec<(usize, &[u8])> = first_data.map(|i| lines[i..].to_vec()).unwrap_or_default();
    let all = |b: u8| !data.is_empty() && data.iter().all(|(_, l)| l.contains(&b));
    let sep = if all(b';') {
        Sep::Semicolon
    } else if all(b',')
        && !data.iter().all(|(_, l)| l.contains(&b' ') && !l.contains(&b';') && comma_decimals(l))
    {
        Sep::Comma
    } else {
        Sep::Space
    };
    if let Some(c) = opts.columns {
        return Ok(Layout { sep, cols: c, from: "the columns option" });
    }
    let header = first_data.and_then(|i| lines[..i].iter().rev().find(|(_, l)| !l.is_empty()));
    if let Some(c) = header.and_then(|(_, h)| named_columns(h, sep)) {
        return Ok(Layout { sep, cols: c, from: "the header's column names" });
    }
    let mut nums = Vec::new();
    let rows: Vec<Vec<f64>> = data
        .iter()
        .map(|(_, l)| {
            leading_numbers(l, sep, &mut nums);
            nums.clone()
        })
        .collect();
    let width = rows.iter().map(Vec::len).min().unwrap_or(0);
    let xyz = Layout { sep, cols: Columns([1, 2, 3]), from: "the first three numbers" };
    if rows.is_empty() || width < 3 {
        return Ok(xyz); // The line-by-line pass gives the precise error.
    }
    // A record of zeros ahead of points far from the origin: another format's header.
    let first = &rows[0];
    let far = rows[1..].iter().any(|r| r.iter().take(3).any(|v| v.abs() > 1.0e4));
    let width_changes = rows.get(1).is_some_and(|r| r.len() != first.len());
    if rows.len() > 1 && first.iter().all(|&v| v == 0.0) && (far || width_changes) {
        let (line, text) = data[0];
        return Err(err(
            name,
            line,
            format!(
                "'{}' is a record of zeros before points such as '{}': that is the header record of \
                 another format (a Surpac string file starts so), not a point; if it is one, name the \
                 columns with the `columns` setting (e.g. 1,2,3) or remove the line; a Surpac string \
                 file should be named .str",
                shown(text),
                shown(data[1].1)
            ),
        ));
    }
    if width >= 4 {
        let col = |k: usize| rows.iter().map(move |r| r[k]);
        let integral = |k: usize| col(k).all(|v| v.fract() == 0.0 && v.abs() < 1.0e9);
        let big = |k: usize| col(k).fold(0.0f64, |m, v| m.max(v.abs()));
        let small_ints = integral(0) && big(0) <= 1.0e5;
        let others_real = !(integral(1) && integral(2) && integral(3));
        let others_far = big(1).max(big(2)) > 100.0 * big(0).max(1.0);
        if small_ints && (others_real || others_far) {
            let (line, text) = data[0];
            let mut values: Vec<String> = col(0).take(4).map(|v| format!("{v}")).collect();
            values.dedup();
            let mut distinct: Vec<u64> = col(0).map(f64::to_bits).collect();
            distinct.sort_unstable();
            distinct.dedup();
            let surpac = distinct.len() <= (rows.len() / 8).max(2);
            return Err(err(
                name,
                line,
                format!(
                    "the first of its {width} number columns holds small integers ({}) beside \
                     coordinates ('{}'): that is a point number{}, not a coordinate; name the x, y and \
                     z columns with the `columns` setting (e.g. 2,3,4 for 'number x y z'{})",
                    values.join(", "),
                    shown(text),
                    if surpac { " or a Surpac string number" } else { "" },
                    if surpac { ", 3,2,4 for Surpac's 'string y x z'" } else { "" }
                ),
            ));
        }
    }
    Ok(xyz)
}

/// Whether the comma-separated line reads better as space-separated numbers with
/// decimal commas (`1,5 2,5 3,5`): every space-separated field has one comma.
fn comma_decimals(line: &[u8]) -> bool {
    let fields: Vec<&[u8]> = line.split(|&b| b == b' ' || b == b'\t').filter(|f| !f.is_empty()).collect();
    fields.len() >= 3 && fields.iter().all(|f| f.iter().filter(|&&b| b == b',').count() == 1)
}

/// Read a points file.
///
/// # Errors
/// [`ReadError`] naming the line: fewer than 3 numbers in the x y z columns, text after
/// the points started, NaN or infinite coordinates, a layout that is not clear (see the
/// module), more points than [`ReadOptions::max_points`], or no points at all.
pub fn read_with(
    name: &str,
    bytes: &[u8],
    opts: &ReadOptions,
    progress: &mut dyn Progress,
) -> Result<Survey, ReadError> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    // The layout from the first lines.
    let mut head: Vec<(usize, &[u8])> = Vec::new();
    let mut data_seen = 0;
    for (i, raw) in bytes.split(|&b| b == b'\n').enumerate() {
        let line = raw.trim_ascii();
        let is_comment = comment(line) && !line.starts_with(b"//") && !line.starts_with(b"#");
        if line.is_empty() || is_comment {
            continue;
        }
        head.push((i + 1, line));
        if line.first().is_some_and(|c| c.is_ascii_digit() || matches!(c, b'-' | b'+' | b'.')) {
            data_seen += 1;
            if data_seen >= SAMPLE {
                break;
            }
        }
        if head.len() > SAMPLE * 4 {
            break;
        }
    }
    // Comment lines may carry column names (`//X;Y;Z`); other comments are not data.
    let sample: Vec<(usize, &[u8])> = head
        .iter()
        .copied()
        .filter(|(_, l)| {
            !comment(l)
                || named_columns(l, Sep::Semicolon).is_some()
                || named_columns(l, Sep::Comma).is_some()
                || named_columns(l, Sep::Space).is_some()
        })
        .collect();
    let lay = layout(name, &sample, opts)?;
    let [cx, cy, cz] = lay.cols.0.map(|c| c - 1);
    let need = cx.max(cy).max(cz) + 1;
    let comma = lay.sep != Sep::Comma;

    // Room for every point at once (no doubling of a 10-million-point buffer): the file's
    // size over the mean length of its first data lines.
    let mean_line = {
        let data: Vec<usize> = sample
            .iter()
            .filter(|(_, l)| l.first().is_some_and(|c| c.is_ascii_digit() || matches!(c, b'-' | b'+' | b'.')))
            .map(|(_, l)| l.len() + 1)
            .collect();
        if data.is_empty() { 32 } else { (data.iter().sum::<usize>() / data.len()).max(8) }
    };
    let mut vertices: Vec<DVec3> =
        Vec::with_capacity(bytes.len() / mean_line + bytes.len() / mean_line / 16 + 16);
    let mut odd_header: Option<(usize, String)> = None;
    let mut headers = 0usize;
    let mut fields: Vec<&[u8]> = Vec::with_capacity(8);
    let total = bytes.len().max(1) as f64;
    let mut next_report = 1usize << 22;
    let mut at = 0usize;
    for (i, raw) in bytes.split(|&b| b == b'\n').enumerate() {
        at += raw.len() + 1;
        if at >= next_report {
            progress.report(Stage::Read, at as f64 / total);
            next_report = at + (1 << 22);
        }
        let line_no = i + 1;
        let line = raw.trim_ascii();
        if comment(line) {
            continue;
        }
        fields.clear();
        fields.extend(lay.sep.split(line).take(need));
        let get = |k: usize| fields.get(k).and_then(|f| number(f, comma));
        match (get(cx), get(cy), get(cz)) {
            (Some(x), Some(y), Some(z)) => {
                if let Some(bad) = [x, y, z].iter().position(|&v| !super::survey_sized(v)) {
                    let what = if [x, y, z][bad].is_finite() {
                        format!("is beyond +-{MAX_COORDINATE:e}, larger than any survey")
                    } else {
                        "is not a finite number (NaN and infinity are not allowed)".to_string()
                    };
                    return Err(err(
                        name,
                        line_no,
                        format!(
                            "coordinate {} {what} in '{}'; fix or delete the line",
                            ["x", "y", "z"][bad],
                            shown(line)
                        ),
                    ));
                }
                vertices.push(DVec3::new(x, y, z));
                if let Some(max) = opts.max_points
                    && vertices.len() as u64 > max
                {
                    return Err(too_many(name, vertices.len() as u64, max));
                }
            }
            _ if vertices.is_empty() => {
                let numeric = fields.iter().any(|f| number(f, comma).is_some());
                let starts_numeric = fields.first().is_some_and(|f| number(f, comma).is_some());
                if fields.len() >= 2 && starts_numeric {
                    return Err(err(
                        name,
                        line_no,
                        format!(
                            "expected 3 numbers (x y z), found '{}'; fix or delete the line",
                            shown(line)
                        ),
                    ));
                }
                headers += 1;
                let only_count = fields.len() == 1 && numeric;
                if numeric && !only_count && odd_header.is_none() {
                    odd_header = Some((line_no, shown(line)));
                }
            }
            _ => {
                let found = fields.iter().filter(|f| number(f, comma).is_some()).count();
                let hint = if lay.cols.0 == [1, 2, 3] {
                    "expected 3 numbers (x y z)".to_string()
                } else {
                    format!("expected numbers in columns {} (x, y, z, from {})", lay.cols, lay.from)
                };
                let why = if found >= 3 || found == fields.len() {
                    ""
                } else {
                    " (header lines may only come before the first point)"
                };
                return Err(err(
                    name,
                    line_no,
                    super::surpac::cut_note(
                        bytes,
                        line_no,
                        format!("{hint}, found '{}'; fix or delete the line{why}", shown(line)),
                    ),
                ));
            }
        }
    }
    if vertices.is_empty() {
        let zero = bytes.iter().take(4096).position(|&b| b == 0);
        let message = if let Some(at) = zero {
            format!(
                "no points: at byte offset {at} a zero byte: the file is not text; expected lines of \
                 x y z numbers{}",
                super::sniff(bytes)
                    .map(|k| format!(" (it looks like {k}: give it the right extension)"))
                    .unwrap_or_default()
            )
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
        read("t.xyz", text.as_bytes()).unwrap_or_else(|e| panic!("{e}"))
    }

    fn bad(text: &str) -> ReadError {
        read("t.xyz", text.as_bytes()).unwrap_err()
    }

    fn with_columns(text: &str, c: &str) -> Result<Survey, ReadError> {
        let o = ReadOptions { columns: Some(c.parse().unwrap()), ..ReadOptions::default() };
        read_with("t.txt", text.as_bytes(), &o, &mut NoProgress)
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
    fn column_names_pick_the_columns() {
        let s =
            ok("id,x,y,z,r,g,b\n1,477791.5,6771773.25,297.5,255,0,0\n2,477792.5,6771774.25,298,0,255,0\n");
        assert_eq!(s.vertices[0], DVec3::new(477791.5, 6771773.25, 297.5));
        let s = ok("Northing;Easting;Elevation\n6771773,25;477791,5;297,5\n6771774;477792;298\n");
        assert_eq!(s.vertices[0], DVec3::new(477791.5, 6771773.25, 297.5));
        let s = ok("# x y z intensity\n1.5 2.5 3.5 17\n4.5 5.5 6.5 20\n");
        assert_eq!(s.vertices[1], DVec3::new(4.5, 5.5, 6.5));
    }

    #[test]
    fn an_id_or_string_column_is_refused_not_guessed() {
        let e =
            bad("1 477791.06 6771773.94 297.07\n2 477790.80 6771773.94 297.22\n3 477790.1 6771773.1 297.3\n");
        assert_eq!(e.line, Some(1));
        assert!(
            e.message.contains("small integers (1, 2, 3)") && e.message.contains("2,3,4"),
            "{}",
            e.message
        );
        let s =
            with_columns("1 477791.06 6771773.94 297.07\n2 477790.80 6771773.94 297.22\n", "2,3,4").unwrap();
        assert_eq!(s.vertices[1], DVec3::new(477790.80, 6771773.94, 297.22));
        // A Surpac string file named .txt: the string number and Y before X.
        let surpac = "test310text,05-Jan-26,TEST,310\n0,     6772156.548,      478296.203,         310.000,           0.000,           0.000,           0.000\n511, 6772122.145, 478337.755, 310.000, S4_310_511\n511, 6772221.268, 478419.824, 310.000, S4_310_511\n";
        let e = read("holes.csv", surpac.as_bytes()).unwrap_err();
        assert!(e.message.contains("Surpac string number") && e.message.contains("3,2,4"), "{}", e.message);
        let zeros =
            surpac.replace("6772156.548", "0").replace("478296.203", "0").replace("310.000,  ", "0,  ");
        let e = read("holes.csv", zeros.as_bytes()).unwrap_err();
        assert!(e.message.contains("record of zeros"), "{}", e.message);
        let e =
            read("holes.csv", surpac.lines().skip(2).collect::<Vec<_>>().join("\n").as_bytes()).unwrap_err();
        assert!(e.message.contains("Surpac string number") && e.message.contains("3,2,4"), "{}", e.message);
        let s = with_columns(&surpac.lines().skip(2).collect::<Vec<_>>().join("\n"), "3,2,4").unwrap();
        assert_eq!(s.vertices[0], DVec3::new(478337.755, 6772122.145, 310.0));
        // Integer grids and a first point at the origin are fine.
        assert_eq!(ok("440750 3751290 107 5\n440810 3751290 123 5\n").vertices.len(), 2);
        assert_eq!(ok("0 0 0\n1 0 0\n0 1 0\n").vertices.len(), 3);
        assert_eq!(ok("1 2 3\n4 5 6\n").vertices.len(), 2);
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
        assert!(e.message.starts_with("line 2: expected 3 numbers (x y z), found '1 2'"), "{}", e.message);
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
        let e = read("t.xyz", b"LASF\x01\x00\x00\x00\x00\x00\x00").unwrap_err();
        assert!(
            e.message.contains("looks like a LAS/LAZ point cloud") && !e.message.contains('\0'),
            "{}",
            e.message
        );
    }

    #[test]
    fn a_first_point_with_text_in_it_is_an_error_and_a_header_with_numbers_a_warning() {
        let e = bad("1 abc 3\n1 2 3\n");
        assert_eq!(e.line, Some(1));
        assert!(e.message.contains("expected 3 numbers (x y z), found '1 abc 3'"), "{}", e.message);
        let s = ok("pit scan 2 of 3\n1 2 3\n");
        assert_eq!(s.vertices.len(), 1);
        assert_eq!(s.warnings.len(), 1);
        assert_eq!(s.warnings[0].line, Some(1));
    }
}
