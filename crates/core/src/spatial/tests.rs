//! The indexes against brute force on seeded random data.

use super::*;
use crate::geom::{Aabb, DVec3};
use crate::mesh::Mesh;
use std::ops::ControlFlow;

/// splitmix64 in [0, 1).
fn rng(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

fn point(s: &mut u64, scale: f64) -> DVec3 {
    DVec3::new(rng(s), rng(s), rng(s)) * scale
}

fn random_boxes(n: usize, seed: u64) -> Vec<Aabb> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            let c = point(&mut s, 100.0);
            let h = point(&mut s, 3.0);
            Aabb { min: c - h, max: c + h }
        })
        .collect()
}

#[test]
fn box_queries_match_brute_force() {
    for n in [0, 1, 3, 4, 5, 17, 1000, 9000] {
        let boxes = random_boxes(n, n as u64 + 7);
        let bvh = Bvh::new(&boxes);
        assert_eq!(bvh.len(), n);
        let mut s = 99;
        for _ in 0..50 {
            let c = point(&mut s, 100.0);
            let q = Aabb { min: c, max: c + point(&mut s, 10.0) };
            let mut got = Vec::new();
            let _ = bvh.query_box(&q, |i| {
                got.push(i);
                ControlFlow::Continue(())
            });
            got.sort_unstable();
            let want: Vec<u32> = (0..n as u32).filter(|&i| boxes[i as usize].overlaps(&q)).collect();
            assert_eq!(got, want, "n = {n}");
        }
    }
}

#[test]
fn queries_stop_when_told() {
    let boxes = random_boxes(500, 3);
    let bvh = Bvh::new(&boxes);
    let mut seen = 0;
    let flow = bvh.query_box(&bvh.bounds(), |_| {
        seen += 1;
        if seen == 10 { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
    });
    assert_eq!((seen, flow), (10, ControlFlow::Break(())));
}

#[test]
fn the_tree_does_not_depend_on_threads() {
    let boxes = random_boxes(40_000, 11);
    let a = Bvh::new(&boxes);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let b = pool.install(|| Bvh::new(&boxes));
    assert_eq!(a, b);
}

/// A bumpy sheet of 2 * n * n triangles over [0, n]^2.
fn sheet(n: usize) -> Mesh {
    let mut s = 5;
    let mut v = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            v.push(DVec3::new(i as f64, j as f64, rng(&mut s) * 0.5));
        }
    }
    let mut t = Vec::new();
    let w = (n + 1) as u32;
    for j in 0..n as u32 {
        for i in 0..n as u32 {
            let k = j * w + i;
            t.push([k, k + 1, k + w + 1]);
            t.push([k, k + w + 1, k + w]);
        }
    }
    Mesh::new(v, t)
}

#[test]
fn rays_find_the_first_triangle() {
    let m = sheet(30);
    let tree = TriangleBvh::new(&m);
    let mut s = 21;
    for _ in 0..200 {
        let o = DVec3::new(rng(&mut s) * 30.0, rng(&mut s) * 30.0, 5.0);
        let d = (DVec3::new(rng(&mut s) - 0.5, rng(&mut s) - 0.5, -1.0)).normalize();
        let got = tree.ray(o, d, f64::INFINITY, |_| false);
        let want = (0..m.triangles.len())
            .filter_map(|t| ray_triangle(o, d, m.corners(t)).map(|x| (x, t as u32)))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        match (got, want) {
            (Some(g), Some((t, _))) => assert!((g.t - t).abs() < 1e-9, "{} vs {t}", g.t),
            (None, None) => {}
            other => panic!("{other:?}"),
        }
    }
    // A skipped triangle is looked through.
    let o = DVec3::new(10.3, 10.6, 5.0);
    let first = tree.ray(o, -DVec3::Z, 100.0, |_| false).unwrap();
    assert!(tree.ray(o, -DVec3::Z, 100.0, |t| t == first.triangle).is_none_or(|h| h.t >= first.t));
    // Too short a ray meets nothing.
    assert!(tree.ray(o, -DVec3::Z, 4.0, |_| false).is_none());
}

#[test]
fn closest_points_match_brute_force() {
    let m = sheet(20);
    let tree = TriangleBvh::new(&m);
    let mut s = 8;
    for _ in 0..200 {
        let p = point(&mut s, 24.0) - DVec3::splat(2.0);
        let got = tree.closest(p, f64::INFINITY, |_| false).unwrap();
        let want = (0..m.triangles.len())
            .map(|t| {
                let [a, b, c] = m.corners(t);
                crate::geom::distance::closest_point_on_triangle(p, a, b, c).distance(p)
            })
            .fold(f64::INFINITY, f64::min);
        assert!((got.distance - want).abs() < 1e-12, "{} vs {want}", got.distance);
        assert!((got.point.distance(p) - got.distance).abs() < 1e-12);
    }
    assert!(tree.closest(DVec3::new(10.0, 10.0, 50.0), 5.0, |_| false).is_none());
}

#[test]
fn within_agrees_with_the_closest_distance() {
    // `within(p, d)` is `closest(p).distance < d`, also with `d` at that distance
    // exactly and just above it (the search's boxes are widened, the triangles not).
    let m = sheet(20);
    let tree = TriangleBvh::new(&m);
    let mut s = 31;
    let (mut near, mut far) = (0, 0);
    for _ in 0..300 {
        let p = point(&mut s, 24.0) - DVec3::splat(2.0);
        let d = tree.closest(p, f64::INFINITY, |_| false).unwrap().distance;
        for r in [d * 0.5, d, d * (1.0 + 1e-12), d * 2.0, rng(&mut s) * 10.0] {
            let want = d < r;
            assert_eq!(tree.within(p, r), want, "{p} within {r} (closest {d})");
            if want { near += 1 } else { far += 1 }
        }
    }
    assert!(near > 300 && far > 300, "{near} near, {far} far");
}

#[test]
fn kd_nearest_and_radius_match_brute_force() {
    let mut s = 17;
    let pts: Vec<DVec3> = (0..5000).map(|_| point(&mut s, 50.0)).collect();
    let tree = KdTree::new(&pts);
    assert_eq!(tree.len(), 5000);
    for _ in 0..300 {
        let q = point(&mut s, 60.0) - DVec3::splat(5.0);
        let (i, d) = tree.nearest(q, |_| true).unwrap();
        let (wi, wd) = pts
            .iter()
            .enumerate()
            .map(|(i, p)| (i as u32, p.distance_squared(q)))
            .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
            .unwrap();
        assert_eq!(i, wi);
        assert!((d - wd.sqrt()).abs() < 1e-12);
        // Filtered: only even numbers.
        let (i, _) = tree.nearest(q, |i| i % 2 == 0).unwrap();
        let wi = (0..pts.len() as u32)
            .filter(|i| i % 2 == 0)
            .min_by(|&a, &b| {
                pts[a as usize].distance_squared(q).total_cmp(&pts[b as usize].distance_squared(q))
            })
            .unwrap();
        assert_eq!(i, wi);
        let mut got = Vec::new();
        tree.within(q, 4.0, |i, _| got.push(i));
        got.sort_unstable();
        let want: Vec<u32> = (0..pts.len() as u32).filter(|&i| pts[i as usize].distance(q) <= 4.0).collect();
        assert_eq!(got, want);
    }
    assert_eq!(KdTree::new(&[]).nearest(DVec3::ZERO, |_| true), None);
}
