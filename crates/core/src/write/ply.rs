//! PLY writer for the intermediate `.points` (point cloud) and `.tss` (triangulated
//! surface) files: binary little-endian, `double x y z`, `list uchar int
//! vertex_indices`, one `comment` line per line of `comment` (e.g. the origin shift
//! `quarry origin 477971 6771696 226`, read back by
//! [`read_comments`](crate::read::ply::read_comments)). MeshLab and CloudCompare open
//! these files; [`crate::read::ply::read`] gives back the same f64 bits.

use crate::geom::DVec3;

/// The header: format, comments, vertex element with double x y z.
fn header(out: &mut Vec<u8>, vertices: usize, faces: Option<usize>, comment: &str) {
    out.extend_from_slice(b"ply\nformat binary_little_endian 1.0\n");
    for line in comment.lines() {
        // A header line cannot hold a line break; other control characters are harmless.
        out.extend_from_slice(b"comment ");
        out.extend_from_slice(line.trim_end_matches('\r').as_bytes());
        out.push(b'\n');
    }
    out.extend_from_slice(format!("element vertex {vertices}\n").as_bytes());
    out.extend_from_slice(b"property double x\nproperty double y\nproperty double z\n");
    if let Some(f) = faces {
        out.extend_from_slice(format!("element face {f}\n").as_bytes());
        out.extend_from_slice(b"property list uchar int vertex_indices\n");
    }
    out.extend_from_slice(b"end_header\n");
}

fn push_vertices(out: &mut Vec<u8>, vertices: &[DVec3]) {
    for v in vertices {
        out.extend_from_slice(&v.x.to_le_bytes());
        out.extend_from_slice(&v.y.to_le_bytes());
        out.extend_from_slice(&v.z.to_le_bytes());
    }
}

/// A point cloud as binary PLY.
pub fn write_points(vertices: &[DVec3], comment: &str) -> Vec<u8> {
    let mut out = Vec::with_capacity(256 + comment.len() + vertices.len() * 24);
    header(&mut out, vertices.len(), None, comment);
    push_vertices(&mut out, vertices);
    out
}

/// A triangle mesh as binary PLY. Indices are written as PLY `int` (i32): meshes of
/// more than 2^31 vertices cannot be written this way.
pub fn write_mesh(vertices: &[DVec3], triangles: &[[u32; 3]], comment: &str) -> Vec<u8> {
    debug_assert!(vertices.len() <= i32::MAX as usize, "PLY int indices hold at most 2^31 - 1 vertices");
    let mut out = Vec::with_capacity(256 + comment.len() + vertices.len() * 24 + triangles.len() * 13);
    header(&mut out, vertices.len(), Some(triangles.len()), comment);
    push_vertices(&mut out, vertices);
    for t in triangles {
        out.push(3);
        for &i in t {
            out.extend_from_slice(&i.to_le_bytes());
        }
    }
    out
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // tests may unwrap what they built
mod tests {
    use super::*;
    use crate::read::ply::{read, read_comments};

    fn awkward() -> Vec<DVec3> {
        vec![
            DVec3::new(477971.123456789, 6771696.000000001, 226.5),
            DVec3::new(-0.0, f64::MIN_POSITIVE, 1e-300),
            DVec3::new(f64::MAX, -f64::MAX, 0.1 + 0.2),
            DVec3::new(1.0 / 3.0, std::f64::consts::PI, -7.25),
        ]
    }

    fn bits(v: &[DVec3]) -> Vec<[u64; 3]> {
        v.iter().map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]).collect()
    }

    #[test]
    fn points_round_trip_bit_for_bit() {
        let v = awkward();
        let bytes = write_points(&v, "quarry origin 477971 6771696 226");
        let s = read("t.points", &bytes).unwrap();
        assert_eq!(bits(&s.vertices), bits(&v));
        assert!(s.triangles.is_empty());
        assert_eq!(s.counts.points, 4);
        assert!(s.warnings.is_empty());
        assert_eq!(read_comments(&bytes), vec!["quarry origin 477971 6771696 226".to_string()]);
    }

    #[test]
    fn mesh_round_trip_bit_for_bit() {
        let v = awkward();
        let t = vec![[0, 1, 2], [0, 2, 3], [3, 2, 1]];
        let bytes = write_mesh(&v, &t, "line one\nline two");
        let s = read("t.tss", &bytes).unwrap();
        assert_eq!(bits(&s.vertices), bits(&v));
        assert_eq!(s.triangles, t);
        assert_eq!(s.counts.faces, 3);
        assert_eq!(read_comments(&bytes), vec!["line one".to_string(), "line two".to_string()]);
    }

    #[test]
    fn empty_and_no_comment() {
        let bytes = write_mesh(&[], &[], "");
        let s = read("t.tss", &bytes).unwrap();
        assert!(s.vertices.is_empty() && s.triangles.is_empty());
        assert!(read_comments(&bytes).is_empty());
        assert!(bytes.starts_with(b"ply\nformat binary_little_endian 1.0\nelement vertex 0\n"));
    }
}
