//! Tetrahedral meshes ([`crate::analyse::tets::TetMesh`]) in formats other tools open:
//! TetGen's `.node` + `.ele` pair and legacy VTK (an unstructured grid of tetrahedra).
//!
//! Both write every vertex (unused repeats included, so indices stay the input's)
//! with Rust's shortest round-trip decimal form, the same bytes on every target, and
//! tetrahedra in the mesh's order, positively oriented as TetGen and VTK expect:
//! `(b - a) x (c - a) . (d - a) > 0`. Indices start at 0 (TetGen reads the base from
//! the first node).

use crate::geom::DVec3;
use std::fmt::Write;

/// TetGen `.node` (points) and `.ele` (tetrahedra) files.
pub fn tetgen(points: &[DVec3], tets: &[[u32; 4]]) -> (Vec<u8>, Vec<u8>) {
    let mut node = String::with_capacity(points.len() * 48 + 64);
    let _ = writeln!(node, "# Quarry: {} points", points.len());
    let _ = writeln!(node, "{} 3 0 0", points.len());
    for (i, p) in points.iter().enumerate() {
        let _ = writeln!(node, "{i} {} {} {}", p.x, p.y, p.z);
    }
    let mut ele = String::with_capacity(tets.len() * 32 + 64);
    let _ = writeln!(ele, "# Quarry: {} tetrahedra", tets.len());
    let _ = writeln!(ele, "{} 4 0", tets.len());
    for (i, t) in tets.iter().enumerate() {
        let _ = writeln!(ele, "{i} {} {} {} {}", t[0], t[1], t[2], t[3]);
    }
    (node.into_bytes(), ele.into_bytes())
}

/// A legacy VTK file (ASCII, `UNSTRUCTURED_GRID`, cell type 10: tetrahedron).
pub fn vtk(points: &[DVec3], tets: &[[u32; 4]], title: &str) -> Vec<u8> {
    let mut s = String::with_capacity(points.len() * 48 + tets.len() * 24 + 128);
    let title: String = title.chars().filter(|c| *c != '\n' && *c != '\r').take(255).collect();
    let _ = writeln!(s, "# vtk DataFile Version 3.0\n{title}\nASCII\nDATASET UNSTRUCTURED_GRID");
    let _ = writeln!(s, "POINTS {} double", points.len());
    for p in points {
        let _ = writeln!(s, "{} {} {}", p.x, p.y, p.z);
    }
    let _ = writeln!(s, "CELLS {} {}", tets.len(), tets.len() * 5);
    for t in tets {
        let _ = writeln!(s, "4 {} {} {} {}", t[0], t[1], t[2], t[3]);
    }
    let _ = writeln!(s, "CELL_TYPES {}", tets.len());
    for _ in tets {
        s.push_str("10\n");
    }
    s.into_bytes()
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    fn unit() -> (Vec<DVec3>, Vec<[u32; 4]>) {
        (vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(0.1, 0.25, 1.0 / 3.0)], vec![[0, 1, 2, 3]])
    }

    #[test]
    fn tetgen_files_round_trip_exactly() {
        let (p, t) = unit();
        let (node, ele) = tetgen(&p, &t);
        let node = String::from_utf8(node).unwrap();
        let ele = String::from_utf8(ele).unwrap();
        assert_eq!(ele, "# Quarry: 1 tetrahedra\n1 4 0\n0 0 1 2 3\n");
        let back: Vec<DVec3> = node
            .lines()
            .skip(2)
            .map(|l| {
                let v: Vec<f64> = l.split(' ').skip(1).map(|x| x.parse().unwrap()).collect();
                DVec3::new(v[0], v[1], v[2])
            })
            .collect();
        assert_eq!(back, p, "{node}");
        assert!(node.starts_with("# Quarry: 4 points\n4 3 0 0\n0 0 0 0\n1 1 0 0\n"));
    }

    #[test]
    fn vtk_has_its_sections_and_counts() {
        let (p, t) = unit();
        let s = String::from_utf8(vtk(&p, &t, "bunny\nsolid")).unwrap();
        let lines: Vec<&str> = s.lines().collect();
        assert_eq!(
            &lines[..5],
            [
                "# vtk DataFile Version 3.0",
                "bunnysolid",
                "ASCII",
                "DATASET UNSTRUCTURED_GRID",
                "POINTS 4 double"
            ]
        );
        assert!(s.contains("\nCELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\n"), "{s}");
        assert!(s.contains("\n0.1 0.25 0.3333333333333333\n"));
    }
}
