//! The reduced medial axis as files: Quarry's `.rmat` text (the thesis's `tss2rmat`
//! output, read back by `maphints --rmat`), OBJ lines and PLY edges; and the
//! skeleton with its thresholds as a ventilation network (CSV).
//!
//! `.rmat` (text, UTF-8, one record a line, `#` starts a comment line):
//! ```text
//! rmat 1
//! nodes N
//! node INDEX X Y Z RADIUS KIND        (KIND: end, corner or junction)
//! segments M
//! segment INDEX FROM TO LENGTH
//! ```
//! Coordinates and radii in the surface file's units and frame, written in full (the
//! shortest text that reads back as the same f64, so `maphints --rmat` sees the
//! skeleton it was given); indices 0-based, in order; LENGTH is the distance between
//! the two nodes (a check, recomputed on read).

use super::num::f64_string;
use crate::analyse::rmat::{Rmat, RmatKind, RmatNode, RmatSegment};
use crate::analyse::thresholds::{RegionKind, Thresholds};
use crate::geom::DVec3;
use std::fmt::Write as _;

/// The `.rmat` text of `rmat`, its nodes moved by `offset` (e.g. the survey origin).
pub fn write_rmat(rmat: &Rmat, offset: DVec3, comment: &str) -> Vec<u8> {
    let mut s = String::with_capacity(64 * (rmat.nodes.len() + rmat.segments.len()) + 256);
    for line in comment.lines() {
        let _ = writeln!(s, "# {line}");
    }
    let _ = writeln!(s, "rmat 1");
    let _ = writeln!(s, "nodes {}", rmat.nodes.len());
    for (i, n) in rmat.nodes.iter().enumerate() {
        let p = n.position + offset;
        let _ = writeln!(s, "node {i} {} {} {} {} {}", p.x, p.y, p.z, n.radius, n.kind.name());
    }
    let _ = writeln!(s, "segments {}", rmat.segments.len());
    for (i, g) in rmat.segments.iter().enumerate() {
        let _ = writeln!(s, "segment {i} {} {} {}", g.from, g.to, f64_string(rmat.length(i)));
    }
    s.into_bytes()
}

/// `rmat` as [`read_rmat`] gives it back from [`write_rmat`]'s text: node positions
/// moved into the file's frame and back, so a skeleton computed and one read from its
/// file are the same numbers to the last bit (and give the same thresholds and hints).
pub fn as_written(rmat: &Rmat, offset: DVec3) -> Rmat {
    let mut r = rmat.clone();
    r.through_frame(offset);
    r
}

/// Read `.rmat` text; node positions have `offset` subtracted.
///
/// # Errors
/// A message naming the 1-based line that does not fit the format.
pub fn read_rmat(text: &str, offset: DVec3) -> Result<Rmat, String> {
    let mut rmat = Rmat::default();
    let mut header = false;
    let mut expect_nodes = None;
    let mut expect_segments = None;
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        let at = i + 1;
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let f: Vec<&str> = line.split_whitespace().collect();
        let num = |k: usize| -> Result<f64, String> {
            f.get(k)
                .and_then(|x| x.parse::<f64>().ok())
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("line {at}: field {} of `{line}` is not a finite number", k + 1))
        };
        let index = |k: usize| -> Result<usize, String> {
            f.get(k)
                .and_then(|x| x.parse::<usize>().ok())
                .ok_or_else(|| format!("line {at}: field {} of `{line}` is not an index", k + 1))
        };
        match f[0] {
            "rmat" if !header => {
                if f.get(1) != Some(&"1") {
                    return Err(format!("line {at}: only `rmat 1` files are known, found `{line}`"));
                }
                header = true;
            }
            _ if !header => {
                return Err(format!("line {at}: an .rmat file starts with `rmat 1`, found `{line}`"));
            }
            "nodes" => expect_nodes = Some(index(1)?),
            "segments" => expect_segments = Some(index(1)?),
            "node" => {
                if index(1)? != rmat.nodes.len() {
                    return Err(format!(
                        "line {at}: node {} out of order (expected {})",
                        f[1],
                        rmat.nodes.len()
                    ));
                }
                let kind = match f.get(6).copied() {
                    Some("end") => RmatKind::End,
                    Some("corner") => RmatKind::Corner,
                    Some("junction") => RmatKind::Junction,
                    _ => {
                        return Err(format!(
                            "line {at}: the kind of a node is end, corner or junction: `{line}`"
                        ));
                    }
                };
                let p = DVec3::new(num(2)?, num(3)?, num(4)?) - offset;
                rmat.nodes.push(RmatNode { position: p, radius: num(5)?, kind });
            }
            "segment" => {
                if index(1)? != rmat.segments.len() {
                    return Err(format!(
                        "line {at}: segment {} out of order (expected {})",
                        f[1],
                        rmat.segments.len()
                    ));
                }
                let (a, b) = (index(2)?, index(3)?);
                if a >= rmat.nodes.len() || b >= rmat.nodes.len() {
                    return Err(format!(
                        "line {at}: segment {} joins node {} and {}, but there are {} nodes",
                        f[1],
                        a,
                        b,
                        rmat.nodes.len()
                    ));
                }
                rmat.segments.push(RmatSegment { from: a as u32, to: b as u32 });
            }
            other => return Err(format!("line {at}: unknown record `{other}`")),
        }
    }
    if !header {
        return Err("the file is empty: an .rmat file starts with `rmat 1`".into());
    }
    if expect_nodes.is_some_and(|n| n != rmat.nodes.len()) {
        return Err(format!("`nodes {}` but {} node lines", expect_nodes.unwrap_or(0), rmat.nodes.len()));
    }
    if expect_segments.is_some_and(|n| n != rmat.segments.len()) {
        return Err(format!(
            "`segments {}` but {} segment lines",
            expect_segments.unwrap_or(0),
            rmat.segments.len()
        ));
    }
    Ok(rmat)
}

/// OBJ text: a vertex per node, a line element per segment.
pub fn write_obj(rmat: &Rmat, offset: DVec3, comment: &str) -> Vec<u8> {
    let mut s = String::new();
    for line in comment.lines() {
        let _ = writeln!(s, "# {line}");
    }
    for n in &rmat.nodes {
        let p = n.position + offset;
        let _ = writeln!(s, "v {} {} {}", f64_string(p.x), f64_string(p.y), f64_string(p.z));
    }
    for g in &rmat.segments {
        let _ = writeln!(s, "l {} {}", g.from + 1, g.to + 1);
    }
    s.into_bytes()
}

/// ASCII PLY: vertices with their radius and kind (0 end, 1 corner, 2 junction),
/// and edges.
pub fn write_ply(rmat: &Rmat, offset: DVec3, comment: &str) -> Vec<u8> {
    let mut s = String::from("ply\nformat ascii 1.0\n");
    for line in comment.lines() {
        let _ = writeln!(s, "comment {line}");
    }
    let _ = writeln!(s, "element vertex {}", rmat.nodes.len());
    s.push_str("property double x\nproperty double y\nproperty double z\nproperty double radius\nproperty uchar kind\n");
    let _ = writeln!(s, "element edge {}", rmat.segments.len());
    s.push_str("property int vertex1\nproperty int vertex2\nend_header\n");
    for n in &rmat.nodes {
        let p = n.position + offset;
        let kind = match n.kind {
            RmatKind::End => 0,
            RmatKind::Corner => 1,
            RmatKind::Junction => 2,
        };
        let _ = writeln!(
            s,
            "{} {} {} {} {kind}",
            f64_string(p.x),
            f64_string(p.y),
            f64_string(p.z),
            f64_string(n.radius)
        );
    }
    for g in &rmat.segments {
        let _ = writeln!(s, "{} {}", g.from, g.to);
    }
    s.into_bytes()
}

/// The ventilation network as CSV, in two tables one after the other (a blank line
/// between), as network tools such as MFIRE take them after a column mapping:
/// ```text
/// node,x,y,z,kind,volume
/// branch,from,to,length,area,perimeter,volume
/// ```
/// A branch is a segment; its `area` is its smallest cross-section (square units),
/// `perimeter` that section's outline length, `volume` the segment region's; a node's
/// volume is its junction region's (0 at an end), so branch and node volumes sum to
/// the solid's. Coordinates and lengths in the surface's units.
pub fn write_network_csv(rmat: &Rmat, th: &Thresholds, offset: DVec3) -> Vec<u8> {
    let mut s = String::from("node,x,y,z,kind,volume\n");
    let mut node_volume = vec![0.0; rmat.nodes.len()];
    for r in &th.regions {
        if let RegionKind::Junction(v) = r.kind {
            node_volume[v as usize] = r.volume;
        }
    }
    for (i, n) in rmat.nodes.iter().enumerate() {
        let p = n.position + offset;
        let _ = writeln!(
            s,
            "{i},{},{},{},{},{}",
            f64_string(p.x),
            f64_string(p.y),
            f64_string(p.z),
            n.kind.name(),
            f64_string(node_volume[i])
        );
    }
    s.push_str("\nbranch,from,to,length,area,perimeter,volume\n");
    for (i, g) in rmat.segments.iter().enumerate() {
        let r = th.regions.get(i);
        let (area, perimeter) = r
            .and_then(|r| r.smallest.as_ref())
            .map(|x| {
                let n = x.polygon.len();
                (x.area, (0..n).map(|k| x.polygon[k].distance(x.polygon[(k + 1) % n])).sum::<f64>())
            })
            .unwrap_or((0.0, 0.0));
        let _ = writeln!(
            s,
            "{i},{},{},{},{},{},{}",
            g.from,
            g.to,
            f64_string(rmat.length(i)),
            f64_string(area),
            f64_string(perimeter),
            f64_string(r.map_or(0.0, |r| r.volume))
        );
    }
    s.into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Rmat {
        Rmat {
            nodes: vec![
                RmatNode { position: DVec3::new(0.0, 0.0, 0.0), radius: 2.0, kind: RmatKind::End },
                RmatNode { position: DVec3::new(10.0, 0.0, 0.0), radius: 2.5, kind: RmatKind::Junction },
                RmatNode { position: DVec3::new(10.0, 7.5, 0.0), radius: 2.0, kind: RmatKind::End },
            ],
            segments: vec![RmatSegment { from: 0, to: 1 }, RmatSegment { from: 1, to: 2 }],
            ..Rmat::default()
        }
    }

    #[test]
    fn a_skeleton_as_written_is_the_one_read() {
        // An origin far from the nodes: moving into the file's frame and back loses
        // the last bits, the same way on both paths.
        let r = sample();
        let origin = DVec3::new(512_345.678_9, 6_789_012.345_6, 123.456_7);
        let read = read_rmat(std::str::from_utf8(&write_rmat(&r, origin, "")).unwrap(), origin).unwrap();
        assert_eq!(as_written(&r, origin), read);
    }

    #[test]
    fn rmat_text_round_trips() {
        let r = sample();
        let o = DVec3::new(500_000.0, 7_000_000.0, 300.0);
        let text = String::from_utf8(write_rmat(&r, o, "test")).unwrap();
        assert!(text.starts_with("# test\nrmat 1\nnodes 3\nnode 0 500000 7000000 300 2 end\n"), "{text}");
        assert!(text.contains("segment 1 1 2 7.5\n"), "{text}");
        let back = read_rmat(&text, o).unwrap();
        assert_eq!(back.nodes, r.nodes);
        assert_eq!(back.segments, r.segments);
        assert!(read_rmat("node 0 1 2 3 4 end", DVec3::ZERO).unwrap_err().contains("line 1"));
        let bad = text.replace("segment 1 1 2", "segment 1 1 9");
        assert!(read_rmat(&bad, o).unwrap_err().contains("there are 3 nodes"), "{bad}");
        let bad = text.replace("junction", "tee");
        assert!(read_rmat(&bad, o).unwrap_err().contains("line 5"));
    }

    #[test]
    fn obj_and_ply_hold_the_graph() {
        let r = sample();
        let obj = String::from_utf8(write_obj(&r, DVec3::ZERO, "x")).unwrap();
        assert_eq!(obj.matches("\nv ").count() + usize::from(obj.starts_with("v ")), 3);
        assert!(obj.ends_with("l 1 2\nl 2 3\n"), "{obj}");
        let ply = String::from_utf8(write_ply(&r, DVec3::ZERO, "x")).unwrap();
        assert!(ply.contains("element vertex 3\n") && ply.contains("element edge 2\n"));
        assert!(ply.ends_with("10 7.5 0 2 0\n0 1\n1 2\n"), "{ply}");
    }
}
