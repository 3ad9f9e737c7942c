//! STL, ASCII and binary. Binary: an 80-byte header, a u32 facet count, then 50 bytes
//! a facet (normal, 3 corners as f32, 2 attribute bytes); a file that starts with
//! `solid` but has exactly the binary size is binary (many exporters do this).
//! STL repeats the corners of every facet: exactly equal corners are merged so the
//! mesh is indexed, and facets that collapse (two equal corners) are dropped with a
//! warning.

use std::collections::HashMap;

use super::ReadError;
use crate::geom::DVec3;
use crate::survey::{Survey, Warning};

/// Read an STL file.
///
/// # Errors
/// [`ReadError`] naming the line (ASCII) or byte offset (binary): a truncated binary
/// file, a vertex without 3 finite numbers, a facet without 3 vertices.
pub fn read(name: &str, bytes: &[u8]) -> Result<Survey, ReadError> {
    let binary_size =
        bytes.get(80..84).map(|b| 84u64 + 50 * u64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])));
    // "solid" starts ASCII STL, and the 80-byte header of many binary ones: text has no
    // zero bytes, binary facets (small counts, f32 coordinates) nearly always do.
    let ascii_like =
        bytes.trim_ascii_start().starts_with(b"solid") && !bytes.iter().take(1024).any(|&b| b == 0);
    if binary_size == Some(bytes.len() as u64) || !ascii_like {
        binary(name, bytes)
    } else {
        ascii(name, bytes)
    }
}

/// Merges exactly equal corners.
struct Welder {
    map: HashMap<[u64; 3], u32>,
    s: Survey,
    degenerate: usize,
    first_degenerate: Option<(Option<usize>, usize)>,
}

impl Welder {
    fn new(name: &str, facets: usize) -> Self {
        let mut s = Survey { name: name.into(), ..Survey::default() };
        s.triangles.reserve(facets);
        s.vertices.reserve(facets / 2 + 3);
        Welder { map: HashMap::with_capacity(facets / 2 + 3), s, degenerate: 0, first_degenerate: None }
    }

    fn vertex(&mut self, p: DVec3) -> u32 {
        let key = [(p.x + 0.0).to_bits(), (p.y + 0.0).to_bits(), (p.z + 0.0).to_bits()];
        let next = self.s.vertices.len() as u32;
        let i = *self.map.entry(key).or_insert(next);
        if i == next {
            self.s.vertices.push(p);
        }
        i
    }

    /// Adds a facet's fan; `line` is the ASCII line (None for binary), `facet` its index.
    fn facet(&mut self, corners: &[DVec3], line: Option<usize>, facet: usize) {
        self.s.counts.faces += 1;
        let idx: Vec<u32> = corners.iter().map(|&p| self.vertex(p)).collect();
        for w in 1..idx.len() - 1 {
            let t = [idx[0], idx[w], idx[w + 1]];
            if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                self.degenerate += 1;
                if self.first_degenerate.is_none() {
                    self.first_degenerate = Some((line, facet));
                }
                continue;
            }
            self.s.triangles.push(t);
        }
    }

    fn finish(mut self) -> Survey {
        if let Some((line, facet)) = self.first_degenerate {
            self.s.warnings.push(Warning {
                source: self.s.name.clone(),
                line,
                entity: Some(format!("facet {facet}")),
                message: format!(
                    "dropped {} facet triangle(s) with two equal corners (no area)",
                    self.degenerate
                ),
            });
        }
        if self.s.vertices.is_empty() {
            let name = self.s.name.clone();
            self.s.warnings.push(Warning::new(name, "the STL holds no facets: no survey data"));
        }
        self.s
    }
}

fn binary(name: &str, bytes: &[u8]) -> Result<Survey, ReadError> {
    let err = |offset: usize, message: String| ReadError {
        file: name.into(),
        line: Some(offset + 1),
        entity: None,
        message,
    };
    let Some(count) = bytes.get(80..84).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize) else {
        return Err(err(
            0,
            format!(
                "the file has {} bytes: too short for a binary STL (84 bytes of header and count) and \
                 it does not start with 'solid' (ASCII STL)",
                bytes.len()
            ),
        ));
    };
    let need = 84u64 + 50 * count as u64;
    if (bytes.len() as u64) < need {
        return Err(err(
            bytes.len(),
            format!(
                "at byte offset {}: binary STL declares {count} facets ({need} bytes) but the file \
                 ends here: it is truncated (or not an STL file)",
                bytes.len()
            ),
        ));
    }
    let mut w = Welder::new(name, count);
    for f in 0..count {
        let at = 84 + 50 * f;
        let rec = &bytes[at..at + 50];
        let mut c = [DVec3::ZERO; 3];
        for (k, p) in c.iter_mut().enumerate() {
            let mut v = [0.0; 3];
            for (j, x) in v.iter_mut().enumerate() {
                let o = 12 + 12 * k + 4 * j;
                *x = f64::from(f32::from_le_bytes([rec[o], rec[o + 1], rec[o + 2], rec[o + 3]]));
            }
            if v.iter().any(|x| !x.is_finite()) {
                let off = at + 12 + 12 * k;
                return Err(ReadError {
                    file: name.into(),
                    line: Some(off + 1),
                    entity: Some(format!("facet {f}")),
                    message: format!(
                        "at byte offset {off}: corner {} of facet {f} is not a finite number (NaN or infinity); fix the file",
                        k + 1
                    ),
                });
            }
            *p = DVec3::from_array(v);
        }
        w.facet(&c, None, f);
    }
    let mut s = w.finish();
    if (bytes.len() as u64) > need {
        let extra = bytes.len() as u64 - need;
        s.warnings.push(Warning::new(name, format!("{extra} bytes after the {count} facets were ignored")));
    }
    Ok(s)
}

fn ascii(name: &str, bytes: &[u8]) -> Result<Survey, ReadError> {
    let err = |line: usize, message: String| ReadError {
        file: name.into(),
        line: Some(line),
        entity: None,
        message,
    };
    let mut w = Welder::new(name, bytes.len() / 256);
    let mut corners: Vec<DVec3> = Vec::with_capacity(3);
    let mut in_loop: Option<usize> = None;
    let mut facet = 0usize;
    for (i, raw) in bytes.split(|&b| b == b'\n').enumerate() {
        let line_no = i + 1;
        let mut words = raw.split(|b| b.is_ascii_whitespace()).filter(|w| !w.is_empty());
        let Some(key) = words.next() else { continue };
        match key.to_ascii_lowercase().as_slice() {
            b"vertex" => {
                if in_loop.is_none() {
                    return Err(err(
                        line_no,
                        format!("line {line_no}: 'vertex' outside 'outer loop' ... 'endloop'"),
                    ));
                }
                let mut v = [0.0; 3];
                for (k, x) in v.iter_mut().enumerate() {
                    let word = words.next().unwrap_or(b"");
                    *x = std::str::from_utf8(word)
                        .ok()
                        .and_then(|t| t.parse::<f64>().ok())
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| {
                            err(
                                line_no,
                                format!(
                                    "line {line_no}: vertex {} is '{}', not a finite number (expected 'vertex x y z')",
                                    ["x", "y", "z"][k],
                                    String::from_utf8_lossy(word)
                                ),
                            )
                        })?;
                }
                corners.push(DVec3::from_array(v));
            }
            b"outer" => {
                corners.clear();
                in_loop = Some(line_no);
            }
            b"endloop" => {
                let start = in_loop.unwrap_or(line_no);
                if corners.len() < 3 {
                    return Err(err(
                        start,
                        format!(
                            "line {start}: facet {facet} has {} vertices; a facet needs 3",
                            corners.len()
                        ),
                    ));
                }
                w.facet(&corners, Some(start), facet);
                facet += 1;
                corners.clear();
                in_loop = None;
            }
            _ => {}
        }
    }
    if let Some(start) = in_loop {
        return Err(err(start, format!("line {start}: the file ends inside a facet: it is truncated")));
    }
    Ok(w.finish())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // tests may unwrap what they built
mod tests {
    use super::*;

    fn facet_bytes(c: [[f32; 3]; 3]) -> Vec<u8> {
        let mut b = vec![0u8; 12];
        for p in c {
            for x in p {
                b.extend_from_slice(&x.to_le_bytes());
            }
        }
        b.extend_from_slice(&[0, 0]);
        b
    }

    #[test]
    fn binary_merges_corners_even_with_solid_header() {
        let mut b = b"solid but binary".to_vec();
        b.resize(80, b' ');
        b.extend_from_slice(&3u32.to_le_bytes());
        b.extend(facet_bytes([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]));
        b.extend(facet_bytes([[1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]]));
        b.extend(facet_bytes([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [-0.0, 1.0, 0.0]]));
        let s = read("t.stl", &b).unwrap();
        assert_eq!(s.vertices.len(), 4);
        assert_eq!(s.triangles, vec![[0, 1, 2], [1, 3, 2]]);
        assert_eq!(s.counts.faces, 3);
        assert_eq!(s.warnings.len(), 1);
        assert_eq!(s.warnings[0].entity.as_deref(), Some("facet 2"));
        b.truncate(b.len() - 1);
        let e = read("t.stl", &b).unwrap_err();
        assert!(e.message.contains("truncated") || e.message.contains("finite"), "{}", e.message);
    }

    #[test]
    fn ascii_facets() {
        let t = "solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n   vertex 0 1 0\n  endloop\n endfacet\n\
                 facet normal 0 0 1\n outer loop\n vertex 1 0 0\n vertex 1 1 0\n vertex 0 1 0\n endloop\n endfacet\nendsolid x\n";
        let s = read("t.stl", t.as_bytes()).unwrap();
        assert_eq!(s.vertices.len(), 4);
        assert_eq!(s.triangles, vec![[0, 1, 2], [1, 3, 2]]);
        let e = read("t.stl", b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 nan 0\n")
            .unwrap_err();
        assert_eq!(e.line, Some(5));
        let e =
            read("t.stl", b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nendloop\n").unwrap_err();
        assert_eq!(e.line, Some(3));
    }
}
