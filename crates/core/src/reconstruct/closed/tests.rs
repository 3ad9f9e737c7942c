#![allow(clippy::unwrap_used)]

use super::*;
use crate::demo::{TunnelOptions, tunnel_points};
use crate::mesh::Adjacency;

/// Closed, consistently oriented 2-manifold: every edge in exactly two triangles,
/// run once each way; every vertex's umbrella one fan.
pub(super) fn assert_closed_manifold(mesh: &Mesh) {
    let mut half: Vec<(u32, u32)> = Vec::new();
    for t in &mesh.triangles {
        for k in 0..3 {
            half.push((t[k], t[(k + 1) % 3]));
        }
    }
    half.sort_unstable();
    assert!(half.windows(2).all(|w| w[0] != w[1]), "a directed edge repeats (non-manifold or flipped)");
    for &(a, b) in &half {
        assert!(half.binary_search(&(b, a)).is_ok(), "edge {a}-{b} has no twin: a hole");
    }
    let adj = Adjacency::new(mesh);
    assert_eq!((adj.border_edges, adj.non_manifold_edges), (0, 0));
    // Umbrellas: the triangles around each vertex form one cycle.
    let mut around: Vec<Vec<(u32, u32)>> = vec![Vec::new(); mesh.vertices.len()];
    for t in &mesh.triangles {
        for k in 0..3 {
            around[t[k] as usize].push((t[(k + 1) % 3], t[(k + 2) % 3]));
        }
    }
    for (v, edges) in around.iter().enumerate() {
        if edges.is_empty() {
            continue;
        }
        let (first, mut at) = edges[0];
        let mut steps = 1;
        while at != first && steps <= edges.len() {
            at = edges.iter().find(|e| e.0 == at).unwrap().1;
            steps += 1;
        }
        assert_eq!(steps, edges.len(), "vertex {v} has a pinched umbrella");
    }
}

fn sphere(n: usize, r: f64) -> Vec<DVec3> {
    (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let (s, a) = ((1.0 - z * z).sqrt(), i as f64 * 2.399_963_229_728_653);
            DVec3::new(s * a.cos(), s * a.sin(), z) * r
        })
        .collect()
}

#[test]
fn a_sphere_comes_back_closed() {
    let (mesh, report, warnings) = closed(&sphere(3000, 5.0), &ClosedOptions::default()).unwrap();
    assert_closed_manifold(&mesh);
    assert_eq!((report.surfaces, report.genus), (1, 0));
    assert_eq!(report.unused_samples(), 0, "{warnings:?}");
    let exact = 4.0 / 3.0 * std::f64::consts::PI * 125.0;
    assert!((mesh.signed_volume() / exact - 1.0).abs() < 0.005, "{}", mesh.signed_volume());
}

#[test]
fn the_tunnel_network_comes_back_with_its_volume() {
    let t = tunnel_points(&TunnelOptions { spacing: 0.8, ..TunnelOptions::default() });
    let local: Vec<DVec3> = t.points.iter().map(|p| *p - t.origin).collect();
    let (mesh, report, warnings) = closed(&local, &ClosedOptions::default()).unwrap();
    eprintln!("{} points: {report:?}\n{warnings:?}", local.len());
    assert_closed_manifold(&mesh);
    let v = mesh.signed_volume();
    assert!((v / t.volume - 1.0).abs() < 0.01, "volume {v} vs {}", t.volume);
    assert_eq!(report.surfaces, 1);
    // Two loops through the ramps.
    assert_eq!(report.genus, 2);
}

#[test]
fn a_filled_cubic_grid_gives_its_hull() {
    // Every cell's corners cospherical, every face of the hull coplanar; the inner
    // points cannot be on a closed surface and are reported.
    let mut pts = Vec::new();
    for k in 0..7 {
        for j in 0..7 {
            for i in 0..7 {
                pts.push(DVec3::new(i as f64, j as f64, k as f64));
            }
        }
    }
    let (mesh, report, warnings) = closed(&pts, &ClosedOptions::default()).unwrap();
    assert_closed_manifold(&mesh);
    assert_eq!((report.surfaces, report.genus), (1, 0));
    assert!((mesh.signed_volume() - 216.0).abs() < 1e-9, "{}", mesh.signed_volume());
    assert_eq!(report.unused_samples(), 5 * 5 * 5);
    assert!(warnings.iter().any(|w| w.message.contains("125 samples")), "{warnings:?}");
    // The inner points' box is the inner grid.
    let b = report.unused[0].bounds;
    assert_eq!((b.min, b.max), (DVec3::splat(1.0), DVec3::splat(5.0)));
}

#[test]
fn points_exactly_on_a_sphere() {
    // The 24 permutations of (0, +-3, +-4) and 8 of (+-... ) all at distance 5: every
    // tetrahedron has the same circumsphere.
    let mut pts = Vec::new();
    for perm in [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]] {
        for sa in [-1.0, 1.0] {
            for sb in [-1.0, 1.0] {
                let v = [0.0, 3.0 * sa, 4.0 * sb];
                pts.push(DVec3::new(v[perm[0]], v[perm[1]], v[perm[2]]));
            }
        }
    }
    let (mesh, report, _) = closed(&pts, &ClosedOptions::default()).unwrap();
    assert_closed_manifold(&mesh);
    assert_eq!((report.surfaces, report.genus, report.unused_samples()), (1, 0, 0));
    assert!(mesh.signed_volume() > 0.0);
}

#[test]
fn flat_thin_and_repeated_inputs() {
    let sheet: Vec<DVec3> =
        (0..400).map(|i| DVec3::new((i % 20) as f64, (i / 20) as f64 * 0.5, 3.0)).collect();
    let e = closed(&sheet, &ClosedOptions::default()).unwrap_err();
    assert!(matches!(e, ReconstructError::Flat { points: 400, .. }), "{e:?}");
    assert!(e.to_string().contains("`method` setting to terrain"), "{e}");
    let line: Vec<DVec3> = (0..30).map(|i| DVec3::new(1.0, 2.0, 3.0) * i as f64).collect();
    assert_eq!(closed(&line, &ClosedOptions::default()).unwrap_err(), ReconstructError::Collinear(30));
    let few = vec![DVec3::ZERO, DVec3::ZERO, DVec3::X];
    assert_eq!(closed(&few, &ClosedOptions::default()).unwrap_err(), ReconstructError::TooFewPoints(2));
    // Repeats are left out (and not reported as off the surface).
    let mut s = sphere(500, 2.0);
    s.extend_from_within(..50);
    let (mesh, report, _) = closed(&s, &ClosedOptions::default()).unwrap();
    assert_closed_manifold(&mesh);
    assert_eq!((report.points, report.unused_samples()), (500, 0));
    // A noisy sheet (not exactly flat) still closes, as a thin slab.
    let mut state = 5u64;
    let noisy: Vec<DVec3> =
        sheet.iter().map(|p| *p + DVec3::Z * (crate::demo::next(&mut state) - 0.5) * 0.01).collect();
    let (mesh, _, _) = closed(&noisy, &ClosedOptions::default()).unwrap();
    assert_closed_manifold(&mesh);
}

#[test]
fn the_watertight_bunny_from_its_vertices() {
    let path =
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data/mesh/pymeshlab_bunny_watertight.obj");
    let Ok(bytes) = std::fs::read(path) else {
        eprintln!("SKIP: {path} is absent (the shared corpus)");
        return;
    };
    let s = crate::read::read(path, &bytes, &crate::read::ReadOptions::default()).unwrap();
    let reference = Mesh::new(s.vertices.clone(), s.triangles.clone()).signed_volume();
    let (mesh, report, _) = closed(&s.vertices, &ClosedOptions::default()).unwrap();
    assert_closed_manifold(&mesh);
    assert_eq!((report.surfaces, report.genus), (1, 0));
    let v = mesh.signed_volume();
    assert!((v / reference - 1.0).abs() < 0.01, "{v} vs {reference}");
}

#[test]
fn a_thinly_sampled_cap_is_bridged_and_reported_where_it_is() {
    // A sphere with its cap above z = 0.8 r left unsampled: the surface still closes,
    // spanning the gap with large triangles, and the warning gives their count and box.
    let r = 5.0;
    let pts: Vec<DVec3> = sphere(3000, r).into_iter().filter(|p| p.z < 0.8 * r).collect();
    let (mesh, report, warnings) = closed(&pts, &ClosedOptions::default()).unwrap();
    assert_closed_manifold(&mesh);
    assert_eq!((report.surfaces, report.genus), (1, 0));
    assert!(report.bridging_triangles() > 0, "{report:?}");
    let b = report.bridged[0].bounds;
    assert!(b.min.z > 0.6 * r && b.max.z <= 0.8 * r, "bridged place {b:?}");
    let w = warnings.iter().find(|w| w.message.contains("thinly sampled gaps")).unwrap();
    assert!(w.message.contains(&format!("{} large triangles", report.bridging_triangles())), "{w}");
}
