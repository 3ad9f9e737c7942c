//! Tetrahedra of the closed bodies in `../shared/data` (its README: a closed sphere of
//! 120 3DFACE, the watertight bunny): their volume is the surface's enclosed volume,
//! the surface is made of tetrahedron faces, and the refinement meets TetGen's default
//! `-q` ratio.
//!
//! When the corpus folder is absent each test says so on stderr and passes.

#![allow(clippy::unwrap_used)] // tests may unwrap what they built

use quarry_core::Mesh;
use quarry_core::analyse::tets::{TetMesh, TetOptions, tetrahedralize};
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

fn sorted(f: [u32; 3]) -> [u32; 3] {
    let mut f = f;
    f.sort_unstable();
    f
}

/// Every surface triangle is a face of a tetrahedron, and the faces of one
/// tetrahedron only are exactly the surface.
fn assert_conforming(t: &TetMesh) {
    let mut faces: Vec<[u32; 3]> = t
        .tets
        .iter()
        .flat_map(|q| (0..4).map(move |f| sorted([q[(f + 1) % 4], q[(f + 2) % 4], q[(f + 3) % 4]])))
        .collect();
    faces.sort_unstable();
    let mut once = Vec::new();
    for (i, f) in faces.iter().enumerate() {
        let before = i > 0 && faces[i - 1] == *f;
        let after = faces.get(i + 1) == Some(f);
        if !before && !after {
            once.push(*f);
        }
    }
    let mut surface: Vec<[u32; 3]> = t.surface.iter().map(|&f| sorted(f)).collect();
    surface.sort_unstable();
    assert_eq!(once.len(), surface.len());
    assert!(once == surface, "the tetrahedra's boundary is not the surface");
}

/// `slivers`: the most tetrahedra with a dihedral angle under 5 degrees, as measured
/// (radius-edge refinement does not remove slivers: four nearly cocircular points
/// make a flat tetrahedron of small ratio; a regression guard, not a goal).
fn check(name: &str, m: &Mesh, t: &TetMesh, slivers: usize) {
    let exact = enclosed(m).abs();
    let v = t.volume();
    let q = t.quality();
    eprintln!(
        "{name}: {} tetrahedra on {} points ({} on the surface, {} inside, {} rejected), volume {v} vs {exact}, {q:?}",
        t.tets.len(),
        t.points.len(),
        t.steiner,
        t.inside,
        t.rejected
    );
    assert!((v - exact).abs() <= 1e-9 * exact, "{name}: tetrahedra {v} vs surface {exact}");
    assert!(t.tets.iter().all(|q| {
        let [a, b, c, d] = q.map(|i| t.points[i as usize]);
        (b - a).cross(c - a).dot(d - a) > 0.0
    }));
    assert_conforming(t);
    assert!(!t.bound_reached, "{name}: the refinement reached its bound");
    eprintln!("{name}: {} over the ratio 2, refinement abandoned: {}", t.over_ratio(2.0), t.abandoned);
    assert_eq!(t.over_ratio(2.0), 0, "{name}: {q:?}");
    assert!(q.max_radius_edge <= 2.0, "{name}: {q:?}");
    assert!(q.under_5_degrees <= slivers, "{name}: {q:?}");
}

#[test]
fn the_closed_sphere_is_filled_to_its_faceted_volume() {
    let Some(m) = mesh("dxf/jscad_sphere_r12_3dface.dxf") else { return };
    let t = tetrahedralize(&m, &TetOptions::default()).unwrap();
    check("sphere", &m, &t, 20);
    // A little under the round sphere's 4/3 pi 10^3 (README).
    let round = 4.0 / 3.0 * std::f64::consts::PI * 1000.0;
    assert!(t.volume() < round && t.volume() > 0.85 * round, "{}", t.volume());
    // Unrefined, its cospherical rings give flat tetrahedra: the refinement removes them.
    let coarse = tetrahedralize(&m, &TetOptions::conforming()).unwrap();
    assert!(coarse.quality().max_radius_edge > 2.0, "{:?}", coarse.quality());
    assert!((coarse.volume() - t.volume()).abs() <= 1e-9 * t.volume());
}

/// The bunny (28k vertices: the 3D Delaunay runs in parallel rounds on 2 threads):
/// the same tetrahedra on 1 thread as on 2.
#[test]
fn the_watertight_bunny_is_filled_to_its_volume_on_any_thread_count() {
    let Some(m) = mesh("mesh/pymeshlab_bunny_watertight.obj") else { return };
    assert_eq!((m.vertices.len(), m.triangles.len()), (28_088, 56_172));
    let mut opts = TetOptions::default();
    opts.delaunay.threads = 2;
    let t = tetrahedralize(&m, &opts).unwrap();
    check("bunny", &m, &t, 577);
    opts.delaunay.threads = 1;
    assert!(tetrahedralize(&m, &opts).unwrap() == t, "1 thread and 2 differ");
}
