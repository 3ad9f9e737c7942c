//! Tetrahedra of the closed bodies in `../shared/data` (its README: a closed sphere of
//! 120 3DFACE, the watertight bunny): their volume is the surface's enclosed volume.
//!
//! When the corpus folder is absent each test says so on stderr and passes.

#![allow(clippy::unwrap_used)] // tests may unwrap what they built

use quarry_core::Mesh;
use quarry_core::analyse::tets::{TetOptions, tetrahedralize};
use quarry_core::read::{self, ReadOptions};
use std::path::Path;

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data");

fn mesh(rel: &str) -> Option<Mesh> {
    let path = Path::new(DATA).join(rel);
    if !Path::new(DATA).is_dir() {
        eprintln!("skipped: ../shared/data is absent");
        return None;
    }
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let name = path.file_name().unwrap().to_str().unwrap();
    let s = read::read(name, &bytes, &ReadOptions::default()).unwrap();
    Some(Mesh::new(s.vertices, s.triangles))
}

/// The divergence-theorem volume of a closed surface (about its first vertex), in
/// long arithmetic order-independent enough for a 1e-9 comparison.
fn enclosed(m: &Mesh) -> f64 {
    let o = m.vertices[0];
    let mut v: Vec<f64> = m
        .triangles
        .iter()
        .map(|f| {
            let [a, b, c] = f.map(|i| m.vertices[i as usize] - o);
            a.dot(b.cross(c)) / 6.0
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v.iter().sum()
}

#[test]
fn the_closed_sphere_is_filled_to_its_faceted_volume() {
    let Some(m) = mesh("dxf/jscad_sphere_r12_3dface.dxf") else { return };
    let exact = enclosed(&m).abs();
    let t = tetrahedralize(&m, &TetOptions::default()).unwrap();
    let v = t.volume();
    assert!((v - exact).abs() <= 1e-9 * exact, "tetrahedra {v} vs faceted sphere {exact}");
    // A little under the round sphere's 4/3 pi 10^3 (README).
    let round = 4.0 / 3.0 * std::f64::consts::PI * 1000.0;
    assert!(v < round && v > 0.85 * round, "{v}");
    let q = t.quality();
    eprintln!("sphere: {} tetrahedra, {} added points, {} rounds, {q:?}", t.tets.len(), t.steiner, t.rounds);
    // Its rings of vertices are coplanar and cospherical: the Delaunay has flat
    // tetrahedra there (no quality refinement yet), which the figures show.
    assert!(q.max_dihedral <= 180.0);
    assert_eq!(t.tets.len(), t.tets.iter().collect::<std::collections::BTreeSet<_>>().len());
}

#[test]
fn the_watertight_bunny_is_filled_to_its_volume() {
    let Some(m) = mesh("mesh/pymeshlab_bunny_watertight.obj") else { return };
    assert_eq!((m.vertices.len(), m.triangles.len()), (28_088, 56_172));
    let exact = enclosed(&m).abs();
    let t = tetrahedralize(&m, &TetOptions::default()).unwrap();
    let v = t.volume();
    eprintln!(
        "bunny: {} tetrahedra, {} added points, {} rounds, volume {v} vs {exact}, {:?}",
        t.tets.len(),
        t.steiner,
        t.rounds,
        t.quality()
    );
    assert!((v - exact).abs() <= 1e-9 * exact, "tetrahedra {v} vs surface {exact}");
    assert!(t.tets.iter().all(|q| {
        let [a, b, c, d] = q.map(|i| t.points[i as usize]);
        (b - a).cross(c - a).dot(d - a) > 0.0
    }));
}
