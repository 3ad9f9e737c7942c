#![allow(clippy::unwrap_used)]

use super::*;
use crate::demo::{TunnelOptions, tunnel_points};
use crate::reconstruct::{ClosedOptions, closed};

fn cube(lo: DVec3, hi: DVec3, flip: bool) -> Mesh {
    let v: Vec<DVec3> = (0..8)
        .map(|i| {
            DVec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            )
        })
        .collect();
    // Counter-clockwise seen from outside.
    let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
    let mut t = Vec::new();
    for q in quads {
        t.push([q[0], q[1], q[2]]);
        t.push([q[0], q[2], q[3]]);
    }
    if flip {
        for f in &mut t {
            f.swap(1, 2);
        }
    }
    Mesh::new(v, t)
}

/// Every surface triangle is a face of exactly one tetrahedron (the inside one), and
/// every tetrahedron face is either shared by two tetrahedra or a surface triangle.
fn assert_conforming(m: &TetMesh) {
    let mut faces: Vec<[u32; 3]> = m
        .tets
        .iter()
        .flat_map(|t| (0..4).map(move |f| key3([t[(f + 1) % 4], t[(f + 2) % 4], t[(f + 3) % 4]])))
        .collect();
    faces.sort_unstable();
    let mut once = Vec::new();
    let mut i = 0;
    while i < faces.len() {
        let j = faces[i..].iter().take_while(|&&f| f == faces[i]).count();
        assert!(j <= 2, "face {:?} of {j} tetrahedra", faces[i]);
        if j == 1 {
            once.push(faces[i]);
        }
        i += j;
    }
    let mut surface: Vec<[u32; 3]> = m.surface.iter().map(|&f| key3(f)).collect();
    surface.sort_unstable();
    assert_eq!(once, surface, "the tetrahedra's boundary is not the surface");
}

/// Every input triangle is kept: the refined surface's triangles each lie in the
/// plane of the input triangle they came from, their area is the input's, and the
/// tetrahedra's volume is the input's enclosed volume (`analyse::measures`), to 1e-9.
fn assert_keeps(input: &Mesh, m: &TetMesh) {
    use crate::analyse::measures;
    let exact = measures::signed_volume(input).abs();
    let v = m.volume();
    assert!((v - exact).abs() <= 1e-9 * exact, "tetrahedra {v} vs the surface's {exact}");
    let refined = Mesh::new(m.points.clone(), m.surface.clone());
    let (a, b) = (measures::area(input), measures::area(&refined));
    assert!((a - b).abs() <= 1e-9 * a, "area {b} vs the input's {a}");
    let size = input.bounds().size().max_element();
    assert_eq!(m.origin.len(), m.surface.len());
    for (f, &o) in m.surface.iter().zip(&m.origin) {
        let [p, q, r] = input.triangles[o as usize].map(|i| input.vertices[i as usize]);
        let n = (q - p).cross(r - p).normalize();
        for &c in f {
            let d = n.dot(m.points[c as usize] - p).abs();
            assert!(d <= 1e-9 * size, "{f:?} leaves input triangle {o}'s plane by {d}");
        }
    }
}

/// Tetrahedra over `ratio`, printed with the other figures of `m`.
fn report(name: &str, m: &TetMesh, ratio: f64) -> usize {
    let over = m.over_ratio(ratio);
    eprintln!(
        "{name}: {} tetrahedra, {} points ({} on the surface, {} inside), {} centres refused, {} left, {over} over {ratio}, {:?}",
        m.tets.len(),
        m.points.len(),
        m.steiner,
        m.inside,
        m.rejected,
        m.unrefined,
        m.quality()
    );
    over
}

fn assert_positive(m: &TetMesh) {
    for t in &m.tets {
        let [a, b, c, d] = t.map(|i| m.points[i as usize]);
        assert!(signed_volume(a, b, c, d) > 0.0, "tetrahedron {t:?} is not positive");
    }
}

#[test]
fn a_cube_is_filled_exactly() {
    let m = tetrahedralize(&cube(DVec3::ZERO, DVec3::new(2.0, 3.0, 4.0), false), &TetOptions::conforming())
        .unwrap();
    assert_positive(&m);
    assert_conforming(&m);
    assert!((m.volume() - 24.0).abs() < 1e-12, "{}", m.volume());
    assert!((m.surface_volume() - 24.0).abs() < 1e-12);
    // The box's corners are cospherical: its Delaunay is one of its 5- or 6-tetrahedron
    // splits, or a face diagonal is missing and gets a midpoint.
    assert!(m.tets.len() >= 5, "{}", m.tets.len());
    let q = m.quality();
    assert!(q.min_dihedral > 0.0 && q.max_dihedral < 180.0, "{q:?}");
}

/// Schönhardt's twisted prism has no tetrahedralization without added points: the
/// walk must split its edges, and the volume still comes out exact.
#[test]
fn schoenhardts_prism_needs_added_points_and_keeps_its_volume() {
    let mut v = Vec::new();
    for k in 0..3 {
        let a = k as f64 * std::f64::consts::TAU / 3.0;
        v.push(DVec3::new(a.cos(), a.sin(), 0.0));
    }
    let twist = 0.5;
    for k in 0..3 {
        let a = k as f64 * std::f64::consts::TAU / 3.0 + twist;
        v.push(DVec3::new(a.cos(), a.sin(), 1.5));
    }
    // Bottom (seen from below), top, and each side quadrilateral cut along its
    // "wrong" (reflex) diagonal.
    let mut t = vec![[0, 2, 1], [3, 4, 5]];
    for k in 0..3u32 {
        let (a, b) = (k, (k + 1) % 3);
        let (a2, b2) = (a + 3, b + 3);
        t.push([a, b, b2]);
        t.push([a, b2, a2]);
    }
    let mesh = Mesh::new(v, t);
    let m = tetrahedralize(&mesh, &TetOptions::conforming()).unwrap();
    assert_positive(&m);
    assert_conforming(&m);
    assert!(m.steiner > 0, "Schönhardt's prism cannot be done without added points");
    // Its side triangles are no Delaunay faces: `delaunay_first` refines it as the
    // quality bound asks.
    let first = TetOptions { delaunay_first: true, ..TetOptions::default() };
    assert_eq!(
        tetrahedralize(&mesh, &first).unwrap(),
        tetrahedralize(&mesh, &TetOptions::default()).unwrap()
    );
    let exact = m.surface_volume();
    assert!(exact > 0.5, "{exact}");
    assert!((m.volume() - exact).abs() < 1e-12 * exact, "{} vs {exact}", m.volume());
    // The original surface's volume is the refined one's.
    let o = Mesh::new(m.points.clone(), mesh.triangles.clone());
    let original: f64 = o
        .triangles
        .iter()
        .map(|f| {
            let [a, b, c] = f.map(|i| o.vertices[i as usize]);
            a.dot(b.cross(c)) / 6.0
        })
        .sum();
    assert!((original - exact).abs() < 1e-12, "{original} vs {exact}");
}

#[test]
fn a_hollow_box_keeps_only_its_wall() {
    // An outer box outward and an inner box inward: a shell of volume 64 - 8.
    let outer = cube(DVec3::ZERO, DVec3::splat(4.0), false);
    let inner = cube(DVec3::splat(1.0), DVec3::splat(3.0), true);
    let mut v = outer.vertices.clone();
    let mut t = outer.triangles.clone();
    v.extend(&inner.vertices);
    t.extend(inner.triangles.iter().map(|f| f.map(|i| i + 8)));
    let shell = Mesh::new(v, t);
    for opts in [TetOptions::conforming(), TetOptions::default()] {
        let m = tetrahedralize(&shell, &opts).unwrap();
        assert_conforming(&m);
        assert_keeps(&shell, &m);
        assert!(!m.abandoned);
        assert!((m.volume() - 56.0).abs() < 1e-9, "{}", m.volume());
        // No tetrahedron inside the cavity.
        for t in &m.tets {
            let c = t.iter().map(|&i| m.points[i as usize]).sum::<DVec3>() / 4.0;
            assert!(!(c.cmpgt(DVec3::ONE).all() && c.cmplt(DVec3::splat(3.0)).all()), "{c}");
        }
    }
}

/// Quality refinement of a long thin box (every Delaunay tetrahedron of its corners
/// is a needle): the ratio bound is met, no point leaves the box, the volume stays
/// exact and the surface is still made of tetrahedron faces.
#[test]
fn refinement_meets_the_ratio_and_keeps_the_box() {
    let b = cube(DVec3::ZERO, DVec3::new(10.0, 1.0, 1.5), false);
    let coarse = tetrahedralize(&b, &TetOptions::conforming()).unwrap();
    assert!(coarse.quality().max_radius_edge > 2.0, "{:?}", coarse.quality());
    // The tetrahedra over the bound at the end (near-flat ones on the box's planar
    // faces where the surface may not be split further), as measured: a regression
    // guard, not a goal.
    for (ratio, most) in [(2.0, 316), (1.5, 491)] {
        let opts = TetOptions {
            quality: Some(QualityBound { radius_edge: ratio, min_dihedral: 0.0 }),
            ..TetOptions::default()
        };
        let m = tetrahedralize(&b, &opts).unwrap();
        let q = m.quality();
        let over = report("box", &m, ratio);
        assert!(!m.bound_reached && !m.abandoned, "{ratio}: {q:?}");
        // Every tetrahedron over the bound is one the surface's floor left.
        assert_eq!(over, m.unrefined, "{ratio}: {q:?}");
        assert!(over <= most, "{ratio}: {over} over of {}, {q:?}", m.tets.len());
        assert!(m.inside > 0 && m.steiner > 0, "{} inside, {} on the surface", m.inside, m.steiner);
        assert_positive(&m);
        assert_conforming(&m);
        assert_keeps(&b, &m);
        assert!((m.volume() - 15.0).abs() < 1e-12, "{}", m.volume());
        let (lo, hi) = (DVec3::ZERO, DVec3::new(10.0, 1.0, 1.5));
        assert!(m.points.iter().all(|p| p.cmpge(lo).all() && p.cmple(hi).all()));
    }
}

/// The bound on added points ends the refinement and says so.
#[test]
fn the_bound_on_added_points_stops_refinement() {
    let b = cube(DVec3::ZERO, DVec3::new(10.0, 1.0, 1.5), false);
    let opts = TetOptions {
        quality: Some(QualityBound { radius_edge: 1.1, min_dihedral: 20.0 }),
        max_added: Some(25),
        ..TetOptions::default()
    };
    let m = tetrahedralize(&b, &opts).unwrap();
    assert!(m.bound_reached);
    assert!(m.inside <= 25, "{}", m.inside);
    assert_conforming(&m);
    assert!((m.volume() - 15.0).abs() < 1e-12, "{}", m.volume());
}

#[test]
fn an_open_surface_is_refused_with_its_border() {
    let mut c = cube(DVec3::ZERO, DVec3::ONE, false);
    c.triangles.pop();
    let e = tetrahedralize(&c, &TetOptions::default()).unwrap_err();
    assert_eq!(e, TetError::NotClosed { border: 3, overused: 0 });
    assert!(e.to_string().contains("fill its holes"), "{e}");
}

#[test]
fn repeated_vertices_are_welded() {
    let mut c = cube(DVec3::ZERO, DVec3::ONE, false);
    // A second copy of corner 7 used by one triangle: the surface is closed once the
    // copy is welded to the original.
    c.vertices.push(c.vertices[7]);
    let f = c.triangles.iter().position(|f| f.contains(&7)).unwrap();
    for i in &mut c.triangles[f] {
        if *i == 7 {
            *i = 8;
        }
    }
    let m = tetrahedralize(&c, &TetOptions::default()).unwrap();
    assert!((m.volume() - 1.0).abs() < 1e-12);
    assert!(m.tets.iter().all(|t| !t.contains(&8)));
    // A triangle whose corners weld together has no area.
    c.vertices[8] = c.vertices[c.triangles[f].iter().copied().find(|&i| i != 8).unwrap() as usize];
    assert!(
        matches!(tetrahedralize(&c, &TetOptions::default()), Err(TetError::Degenerate { triangle, .. }) if triangle == f)
    );
}

/// The tunnel network reconstructed from points: the tetrahedra fill exactly what
/// the surface encloses, which is within a fraction of a percent of the generator's
/// exact volume, and the same on one thread as on several.
#[test]
fn the_tunnel_network_is_filled_to_its_surface_volume() {
    let tunnels = tunnel_points(&TunnelOptions::with_points(4000));
    let (mesh, _, _) = closed(&tunnels.points, &ClosedOptions::default()).unwrap();
    let coarse = tetrahedralize(&mesh, &TetOptions::conforming()).unwrap();
    assert_conforming(&coarse);
    // A closed reconstruction's triangles are Delaunay faces: `delaunay_first` takes
    // the Delaunay tetrahedra inside as they are, despite the quality bound.
    assert_eq!(coarse.steiner, 0);
    let first = TetOptions { delaunay_first: true, ..TetOptions::default() };
    assert_eq!(tetrahedralize(&mesh, &first).unwrap(), coarse);
    let mut two = TetOptions::default();
    two.delaunay.threads = 2;
    let m = tetrahedralize(&mesh, &two).unwrap();
    report("tunnels, conforming", &coarse, 2.0);
    let over = report("tunnels", &m, 2.0);
    assert!(!m.abandoned && !m.bound_reached);
    assert_positive(&m);
    assert_conforming(&m);
    assert_keeps(&mesh, &m);
    let q = m.quality();
    assert!(q.min_dihedral > 0.0 && q.max_dihedral < 180.0, "{q:?}");
    // With the sliver flips, as measured (0.388 degrees, 25 under 5 degrees): a
    // regression guard.
    assert!(q.min_dihedral > 0.38 && q.under_5_degrees <= 25, "{q:?}");
    assert!(m.flips.three_two > 0, "{:?}", m.flips);
    // Every tetrahedron over the bound is one the surface's floor left.
    assert_eq!(over, m.unrefined);
    // Fewer over the bound than the conforming tetrahedra (249), as measured (161 before
    // thin triangles were cut first, 170 since).
    let before = coarse.over_ratio(2.0);
    assert!(over < before && over <= 170, "{over} over 2.0, {before} before refinement");
    let (v, s) = (m.volume(), m.surface_volume());
    assert!((v - s).abs() < 1e-9 * s, "tetrahedra {v} vs surface {s}");
    let exact = tunnels.volume;
    assert!((v - exact).abs() < 0.02 * exact, "tetrahedra {v} vs generator {exact}");
    let mut one = TetOptions::default();
    one.delaunay.threads = 1;
    assert_eq!(tetrahedralize(&mesh, &one).unwrap(), m);
}

/// A triangular bipyramid (triangle p q r of side 1 in z = 0, apexes `a` above and
/// `b` below): its six faces, outward.
fn bipyramid(a: DVec3, b: DVec3) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let s3 = 3f64.sqrt();
    let pts = vec![DVec3::ZERO, DVec3::X, DVec3::new(0.5, s3 / 2.0, 0.0), a, b];
    (pts, vec![[0, 1, 3], [1, 2, 3], [2, 0, 3], [1, 0, 4], [2, 1, 4], [0, 2, 4]])
}

fn min_dihedral(points: &[DVec3], tets: &[[u32; 4]]) -> f64 {
    tets.iter().map(|t| dihedral_range(t.map(|i| points[i as usize])).0).fold(180.0, f64::min)
}

fn tets_volume(points: &[DVec3], tets: &[[u32; 4]]) -> f64 {
    tets.iter().map(|t| t.map(|i| points[i as usize])).map(|[a, b, c, d]| signed_volume(a, b, c, d)).sum()
}

/// Three slivers around the bipyramid's axis (it passes 0.05 from edge p q) become
/// the two tetrahedra on p q r: the smallest dihedral angle goes from 7.43 to 55.78
/// degrees, the volume (area of p q r times 2 h / 3) is the same and so is the surface.
#[test]
fn a_three_two_flip_removes_slivers_around_an_edge() {
    let h = 0.6;
    let (pts, mut surface) = bipyramid(DVec3::new(0.5, 0.05, h), DVec3::new(0.5, 0.05, -h));
    let before = surface.clone();
    let three = vec![[3, 4, 0, 1], [3, 4, 1, 2], [3, 4, 2, 0]];
    let three: Vec<[u32; 4]> = three
        .into_iter()
        .map(|mut t: [u32; 4]| {
            let [a, b, c, d] = t.map(|i| pts[i as usize]);
            if signed_volume(a, b, c, d) < 0.0 {
                t.swap(0, 1);
            }
            t
        })
        .collect();
    let lo = min_dihedral(&pts, &three);
    assert!((lo - 7.43).abs() < 0.01, "{lo}");
    let (out, flips) = improve::improve(&pts, three, &mut surface, 2.0);
    assert_eq!(flips, Flips { two_three: 0, three_two: 1, flat: 0 });
    assert_eq!(out.len(), 2);
    let hi = min_dihedral(&pts, &out);
    assert!((hi - 55.78).abs() < 0.01, "{hi}");
    let exact = 3f64.sqrt() / 4.0 * 2.0 * h / 3.0;
    assert!((tets_volume(&pts, &out) - exact).abs() < 1e-15, "{}", tets_volume(&pts, &out));
    assert_eq!(surface, before);
}

/// A flat bipyramid (apexes 0.04 off the plane): its two tetrahedra on p q r (7.89
/// degrees) become three around the axis (15.78 degrees), the volume the same.
#[test]
fn a_two_three_flip_raises_the_smallest_angle_of_a_flat_pair() {
    let s3 = 3f64.sqrt();
    let (c, h) = (DVec3::new(0.5, s3 / 6.0, 0.0), 0.04);
    let (pts, mut surface) = bipyramid(c + DVec3::Z * h, c - DVec3::Z * h);
    let two = vec![[0, 1, 2, 3], [1, 0, 2, 4]];
    assert!(two.iter().all(|t| tets_volume(&pts, &[*t]) > 0.0));
    assert!((min_dihedral(&pts, &two) - 7.89).abs() < 0.01);
    let (out, flips) = improve::improve(&pts, two, &mut surface, f64::INFINITY);
    assert_eq!(flips, Flips { two_three: 1, three_two: 0, flat: 0 });
    assert_eq!(out.len(), 3);
    assert!((min_dihedral(&pts, &out) - 15.78).abs() < 0.01, "{}", min_dihedral(&pts, &out));
    let exact = s3 / 4.0 * 2.0 * h / 3.0;
    assert!((tets_volume(&pts, &out) - exact).abs() < 1e-15);
    assert!(out.iter().all(|t| tets_volume(&pts, &[*t]) > 0.0));
}
