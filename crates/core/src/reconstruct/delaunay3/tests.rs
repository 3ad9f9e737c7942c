#![allow(clippy::unwrap_used)]

use super::*;

fn rng(state: &mut u64) -> f64 {
    (sort::splitmix(state) >> 11) as f64 / (1u64 << 53) as f64
}

fn random(n: usize, seed: u64) -> Vec<DVec3> {
    let mut s = seed;
    (0..n).map(|_| DVec3::new(rng(&mut s), rng(&mut s), rng(&mut s))).collect()
}

fn serial() -> Delaunay3Options {
    Delaunay3Options { threads: 1, ..Delaunay3Options::default() }
}

/// The tetrahedra as a sorted set (their listing order depends on the seed).
fn tet_set(dt: &Tetrahedralization) -> Vec<[u32; 4]> {
    let mut v = dt.tets().to_vec();
    v.sort_unstable();
    v
}

fn volume(dt: &Tetrahedralization) -> f64 {
    let p = dt.points();
    dt.finite_tets()
        .map(|t| {
            let [a, b, c, d] = dt.tets()[t].map(|i| p[i as usize]);
            (b - a).cross(c - a).dot(d - a) / 6.0
        })
        .sum()
}

#[test]
fn random_points_are_delaunay_and_fill_the_hull() {
    let pts = random(2000, 7);
    let dt = delaunay3(&pts, &serial()).unwrap();
    let problems = dt.sanity_check();
    assert!(problems.is_empty(), "{problems:?}");
    // About 6.5 tetrahedra per point for uniform points.
    let per = dt.finite_count() as f64 / pts.len() as f64;
    assert!(per > 5.5 && per < 7.0, "{per}");
    // The hull's volume equals the tetrahedra's.
    let hull = dt.hull();
    let hv: f64 = hull
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| pts[i as usize]);
            a.dot(b.cross(c)) / 6.0
        })
        .sum();
    assert!((hv - volume(&dt)).abs() < 1e-9, "{hv} vs {}", volume(&dt));
}

#[test]
fn the_result_does_not_depend_on_the_insertion_order() {
    // A cubic grid: every cell's corners are cospherical and faces coplanar.
    let mut pts = Vec::new();
    for k in 0..6 {
        for j in 0..6 {
            for i in 0..6 {
                pts.push(DVec3::new(i as f64, j as f64, k as f64));
            }
        }
    }
    let a = delaunay3(&pts, &serial()).unwrap();
    assert!(a.sanity_check().is_empty(), "{:?}", a.sanity_check());
    for seed in [1, 2, 3] {
        let b = delaunay3(&pts, &Delaunay3Options { seed, ..serial() }).unwrap();
        assert_eq!(tet_set(&a), tet_set(&b), "seed {seed}");
    }
    assert!((volume(&a) - 125.0).abs() < 1e-9);
    // The hull: 6 faces of 25 squares, 2 triangles each.
    assert_eq!(a.hull().len(), 6 * 25 * 2);
}

#[test]
fn cospherical_points() {
    // Points on a sphere: all the same circumsphere, decided by the perturbation.
    let mut pts = Vec::new();
    let n = 400;
    for i in 0..n {
        let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
        let r = (1.0 - z * z).sqrt();
        let phi = i as f64 * 2.399_963_229_728_653;
        pts.push(DVec3::new(r * phi.cos(), r * phi.sin(), z) * 10.0);
    }
    // Exactly cospherical too: the 26 points of {-1, 0, 1}^3 minus the centre on a cube
    // and the 6 axis points and 8 corners scaled to one sphere are not exact; use the
    // 24 permutations of (0, +-3, +-4), all at distance 5.
    let mut exact = Vec::new();
    for perm in [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]] {
        for sa in [-1.0, 1.0] {
            for sb in [-1.0, 1.0] {
                let v = [0.0, 3.0 * sa, 4.0 * sb];
                exact.push(DVec3::new(v[perm[0]], v[perm[1]], v[perm[2]]));
            }
        }
    }
    exact.sort_by(|a, b| a.to_array().partial_cmp(&b.to_array()).unwrap());
    exact.dedup();
    for set in [pts, exact] {
        let dt = delaunay3(&set, &serial()).unwrap();
        assert!(dt.sanity_check().is_empty(), "{:?}", dt.sanity_check());
        let other = delaunay3(&set, &Delaunay3Options { seed: 99, ..serial() }).unwrap();
        assert_eq!(tet_set(&dt), tet_set(&other));
        // Every point is on the hull.
        let mut on_hull = vec![false; set.len()];
        for t in dt.hull() {
            for v in t {
                on_hull[v as usize] = true;
            }
        }
        assert!(on_hull.iter().all(|&b| b));
    }
}

#[test]
fn repeated_points_are_reported_not_inserted() {
    let mut pts = random(300, 3);
    pts.push(pts[10]);
    pts.push(pts[20]);
    pts.push(pts[10]);
    let dt = delaunay3(&pts, &serial()).unwrap();
    assert!(dt.sanity_check().is_empty(), "{:?}", dt.sanity_check());
    assert_eq!(
        dt.duplicates(),
        &[
            Duplicate { point: 300, vertex: 10 },
            Duplicate { point: 301, vertex: 20 },
            Duplicate { point: 302, vertex: 10 }
        ]
    );
}

#[test]
fn flat_and_thin_inputs_say_why() {
    let flat: Vec<DVec3> = (0..100).map(|i| DVec3::new((i % 10) as f64, (i / 10) as f64, 2.0)).collect();
    match delaunay3(&flat, &serial()) {
        Err(Delaunay3Error::Coplanar { points: 100, normal }) => {
            assert!((normal.z.abs() - 1.0).abs() < 1e-12)
        }
        other => panic!("{other:?}"),
    }
    let line: Vec<DVec3> = (0..50).map(|i| DVec3::new(i as f64, 2.0 * i as f64, 3.0 * i as f64)).collect();
    assert_eq!(delaunay3(&line, &serial()), Err(Delaunay3Error::Collinear { points: 50 }));
    let few = vec![DVec3::ZERO, DVec3::X, DVec3::X, DVec3::Y];
    assert_eq!(delaunay3(&few, &serial()), Err(Delaunay3Error::TooFewPoints { distinct: 3 }));
    let bad = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(0.0, f64::NAN, 1.0)];
    assert!(matches!(delaunay3(&bad, &serial()), Err(Delaunay3Error::NotFinite { index: 3, .. })));
    // A flat sheet with one point off it is a proper (very flat) tetrahedralization.
    let mut sheet = flat.clone();
    sheet.push(DVec3::new(4.5, 4.5, 2.001));
    let dt = delaunay3(&sheet, &serial()).unwrap();
    assert!(dt.sanity_check().is_empty(), "{:?}", dt.sanity_check());
}

#[test]
fn large_coordinates_and_clustered_points() {
    // UTM-sized coordinates on a grid with 1 mm steps: many filter failures.
    let base = DVec3::new(478_000.0, 6_771_700.0, 250.0);
    let mut pts = Vec::new();
    for k in 0..5 {
        for j in 0..8 {
            for i in 0..8 {
                pts.push(base + DVec3::new(i as f64, j as f64, k as f64) * 0.001);
            }
        }
    }
    let dt = delaunay3(&pts, &serial()).unwrap();
    assert!(dt.sanity_check().is_empty(), "{:?}", dt.sanity_check());
}

#[test]
fn threads_give_the_serial_tetrahedralization() {
    // Big enough for parallel rounds (MIN_RUN per thread), on a grid so that the
    // perturbation decides everywhere the threads meet.
    let mut pts = random(30_000, 11);
    for k in 0..12 {
        for j in 0..12 {
            for i in 0..12 {
                pts.push(DVec3::new(i as f64, j as f64, k as f64) / 11.0);
            }
        }
    }
    let one = delaunay3(&pts, &serial()).unwrap();
    let p1 = one.sanity_check();
    assert!(p1.is_empty(), "one thread: {p1:?}");
    let pool = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap();
    let three = pool.install(|| delaunay3(&pts, &Delaunay3Options { threads: 3, ..serial() })).unwrap();
    let problems = three.sanity_check();
    assert!(problems.is_empty(), "{problems:?}");
    assert_eq!((one.finite_count(), one.tets().len()), (three.finite_count(), three.tets().len()));
    assert!(tet_set(&one) == tet_set(&three), "different tetrahedra");
    assert!(one == three, "same tetrahedra, different listing");
}

/// The tetrahedralization made by the split at a plane (on two threads, whatever the
/// border's share of the sample), and the serial one: they must be the same.
fn split_and_serial(pts: &[DVec3]) -> (Tetrahedralization, Tetrahedralization) {
    let one = delaunay3(pts, &serial()).unwrap();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let two = pool.install(|| {
        let (kept, mut duplicates) = unique(pts);
        let raw: Vec<P> = kept.iter().map(|&i| pts[i as usize].to_array()).collect();
        let (order, rounds) = sort::brio(&raw, Delaunay3Options::default().seed);
        let p: Vec<P> = order.iter().map(|&i| raw[i as usize]).collect();
        let ids: Vec<u32> = order.iter().map(|&i| kept[i as usize]).collect();
        let (merged, placed, dups) =
            split::build(&Geometry { pts: &p, ids: &ids }, &rounds, 1.0).expect("no split");
        let global = dups.iter().map(|&(p, w)| Duplicate { point: ids[p as usize], vertex: ids[w as usize] });
        duplicates.extend(global);
        emit(pts, &ids, &merged, placed, duplicates)
    });
    (one, two)
}

/// One and two threads give the same bytes through the split and through
/// [`delaunay3`], and the result is sound.
fn two_threads_match(pts: &[DVec3]) {
    let (one, two) = split_and_serial(pts);
    let problems = two.sanity_check();
    assert!(problems.is_empty(), "{problems:?}");
    assert!(tet_set(&one) == tet_set(&two), "different tetrahedra");
    assert!(one == two, "same tetrahedra, different listing");
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let public = pool.install(|| delaunay3(pts, &Delaunay3Options { threads: 2, ..serial() })).unwrap();
    assert!(one == public, "two threads differ from one");
}

#[test]
fn two_threads_split_a_grid_on_a_grid_plane() {
    // 40 x 26 x 26: the split is across x at a grid plane's value, so 676 points lie
    // on it (split between the halves by index), every cell's corners cospherical.
    let mut pts = Vec::new();
    for k in 0..26 {
        for j in 0..26 {
            for i in 0..40 {
                pts.push(DVec3::new(i as f64, j as f64, k as f64) * 0.25);
            }
        }
    }
    two_threads_match(&pts);
}

#[test]
fn two_threads_split_a_cloud_with_many_points_on_its_median_plane() {
    // A quarter of the points on the plane x = 0.5, where the median falls, some
    // repeated; the rest uniform.
    let mut pts = random(24_000, 5);
    let mut s = 77u64;
    for p in pts.iter_mut().step_by(4) {
        p.x = 0.5;
        p.y = (rng(&mut s) * 64.0).floor() / 64.0;
    }
    for i in 0..200 {
        pts.push(pts[i * 4]);
    }
    two_threads_match(&pts);
    assert!(delaunay3(&pts, &serial()).unwrap().duplicates().len() >= 200);
}

#[test]
fn two_threads_on_two_far_planes() {
    // Two parallel 150 x 150 grids far apart across the longest axis: the split's low
    // half is flat (no volume: the locking scheme builds it) or one plane and a few
    // points of the other.
    let mut pts = Vec::new();
    for x in [0.0, 1000.0] {
        for j in 0..150 {
            for i in 0..150 {
                pts.push(DVec3::new(x, i as f64, j as f64));
            }
        }
    }
    let one = delaunay3(&pts, &serial()).unwrap();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let two = pool.install(|| delaunay3(&pts, &Delaunay3Options { threads: 2, ..serial() })).unwrap();
    assert!(two.sanity_check().is_empty(), "{:?}", two.sanity_check());
    assert!(one == two, "two threads differ from one");
}
