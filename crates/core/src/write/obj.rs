//! A small Wavefront OBJ writer, for handing a surface to tools that read OBJ only
//! (the peer comparison runs ELF32bit's `obj2map.py` on it; the page's mesh download).

use crate::geom::DVec3;
use std::fmt::Write as _;

/// OBJ text of a triangle mesh: a comment per line of `comment`, `v x y z` with every
/// coordinate in shortest round-trip form (lossless), `f a b c` 1-based.
pub fn write_mesh(vertices: &[DVec3], triangles: &[[u32; 3]], comment: &str) -> Vec<u8> {
    let mut s = String::with_capacity(vertices.len() * 48 + triangles.len() * 24 + 64);
    for line in comment.lines() {
        let _ = writeln!(s, "# {line}");
    }
    for v in vertices {
        let _ = writeln!(s, "v {} {} {}", v.x, v.y, v.z);
    }
    for t in triangles {
        let _ = writeln!(s, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    s.into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_one_based_faces_and_exact_coordinates() {
        let v = [DVec3::new(477_971.068_435_67, 0.1, -2.0), DVec3::X, DVec3::Y];
        let text = String::from_utf8(write_mesh(&v, &[[0, 1, 2]], "quarry origin 1 2 3")).unwrap_or_default();
        // It reads back: the same vertices and face.
        let back = crate::read::obj::read("t.obj", text.as_bytes()).map(|s| (s.vertices, s.triangles));
        assert_eq!(back.ok(), Some((v.to_vec(), vec![[0, 1, 2]])));
        assert_eq!(text, "# quarry origin 1 2 3\nv 477971.06843567 0.1 -2\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    }
}
