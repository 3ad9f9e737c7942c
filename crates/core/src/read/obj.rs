//! Wavefront OBJ: `v x y z` and `f` lines (`v`, `v/vt`, `v/vt/vn`, `v//vn`, negative
//! indices relative to the vertices so far; polygons fan-triangulated). Other
//! statements (normals, texture coordinates, groups, materials) are ignored; `l`,
//! `p`, `curv` and `surf` geometry is counted in a warning.

use super::{ReadError, shown};
use crate::geom::DVec3;
use crate::survey::{Survey, SurveyCounts, Warning};

/// Read an OBJ file.
///
/// # Errors
/// [`ReadError`] naming the line: a `v` line without 3 finite numbers, a face index
/// that is not a number, is 0, or is outside the vertices.
pub fn read(name: &str, bytes: &[u8]) -> Result<Survey, ReadError> {
    let err = |line: usize, message: String| ReadError {
        file: name.into(),
        line: Some(line),
        entity: None,
        message,
    };
    let mut s = Survey { name: name.into(), ..Survey::default() };
    s.vertices.reserve(bytes.len() / 64);
    s.triangles.reserve(bytes.len() / 64);
    let mut face: Vec<u32> = Vec::new();
    // Faces whose positive indices point past the vertices read so far: checked at
    // the end (OBJ allows vertices after the faces that use them).
    let mut forward: Option<(usize, usize)> = None;
    let mut faces = 0usize;
    let mut short = (0usize, 0usize);
    let mut degenerate = (0usize, 0usize);
    let mut other_geometry = (0usize, 0usize);
    for (i, raw) in bytes.split(|&b| b == b'\n').enumerate() {
        let line_no = i + 1;
        let line = raw.trim_ascii();
        let mut words = line.split(|b| b.is_ascii_whitespace()).filter(|w| !w.is_empty());
        let Some(key) = words.next() else { continue };
        match key {
            b"v" => {
                let mut p = [0.0; 3];
                for (k, c) in p.iter_mut().enumerate() {
                    let w = words.next().ok_or_else(|| {
                        err(
                            line_no,
                            format!(
                                "line {line_no}: a vertex needs 3 numbers (v x y z), found '{}'",
                                shown(line)
                            ),
                        )
                    })?;
                    let v =
                        std::str::from_utf8(w).ok().and_then(|t| t.parse::<f64>().ok()).ok_or_else(|| {
                            err(
                                line_no,
                                format!(
                                    "line {line_no}: vertex {} is '{}', not a number",
                                    ["x", "y", "z"][k],
                                    shown(w)
                                ),
                            )
                        })?;
                    if !v.is_finite() {
                        return Err(err(
                            line_no,
                            format!(
                                "line {line_no}: vertex {} is '{}': coordinates must be finite numbers",
                                ["x", "y", "z"][k],
                                shown(w)
                            ),
                        ));
                    }
                    *c = v;
                }
                s.vertices.push(DVec3::from_array(p));
            }
            b"f" | b"fo" => {
                faces += 1;
                face.clear();
                let count = s.vertices.len() as i64;
                for w in words {
                    let first = w.split(|&b| b == b'/').next().unwrap_or(w);
                    let Some(i) = std::str::from_utf8(first).ok().and_then(|t| t.parse::<i64>().ok()) else {
                        return Err(err(
                            line_no,
                            format!("line {line_no}: face vertex '{}' is not an index", shown(w)),
                        ));
                    };
                    let k = if i > 0 {
                        i - 1
                    } else if i < 0 {
                        count + i
                    } else {
                        return Err(err(
                            line_no,
                            format!("line {line_no}: face index 0 (OBJ indices start at 1)"),
                        ));
                    };
                    if k < 0 || k > i64::from(u32::MAX) {
                        return Err(err(
                            line_no,
                            format!(
                                "line {line_no}: face index {i} is outside the {count} vertices read so far"
                            ),
                        ));
                    }
                    if k >= count && forward.is_none_or(|(_, m)| (k as usize) > m) {
                        forward = Some((line_no, k as usize));
                    }
                    face.push(k as u32);
                }
                if face.len() < 3 {
                    short.0 += 1;
                    if short.1 == 0 {
                        short.1 = line_no;
                    }
                    continue;
                }
                for w in 1..face.len() - 1 {
                    let t = [face[0], face[w], face[w + 1]];
                    if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                        degenerate.0 += 1;
                        if degenerate.1 == 0 {
                            degenerate.1 = line_no;
                        }
                        continue;
                    }
                    s.triangles.push(t);
                }
            }
            b"l" | b"p" | b"curv" | b"curv2" | b"surf" => {
                other_geometry.0 += 1;
                if other_geometry.1 == 0 {
                    other_geometry.1 = line_no;
                }
            }
            _ => {}
        }
        // A trailing backslash continues the statement: not supported, so say so.
        if line.ends_with(b"\\") {
            return Err(err(
                line_no,
                format!("line {line_no}: a line continued with '\\' is not supported; join the lines"),
            ));
        }
    }
    if let Some((line, k)) = forward
        && k >= s.vertices.len()
    {
        return Err(err(
            line,
            format!("line {line}: face index {} is outside the file's {} vertices", k + 1, s.vertices.len()),
        ));
    }
    let warn = |(n, line): (usize, usize), what: &str| Warning {
        source: name.into(),
        line: Some(line),
        entity: None,
        message: format!("{what} ({n} in all; the first is at line {line})"),
    };
    if short.0 > 0 {
        s.warnings.push(warn(short, "skipped faces with fewer than 3 vertices"));
    }
    if degenerate.0 > 0 {
        s.warnings.push(warn(degenerate, "dropped triangles that repeat a vertex (no area)"));
    }
    if other_geometry.0 > 0 {
        s.warnings.push(warn(
            other_geometry,
            "ignored line, point, curve and surface statements (l, p, curv, surf)",
        ));
    }
    if s.vertices.is_empty() {
        s.warnings
            .push(Warning::new(name, "no vertices ('v' lines) were found: the file gives no survey data"));
    }
    s.counts = SurveyCounts { faces, skipped: other_geometry.0, ..SurveyCounts::default() };
    Ok(s)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // tests may unwrap what they built
mod tests {
    use super::*;

    #[test]
    fn all_face_forms_and_negative_indices() {
        let text = "# c\nv 0 0 0\nv 1 0 0\r\nv 1 1 0\nv 0 1 0 1.0\nvt 0 0\nvn 0 0 1\n\
                    f 1 2 3\nf 1/1 3/1 4/1\nf 1/1/1 2/1/1 3/1/1\nf 1//1 3//1 4//1\nf -4 -3 -2 -1\n\
                    g x\nusemtl m\nl 1 2\n";
        let s = read("t.obj", text.as_bytes()).unwrap();
        assert_eq!(s.vertices.len(), 4);
        assert_eq!(s.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 1, 2], [0, 2, 3], [0, 1, 2], [0, 2, 3]]);
        assert_eq!(s.counts.faces, 5);
        assert_eq!(s.warnings.len(), 1);
        assert_eq!(s.warnings[0].line, Some(15));
    }

    #[test]
    fn errors_name_the_line() {
        let e = read("t.obj", b"v 0 0 0\nv 1 0\n").unwrap_err();
        assert_eq!(e.line, Some(2));
        let e = read("t.obj", b"v 0 0 nan\n").unwrap_err();
        assert!(e.message.contains("finite"));
        let e = read("t.obj", b"v 0 0 0\nf 1 2 0\n").unwrap_err();
        assert_eq!(e.line, Some(2));
        let e = read("t.obj", b"v 0 0 0\nf 1 2 3\nv 1 0 0\n").unwrap_err();
        assert_eq!(e.line, Some(2));
        assert!(e.message.contains("index 3"), "{}", e.message);
        let e = read("t.obj", b"v 0 0 0\nf 1 -2 1\n").unwrap_err();
        assert_eq!(e.line, Some(2));
        let e = read("t.obj", b"v 0 0 0\nf 1 x 1\n").unwrap_err();
        assert!(e.message.contains("'x'"));
    }

    #[test]
    fn forward_references_and_degenerates() {
        let s = read("t.obj", b"f 1 2 3\nf 1 1 2\nf 1 2\nv 0 0 0\nv 1 0 0\nv 0 1 0\n").unwrap();
        assert_eq!(s.triangles, vec![[0, 1, 2]]);
        assert_eq!(s.warnings.len(), 2);
    }
}
