//! PLY, ASCII, binary little-endian and binary big-endian: the project's `.points` and
//! `.tss` files (see [`crate::write::ply`]) and meshes from MeshLab, CloudCompare & co.
//!
//! `element vertex` with `x y z` of any numeric type (other properties, lists included,
//! are skipped), `element face` with a list named `vertex_indices` or `vertex_index`
//! (any count and index types; polygons are fan-triangulated); other elements are
//! skipped. [`read_comments`] gives back the header's `comment` lines, e.g. the origin
//! shift `quarry origin 477971 6771696 226` the writer puts there.

use super::ReadError;
use crate::geom::DVec3;
use crate::survey::{Survey, SurveyCounts, Warning};

/// A PLY scalar type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(s: &str) -> Option<Scalar> {
        Some(match s {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Prop {
    Scalar(Scalar),
    List(Scalar, Scalar),
}

#[derive(Debug)]
struct Property {
    name: String,
    kind: Prop,
}

#[derive(Debug)]
struct Element {
    name: String,
    count: usize,
    props: Vec<Property>,
    line: usize,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Encoding {
    Ascii,
    Little,
    Big,
}

#[derive(Debug)]
struct Header {
    encoding: Encoding,
    elements: Vec<Element>,
    comments: Vec<String>,
    /// Byte offset of the body.
    body: usize,
    /// Number of header lines (the body's first line is `lines + 1`).
    lines: usize,
}

/// The header's `comment` lines (without the word `comment`), in order; empty when
/// the bytes are not PLY. The project's writer puts the origin shift here.
pub fn read_comments(bytes: &[u8]) -> Vec<String> {
    if let Ok(h) = header("", bytes) {
        return h.comments;
    }
    // A damaged header: the comment lines before the damage.
    let mut out = Vec::new();
    if !bytes.starts_with(b"ply") {
        return out;
    }
    for line in bytes.split(|&b| b == b'\n').skip(1) {
        let line = line.strip_suffix(b"\r").unwrap_or(line);
        if line.trim_ascii() == b"end_header" {
            break;
        }
        if let Some(rest) = line.strip_prefix(b"comment")
            && (rest.is_empty() || rest[0] == b' ' || rest[0] == b'\t')
        {
            out.push(String::from_utf8_lossy(rest.strip_prefix(b" ").unwrap_or(rest)).into_owned());
        }
    }
    out
}

fn header(name: &str, bytes: &[u8]) -> Result<Header, ReadError> {
    let err = |line: usize, message: String| ReadError {
        file: name.into(),
        line: Some(line),
        entity: None,
        message,
    };
    let mut at = 0usize;
    let mut line_no = 0usize;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut comments = Vec::new();
    loop {
        let rest = &bytes[at..];
        if rest.is_empty() {
            return Err(err(
                line_no.max(1),
                "the PLY header has no 'end_header' line: the file is truncated or not PLY".into(),
            ));
        }
        let (raw, used) = match rest.iter().position(|&b| b == b'\n') {
            Some(i) => (&rest[..i], i + 1),
            None => (rest, rest.len()),
        };
        at += used;
        line_no += 1;
        let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
        let text = String::from_utf8_lossy(raw);
        let mut words = text.split_ascii_whitespace();
        let first = words.next().unwrap_or("");
        if line_no == 1 {
            if first != "ply" {
                return Err(err(1, "line 1: a PLY file starts with 'ply'; this file does not".into()));
            }
            continue;
        }
        match first {
            "" => {}
            "format" => {
                encoding = Some(match words.next() {
                    Some("ascii") => Encoding::Ascii,
                    Some("binary_little_endian") => Encoding::Little,
                    Some("binary_big_endian") => Encoding::Big,
                    other => {
                        return Err(err(
                            line_no,
                            format!(
                                "line {line_no}: unknown PLY format '{}' (expected ascii, \
                                 binary_little_endian or binary_big_endian)",
                                other.unwrap_or("")
                            ),
                        ));
                    }
                });
            }
            "comment" => {
                let rest = raw.strip_prefix(b"comment").unwrap_or(raw);
                comments.push(String::from_utf8_lossy(rest.strip_prefix(b" ").unwrap_or(rest)).into_owned());
            }
            "obj_info" => {}
            "element" => {
                let (Some(ename), Some(count)) = (words.next(), words.next()) else {
                    return Err(err(
                        line_no,
                        format!("line {line_no}: expected 'element <name> <count>', found '{text}'"),
                    ));
                };
                let Ok(count) = count.parse::<usize>() else {
                    return Err(err(
                        line_no,
                        format!(
                            "line {line_no}: the count of element '{ename}' is '{count}', not a whole number"
                        ),
                    ));
                };
                elements.push(Element { name: ename.into(), count, props: Vec::new(), line: line_no });
            }
            "property" => {
                let Some(el) = elements.last_mut() else {
                    return Err(err(line_no, format!("line {line_no}: a property before any element")));
                };
                let ty = words.next().unwrap_or("");
                let kind = if ty == "list" {
                    let (c, i) = (words.next().unwrap_or(""), words.next().unwrap_or(""));
                    match (Scalar::parse(c), Scalar::parse(i)) {
                        (Some(c), Some(i)) => Prop::List(c, i),
                        _ => {
                            return Err(err(
                                line_no,
                                format!(
                                    "line {line_no}: unknown list property types '{c} {i}' (PLY types are char uchar short ushort int uint float double)"
                                ),
                            ));
                        }
                    }
                } else {
                    match Scalar::parse(ty) {
                        Some(s) => Prop::Scalar(s),
                        None => {
                            return Err(err(
                                line_no,
                                format!(
                                    "line {line_no}: unknown property type '{ty}' (PLY types are char uchar short ushort int uint float double)"
                                ),
                            ));
                        }
                    }
                };
                let Some(pname) = words.next() else {
                    return Err(err(line_no, format!("line {line_no}: the property has no name")));
                };
                el.props.push(Property { name: pname.into(), kind });
            }
            "end_header" => break,
            other => {
                return Err(err(line_no, format!("line {line_no}: unknown PLY header keyword '{other}'")));
            }
        }
    }
    let Some(encoding) = encoding else {
        return Err(err(line_no, "the PLY header has no 'format' line".into()));
    };
    Ok(Header { encoding, elements, comments, body: at, lines: line_no })
}

/// Where the vertex coordinates and face indices are.
struct Layout {
    /// Property indices of x, y, z in the vertex element.
    xyz: [usize; 3],
    /// Property index of the face list.
    list: Option<usize>,
}

/// Read a PLY file.
///
/// # Errors
/// [`ReadError`] naming the header line (bad header) or the element and its index
/// (bad or missing value, NaN coordinate, face index out of range, truncated body).
pub fn read(name: &str, bytes: &[u8]) -> Result<Survey, ReadError> {
    let h = header(name, bytes)?;
    let mut warnings = Vec::new();
    let Some(vi) = h.elements.iter().position(|e| e.name == "vertex") else {
        return Err(ReadError {
            file: name.into(),
            line: Some(h.lines),
            entity: None,
            message: "the PLY header declares no 'element vertex': no points to read".into(),
        });
    };
    let vel = &h.elements[vi];
    let mut xyz = [0; 3];
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        match vel.props.iter().position(|p| p.name == *axis) {
            Some(i) if matches!(vel.props[i].kind, Prop::Scalar(_)) => xyz[k] = i,
            _ => {
                return Err(ReadError {
                    file: name.into(),
                    line: Some(vel.line),
                    entity: None,
                    message: format!(
                        "line {}: element vertex has no scalar property '{axis}': expected x, y and z vertex properties",
                        vel.line
                    ),
                });
            }
        }
    }
    let nverts = vel.count;
    let fi = h.elements.iter().position(|e| e.name == "face");
    let list = fi.and_then(|f| {
        h.elements[f].props.iter().position(|p| {
            (p.name == "vertex_indices" || p.name == "vertex_index") && matches!(p.kind, Prop::List(..))
        })
    });
    if let (Some(f), None) = (fi, list)
        && h.elements[f].count > 0
    {
        warnings.push(Warning {
            source: name.into(),
            line: Some(h.elements[f].line),
            entity: None,
            message:
                "element face has no list property 'vertex_indices' or 'vertex_index': its faces were skipped"
                    .into(),
        });
    }
    for e in &h.elements {
        if e.name != "vertex" && e.name != "face" && e.count > 0 {
            warnings.push(Warning {
                source: name.into(),
                line: Some(e.line),
                entity: None,
                message: format!(
                    "skipped element '{}' ({} items): only vertex and face are read",
                    e.name, e.count
                ),
            });
        }
    }
    let layout = Layout { xyz, list };
    let mut s = Survey { name: name.into(), ..Survey::default() };
    let mut body =
        Body { name, bytes, at: h.body, line: h.lines, encoding: h.encoding, short: 0, first_short: None };
    let remaining = bytes.len().saturating_sub(h.body);
    for (ei, e) in h.elements.iter().enumerate() {
        let role = if ei == vi {
            Role::Vertex
        } else if Some(ei) == fi && list.is_some() {
            Role::Face
        } else {
            Role::Skip
        };
        match role {
            Role::Vertex => s.vertices.reserve(e.count.min(remaining / 3 + 1)),
            Role::Face => s.triangles.reserve(e.count.min(remaining / 4 + 1)),
            Role::Skip => {}
        }
        if e.props.is_empty() {
            // Items without properties hold no bytes (and would only spin).
            continue;
        }
        for index in 0..e.count {
            body.instance(e, index, role, &layout, nverts, &mut s)?;
        }
    }
    if body.encoding == Encoding::Ascii {
        body.ascii_tail()?;
    } else if body.at < bytes.len() {
        let extra = bytes.len() - body.at;
        warnings.push(Warning::new(name, format!("{extra} bytes after the last element were ignored")));
    }
    if body.short > 0 {
        let (face, n) = body.first_short.unwrap_or((0, 0));
        warnings.push(Warning {
            source: name.into(),
            line: None,
            entity: Some(format!("face {face}")),
            message: format!(
                "skipped {} face(s) with fewer than 3 vertices (the first, face {face}, has {n})",
                body.short
            ),
        });
    }
    s.counts = SurveyCounts {
        points: if fi.is_none() { s.vertices.len() } else { 0 },
        faces: fi.map_or(0, |f| if list.is_some() { h.elements[f].count } else { 0 }),
        ..SurveyCounts::default()
    };
    s.warnings = warnings;
    Ok(s)
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Role {
    Vertex,
    Face,
    Skip,
}

/// The body being read.
struct Body<'a> {
    name: &'a str,
    bytes: &'a [u8],
    at: usize,
    /// ASCII: the last line read.
    line: usize,
    encoding: Encoding,
    short: usize,
    first_short: Option<(usize, usize)>,
}

impl<'a> Body<'a> {
    fn err(&self, line: Option<usize>, element: &str, index: usize, message: String) -> ReadError {
        ReadError { file: self.name.into(), line, entity: Some(format!("{element} {index}")), message }
    }

    fn instance(
        &mut self,
        e: &Element,
        index: usize,
        role: Role,
        layout: &Layout,
        nverts: usize,
        s: &mut Survey,
    ) -> Result<(), ReadError> {
        let mut xyz = [0.0; 3];
        let mut poly: [i64; 8] = [0; 8];
        let mut long: Vec<i64> = Vec::new();
        let mut plen = 0usize;
        if self.encoding == Encoding::Ascii {
            let line = self.next_line().ok_or_else(|| {
                self.err(
                    None,
                    &e.name,
                    index,
                    format!(
                        "the file ends before {} {index} (the header declares {}): it is truncated",
                        e.name, e.count
                    ),
                )
            })?;
            let ln = self.line;
            let mut words = line.split(|b| b.is_ascii_whitespace()).filter(|w| !w.is_empty());
            for (pi, p) in e.props.iter().enumerate() {
                let mut word = |what: &str| -> Result<f64, ReadError> {
                    let w = words.next().ok_or_else(|| {
                        self.err(
                            Some(ln),
                            &e.name,
                            index,
                            format!("line {ln}: {} {index} ends before its {what}", e.name),
                        )
                    })?;
                    std::str::from_utf8(w).ok().and_then(|t| t.parse::<f64>().ok()).ok_or_else(|| {
                        self.err(
                            Some(ln),
                            &e.name,
                            index,
                            format!(
                                "line {ln}: {what} of {} {index} is '{}', not a number",
                                e.name,
                                String::from_utf8_lossy(w)
                            ),
                        )
                    })
                };
                match p.kind {
                    Prop::Scalar(_) => {
                        let v = word(&format!("property '{}'", p.name))?;
                        if role == Role::Vertex
                            && let Some(k) = layout.xyz.iter().position(|&x| x == pi)
                        {
                            xyz[k] = v;
                        }
                    }
                    Prop::List(..) => {
                        let n = word(&format!("list '{}' length", p.name))?;
                        if !(n >= 0.0 && n.fract() == 0.0 && n <= line.len() as f64) {
                            return Err(self.err(
                                Some(ln),
                                &e.name,
                                index,
                                format!("line {ln}: list '{}' of {} {index} has length {n}", p.name, e.name),
                            ));
                        }
                        let take = role == Role::Face && layout.list == Some(pi);
                        for _ in 0..n as usize {
                            let v = word(&format!("list '{}' item", p.name))?;
                            if take {
                                push_index(&mut poly, &mut long, &mut plen, v);
                            }
                        }
                    }
                }
            }
            if words.next().is_some() && role != Role::Skip {
                return Err(self.err(
                    Some(ln),
                    &e.name,
                    index,
                    format!(
                        "line {ln}: {} {index} has more values than its {} properties",
                        e.name,
                        e.props.len()
                    ),
                ));
            }
        } else {
            for (pi, p) in e.props.iter().enumerate() {
                match p.kind {
                    Prop::Scalar(t) => {
                        if role == Role::Vertex
                            && let Some(k) = layout.xyz.iter().position(|&x| x == pi)
                        {
                            xyz[k] = self.scalar(t, e, index)?;
                            continue;
                        }
                        self.skip(t.size(), e, index)?;
                    }
                    Prop::List(c, t) => {
                        let n = self.scalar(c, e, index)?;
                        if !(n >= 0.0 && n.fract() == 0.0) {
                            return Err(self.err(
                                Some(self.at + 1),
                                &e.name,
                                index,
                                format!(
                                    "at byte offset {}: list '{}' of {} {index} has length {n}",
                                    self.at, p.name, e.name
                                ),
                            ));
                        }
                        let n = n as usize;
                        if role == Role::Face && layout.list == Some(pi) {
                            for _ in 0..n {
                                let v = self.scalar(t, e, index)?;
                                push_index(&mut poly, &mut long, &mut plen, v);
                            }
                        } else {
                            self.skip(n.saturating_mul(t.size()), e, index)?;
                        }
                    }
                }
            }
        }
        match role {
            Role::Vertex => {
                if let Some(k) = xyz.iter().position(|v| !v.is_finite()) {
                    return Err(self.err(
                        None,
                        "vertex",
                        index,
                        format!(
                            "vertex {index}: {} is {}, not a finite number; fix the file",
                            ["x", "y", "z"][k],
                            xyz[k]
                        ),
                    ));
                }
                s.vertices.push(DVec3::from_array(xyz));
            }
            Role::Face => {
                let idx: &[i64] = if plen <= poly.len() { &poly[..plen] } else { &long };
                if let Some(&bad) = idx.iter().find(|&&i| i < 0 || i as u64 >= nverts as u64) {
                    return Err(self.err(
                        None,
                        "face",
                        index,
                        format!("face {index}: vertex index {bad} is out of range (the file has {nverts} vertices); fix the file"),
                    ));
                }
                if idx.len() < 3 {
                    self.short += 1;
                    if self.first_short.is_none() {
                        self.first_short = Some((index, idx.len()));
                    }
                } else {
                    for w in 1..idx.len() - 1 {
                        s.triangles.push([idx[0] as u32, idx[w] as u32, idx[w + 1] as u32]);
                    }
                }
            }
            Role::Skip => {}
        }
        Ok(())
    }

    fn next_line(&mut self) -> Option<&'a [u8]> {
        loop {
            let bytes: &'a [u8] = self.bytes;
            let rest = bytes.get(self.at..).filter(|r| !r.is_empty())?;
            let (raw, used) = match rest.iter().position(|&b| b == b'\n') {
                Some(i) => (&rest[..i], i + 1),
                None => (rest, rest.len()),
            };
            self.at += used;
            self.line += 1;
            let t = raw.trim_ascii();
            if !t.is_empty() {
                return Some(t);
            }
        }
    }

    /// Only blank lines may follow the last element.
    fn ascii_tail(&mut self) -> Result<(), ReadError> {
        if self.next_line().is_some() {
            let ln = self.line;
            return Err(ReadError {
                file: self.name.into(),
                line: Some(ln),
                entity: None,
                message: format!(
                    "line {ln}: more data than the header declares: the element counts are wrong"
                ),
            });
        }
        Ok(())
    }

    fn take(&mut self, n: usize, e: &Element, index: usize) -> Result<&'a [u8], ReadError> {
        let start = self.at;
        let bytes: &'a [u8] = self.bytes;
        match bytes.get(start..start.saturating_add(n)) {
            Some(b) => {
                self.at += n;
                Ok(b)
            }
            None => Err(self.err(
                Some(start + 1),
                &e.name,
                index,
                format!(
                    "at byte offset {start}: the file ends inside {} {index} (the header declares {}): it is truncated",
                    e.name, e.count
                ),
            )),
        }
    }

    fn skip(&mut self, n: usize, e: &Element, index: usize) -> Result<(), ReadError> {
        self.take(n, e, index).map(|_| ())
    }

    fn scalar(&mut self, t: Scalar, e: &Element, index: usize) -> Result<f64, ReadError> {
        let big = self.encoding == Encoding::Big;
        let b = self.take(t.size(), e, index)?;
        let mut a = [0u8; 8];
        a[..b.len()].copy_from_slice(b);
        if big {
            a[..b.len()].reverse();
        }
        Ok(match t {
            Scalar::I8 => f64::from(a[0] as i8),
            Scalar::U8 => f64::from(a[0]),
            Scalar::I16 => f64::from(i16::from_le_bytes([a[0], a[1]])),
            Scalar::U16 => f64::from(u16::from_le_bytes([a[0], a[1]])),
            Scalar::I32 => f64::from(i32::from_le_bytes([a[0], a[1], a[2], a[3]])),
            Scalar::U32 => f64::from(u32::from_le_bytes([a[0], a[1], a[2], a[3]])),
            Scalar::F32 => f64::from(f32::from_le_bytes([a[0], a[1], a[2], a[3]])),
            Scalar::F64 => f64::from_le_bytes(a),
        })
    }
}

/// Appends a face index (as read, a float) to the small buffer or the spill vector.
fn push_index(poly: &mut [i64; 8], long: &mut Vec<i64>, plen: &mut usize, v: f64) {
    // A non-integral or huge index is made -1 so the range check reports it.
    let i = if v.fract() == 0.0 && v.abs() < 9.0e15 { v as i64 } else { -1 };
    if *plen < poly.len() {
        poly[*plen] = i;
    } else {
        if *plen == poly.len() {
            long.extend_from_slice(poly);
        }
        long.push(i);
    }
    *plen += 1;
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // tests may unwrap what they built
mod tests {
    use super::*;

    const ASCII: &str = "ply\nformat ascii 1.0\ncomment quarry origin 1 2 3\nelement vertex 4\n\
        property float x\nproperty float y\nproperty float z\nproperty uchar red\n\
        element face 2\nproperty list uchar int vertex_indices\nelement edge 1\n\
        property int vertex1\nproperty int vertex2\nend_header\n\
        0 0 0 255\n1 0 0 0\n1 1 0 0\n0 1 0.5 0\n4 0 1 2 3\n3 0 1 2\n0 1\n";

    #[test]
    fn ascii_quad_fans_and_comments() {
        let s = read("t.ply", ASCII.as_bytes()).unwrap();
        assert_eq!(s.vertices.len(), 4);
        assert_eq!(s.vertices[3], DVec3::new(0.0, 1.0, 0.5));
        assert_eq!(s.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 1, 2]]);
        assert_eq!(s.counts.faces, 2);
        assert_eq!(s.warnings.len(), 1, "{:?}", s.warnings);
        assert_eq!(read_comments(ASCII.as_bytes()), vec!["quarry origin 1 2 3".to_string()]);
    }

    fn binary(big: bool) -> Vec<u8> {
        let mut b = format!(
            "ply\r\nformat {} 1.0\r\nelement vertex 3\r\nproperty short x\r\nproperty list uchar uchar junk\r\n\
             property double y\r\nproperty float z\r\nelement face 1\r\nproperty uchar flags\r\n\
             property list uint ushort vertex_index\r\nend_header\r\n",
            if big { "binary_big_endian" } else { "binary_little_endian" }
        )
        .into_bytes();
        let e = |v: &[u8]| -> Vec<u8> {
            let mut v = v.to_vec();
            if big {
                v.reverse();
            }
            v
        };
        for (i, (x, y, z)) in
            [(1i16, 2.5f64, -1.0f32), (-3, 4.0, 0.25), (7, 8.0, 9.0)].into_iter().enumerate()
        {
            b.extend(e(&x.to_le_bytes()));
            b.push(i as u8);
            b.extend(std::iter::repeat_n(0xAB, i));
            b.extend(e(&y.to_le_bytes()));
            b.extend(e(&z.to_le_bytes()));
        }
        b.push(9);
        b.extend(e(&3u32.to_le_bytes()));
        for i in [2u16, 1, 0] {
            b.extend(e(&i.to_le_bytes()));
        }
        b
    }

    #[test]
    fn binary_both_endians_any_types() {
        for big in [false, true] {
            let s = read("t.ply", &binary(big)).unwrap();
            assert_eq!(
                s.vertices,
                vec![DVec3::new(1.0, 2.5, -1.0), DVec3::new(-3.0, 4.0, 0.25), DVec3::new(7.0, 8.0, 9.0)]
            );
            assert_eq!(s.triangles, vec![[2, 1, 0]]);
            assert!(s.warnings.is_empty(), "{:?}", s.warnings);
        }
    }

    #[test]
    fn elements_without_properties_do_not_spin() {
        let b = b"ply\nformat binary_little_endian 1.0\nelement junk 18446744073709551615\nelement vertex 0\nproperty double x\nproperty double y\nproperty double z\nend_header\n";
        let s = read("t.ply", b).unwrap();
        assert!(s.vertices.is_empty());
    }

    #[test]
    fn errors_name_header_line_or_element() {
        let e = read("t.ply", b"ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n")
            .unwrap_err();
        assert_eq!(e.line, Some(4));
        assert!(e.message.contains("'quad'"));
        let e = read("t.ply", b"plx\n").unwrap_err();
        assert_eq!(e.line, Some(1));
        let e = read("t.ply", b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n1 2 nan\n").unwrap_err();
        assert_eq!(e.entity.as_deref(), Some("vertex 1"));
        let e = read("t.ply", b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n1 2 3\n3 0 0 1\n").unwrap_err();
        assert_eq!(e.entity.as_deref(), Some("face 0"));
        assert!(e.message.contains("out of range"));
        let mut b = binary(false);
        b.truncate(b.len() - 3);
        let e = read("t.ply", &b).unwrap_err();
        assert_eq!(e.entity.as_deref(), Some("face 0"));
        assert!(e.message.contains("truncated"));
        let e = read(
            "t.ply",
            b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n",
        )
        .unwrap_err();
        assert!(e.message.contains("'z'"));
    }
}
