//! Repair and measures on the closed bodies of `../shared/data` (its README: a closed
//! sphere of 120 3DFACE, the watertight bunny): volumes against references computed
//! here another way, holes punched and filled again, repair run twice.
//!
//! When the corpus folder is absent each test says so on stderr and passes.

#![allow(clippy::unwrap_used)] // tests may unwrap what they built

use quarry_core::analyse::measure;
use quarry_core::mesh::{self, Adjacency, Fill, HoleOptions, RepairOptions};
use quarry_core::read::{self, ReadOptions};
use quarry_core::{DVec3, Mesh};

mod common;

fn mesh(rel: &str) -> Option<Mesh> {
    let bytes = common::data(rel)?;
    let name = rel.rsplit('/').next().unwrap();
    let s = read::read(name, &bytes, &ReadOptions::default()).unwrap();
    Some(Mesh::new(s.vertices, s.triangles))
}

/// The enclosed volume another way: a third of the sum of area x (normal . centroid)
/// over the faces, about the mean vertex, summed smallest first.
fn reference_volume(m: &Mesh) -> f64 {
    let o = m.vertices.iter().copied().sum::<DVec3>() / m.vertices.len() as f64;
    let mut terms: Vec<f64> = m
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| m.vertices[i as usize] - o);
            let n2 = (b - a).cross(c - a); // twice the area times the unit normal
            n2.dot((a + b + c) / 3.0) / 6.0
        })
        .collect();
    terms.sort_by(|x, y| x.abs().total_cmp(&y.abs()));
    terms.iter().sum()
}

#[test]
fn the_sphere_and_the_bunny_measure_their_exact_volumes() {
    let Some(sphere) = mesh("dxf/jscad_sphere_r12_3dface.dxf") else { return };
    let s = measure(&sphere);
    let exact = reference_volume(&sphere);
    let v = s.volume.unwrap();
    assert!(s.closed && !s.inward);
    assert!((v - exact).abs() <= 1e-9 * exact, "sphere {v} vs {exact}");
    // The faceted sphere of radius 10 (README: a little under 4/3 pi 10^3).
    assert!((v - 3732.050782306133).abs() < 1e-9 * v, "{v}");
    assert_eq!((s.points, s.faces), (62, 120));
    for d in s.dimensions {
        assert!((19.0..=20.0 + 1e-9).contains(&d), "{:?}", s.dimensions);
    }
    let Some(bunny) = mesh("mesh/pymeshlab_bunny_watertight.obj") else { return };
    let b = measure(&bunny);
    let exact = reference_volume(&bunny).abs();
    let v = b.volume.unwrap();
    eprintln!("bunny: volume {v}, reference {exact}, area {}, dimensions {:?}", b.area, b.dimensions);
    assert!(b.closed && (v - exact).abs() <= 1e-9 * exact, "bunny {v} vs {exact}");
    assert_eq!((b.points, b.faces, b.border_edges), (28_088, 56_172, 0));
}

/// Take out the triangles with a corner within `r` of `p`.
fn punch(m: &mut Mesh, p: DVec3, r: f64) -> usize {
    let before = m.triangles.len();
    let v = &m.vertices;
    m.triangles.retain(|t| t.iter().all(|&i| v[i as usize].distance(p) > r));
    before - m.triangles.len()
}

#[test]
fn holes_punched_in_the_bunny_are_filled_to_its_volume_and_repair_is_idempotent() {
    let Some(bunny) = mesh("mesh/pymeshlab_bunny_watertight.obj") else { return };
    let whole = measure(&bunny);
    let diagonal = DVec3::from_array(whole.dimensions).length();
    let mut holed = bunny.clone();
    let mut removed = 0;
    for k in [1000usize, 9000, 17000, 25000] {
        removed += punch(&mut holed, bunny.vertices[k], 0.02 * diagonal);
    }
    let open = measure(&holed);
    assert!(!open.closed && open.volume.is_none());
    let opts = RepairOptions {
        holes: HoleOptions { fill: Fill::Every, ..HoleOptions::default() },
        ..RepairOptions::default()
    };
    let (filled, report, warnings) = mesh::repair(holed, &opts);
    let after = measure(&filled);
    let (v0, v1) = (whole.volume.unwrap(), after.volume.unwrap_or(f64::NAN));
    eprintln!(
        "bunny: {removed} triangles punched out; {report:?}; volume {v1} vs {v0} ({:+.4} %), area {} vs {} ({:+.4} %)",
        100.0 * (v1 - v0) / v0,
        after.area,
        whole.area,
        100.0 * (after.area - whole.area) / whole.area
    );
    assert!(after.closed, "{report:?} {warnings:?}");
    assert_eq!((report.holes.holes, report.holes.filled), (4, 4), "{report:?}");
    assert!(!after.inward);
    assert!((v1 - v0).abs() < 2e-3 * v0, "volume {v1} vs {v0}");
    assert!((after.area - whole.area).abs() < 5e-3 * whole.area);
    // Again: nothing to change.
    let (again, second, w) = mesh::repair(filled.clone(), &opts);
    assert!(!second.changed(), "{second:?}");
    assert!(w.is_empty(), "{w:?}");
    assert!(again == filled);
    let adj = Adjacency::new(&again);
    assert_eq!((adj.border_edges, adj.non_manifold_edges), (0, 0));
}
