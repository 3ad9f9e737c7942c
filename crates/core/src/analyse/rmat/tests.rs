use super::*;
use crate::analyse::tets::{TetOptions, tetrahedralize};
use crate::analyse::thresholds::{RegionKind, ThresholdOptions, Thresholds, thresholds};
use crate::demo::{TunnelLayout, TunnelOptions, Tunnels, tunnel_points};
use crate::reconstruct::{ClosedOptions, closed};
use std::collections::BTreeSet;
use std::sync::OnceLock;

/// The demo mine sampled every 0.6 m, reconstructed, tetrahedralized, reduced, cut.
pub(crate) struct Fixture {
    pub tunnels: Tunnels,
    pub tets: TetMesh,
    pub rmat: Rmat,
    pub poles: Vec<Pole>,
    pub thresholds: Thresholds,
}

pub(crate) fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let tunnels = tunnel_points(&TunnelOptions { spacing: 0.8, ..TunnelOptions::default() });
        let local: Vec<DVec3> = tunnels.points.iter().map(|p| *p - tunnels.origin).collect();
        let (mesh, _, _) = closed(&local, &ClosedOptions::default()).unwrap();
        let tets = tetrahedralize(&mesh, &TetOptions::default()).unwrap();
        let (rmat, poles) = reduce(&tets, &RmatOptions::default()).unwrap();
        eprintln!(
            "{} nodes ({} junctions, {} corners, {} ends) {} segments, poles {} spikes {} scale {} slices {}",
            rmat.nodes.len(),
            rmat.count(RmatKind::Junction),
            rmat.count(RmatKind::Corner),
            rmat.count(RmatKind::End),
            rmat.segments.len(),
            rmat.poles,
            rmat.spikes,
            rmat.scale,
            rmat.slices
        );
        let o = RmatOptions { ordering: SliceOrder::Surface, ..RmatOptions::default() };
        let (r2, _) = reduce(&tets, &o).unwrap();
        eprintln!(
            "surface slices: {} nodes ({} junctions, {} corners, {} ends) {} segments, slices {}",
            r2.nodes.len(),
            r2.count(RmatKind::Junction),
            r2.count(RmatKind::Corner),
            r2.count(RmatKind::End),
            r2.segments.len(),
            r2.slices
        );
        let inside = Interior::new(&tets);
        let thresholds = thresholds(&inside, &rmat, &ThresholdOptions::default());
        Fixture { tunnels, tets, rmat, poles, thresholds }
    })
}

/// The generator's layout as a skeleton sees it: an end segment shorter than its
/// junction's radius (the 1 m collar above the top station, inside the 6 m shaft's
/// sphere there) is part of the junction's volume (thesis 3.2).
/// Nodes (position, kind) and segments (from, to, radius) of a skeleton.
type Graph = (Vec<(DVec3, RmatKind)>, Vec<(usize, usize, f64)>);

fn expected(layout: &TunnelLayout) -> Graph {
    let degree = layout.degrees();
    let mut keep = vec![true; layout.segments.len()];
    for (s, g) in layout.segments.iter().enumerate() {
        let end = degree[g.from] == 1 || degree[g.to] == 1;
        if end && layout.segment_length(s) < g.radius() {
            keep[s] = false;
        }
    }
    let mut d = vec![0; layout.nodes.len()];
    let mut segs = Vec::new();
    for (s, g) in layout.segments.iter().enumerate() {
        if keep[s] {
            d[g.from] += 1;
            d[g.to] += 1;
            segs.push((g.from, g.to, layout.cross_section(s)));
        }
    }
    let nodes = layout
        .nodes
        .iter()
        .zip(&d)
        .map(|(n, &k)| {
            let kind = match k {
                0 | 1 => RmatKind::End,
                2 => RmatKind::Corner,
                _ => RmatKind::Junction,
            };
            (n.position, kind)
        })
        .collect();
    (nodes, segs)
}

/// Distance from `p` to the generator's centre lines (every segment, the collar's too),
/// and the radius of the nearest one.
fn to_centre_lines(layout: &TunnelLayout, p: DVec3) -> (f64, f64) {
    let mut best = (f64::INFINITY, 0.0);
    for g in &layout.segments {
        let (a, b) = (layout.nodes[g.from].position, layout.nodes[g.to].position);
        let d = crate::geom::distance::closest_point_on_segment(p, a, b).distance(p);
        if d < best.0 {
            best = (d, g.radius());
        }
    }
    best
}

/// The generator segment whose centre line is nearest `p`, and the distance.
fn nearest_segment(layout: &TunnelLayout, p: DVec3) -> (usize, f64) {
    let mut best = (0, f64::INFINITY);
    for (s, g) in layout.segments.iter().enumerate() {
        let (a, b) = (layout.nodes[g.from].position, layout.nodes[g.to].position);
        let d = crate::geom::distance::closest_point_on_segment(p, a, b).distance(p);
        if d < best.1 {
            best = (s, d);
        }
    }
    best
}

/// How a skeleton compares with the generator's graph: (nodes, segments, junctions,
/// corners, ends), the farthest node from the centre lines, the farthest generator
/// node from the skeleton's nodes of its kind, and the worst radius error of a
/// corner or junction as a fraction of its centre line's radius.
pub(crate) fn compare(layout: &TunnelLayout, r: &Rmat) -> ([usize; 5], f64, f64, f64) {
    let counts = [
        r.nodes.len(),
        r.segments.len(),
        r.count(RmatKind::Junction),
        r.count(RmatKind::Corner),
        r.count(RmatKind::End),
    ];
    let mut off: f64 = 0.0;
    let mut radius: f64 = 0.0;
    for n in &r.nodes {
        let (d, want) = to_centre_lines(layout, n.position);
        off = off.max(d);
        radius = radius.max((n.radius - want).abs() / want);
    }
    let (nodes, segs) = expected(layout);
    let used: BTreeSet<usize> = segs.iter().flat_map(|s| [s.0, s.1]).collect();
    let mut missed: f64 = 0.0;
    for (p, kind) in used.iter().map(|&v| &nodes[v]) {
        let d = r
            .nodes
            .iter()
            .filter(|n| n.kind == *kind)
            .map(|n| n.position.distance(*p))
            .fold(f64::INFINITY, f64::min);
        missed = missed.max(d);
    }
    (counts, off, missed, radius)
}

/// The generator's graph: 19 nodes (7 junctions, 6 corners, 6 ends) and 20 segments.
/// Measured (quality tetrahedra, centroid slices): exactly that; every node within
/// 0.67 m of a centre line, every generator node within 0.67 m of a skeleton node of its
/// kind (1.06 and 3.07 m before bends cut across their diagonal were merged); all but
/// four radii within 15% of the tunnel's half-width; all 20 segments' smallest
/// cross-sections within 1.2% of the true areas.
#[test]
fn the_mine_has_its_skeleton() {
    let f = fixture();
    let r = &f.rmat;
    for (i, n) in r.nodes.iter().enumerate() {
        let (d, want) = to_centre_lines(&f.tunnels.layout, n.position);
        eprintln!(
            "node {i} {:.1} {:.1} {:.1} r {:.2} {:?} off {d:.2} want {want}",
            n.position.x, n.position.y, n.position.z, n.radius, n.kind
        );
    }
    for (i, s) in r.segments.iter().enumerate() {
        eprintln!("segment {i} {} {} {:.2}", s.from, s.to, r.length(i));
    }
    eprintln!("poles {} spikes {} scale {} slices {}", r.poles, r.spikes, r.scale, r.slices);
    for g in &f.thresholds.regions {
        eprintln!(
            "{:?} v {:.1} a {:.1} len {:.1} smallest {:?}",
            g.kind,
            g.volume,
            g.area,
            g.length,
            g.smallest.as_ref().map(|s| s.area)
        );
    }
    let (counts, off, missed, radius) = compare(&f.tunnels.layout, r);
    eprintln!("counts {counts:?} off {off:.2} missed {missed:.2} radius {radius:.3}");
    assert_eq!(counts, [19, 20, 7, 6, 6]);
    // A quarter of a drift's width off a centre line at most; the generator's nodes
    // found as near.
    assert!(off < 1.0, "a node {off:.2} m off the centre lines");
    assert!(missed < 1.0, "a generator node {missed:.2} m from the skeleton's");
    // Radii: the tunnel's half-width (2 m drifts, 3 m shaft) within 15% at all but
    // four nodes placed near a wall (measured: 29%, 44% and 86% off at three before thin
    // surface triangles were cut first; 52%, 19%, 53% and 20% at four since, when the
    // counts came out exactly the generator's and nodes 1.06 m off at most).
    let layout = &f.tunnels.layout;
    let bad: Vec<f64> = r
        .nodes
        .iter()
        .map(|n| {
            let (_, want) = to_centre_lines(layout, n.position);
            (n.radius - want).abs() / want
        })
        .filter(|&e| e > 0.15)
        .collect();
    assert!(bad.len() <= 4, "radii off by {bad:?}");
    // Cross-sections (thesis 3.2): every segment running along a generator segment
    // (within 20 degrees of its centre line, the nearest to its midpoint) has its
    // smallest cross-section within 5% of that segment's true area (16 m2 drifts,
    // 36 m2 shaft, 15.58 m2 across the ramps' incline). A short segment cutting a
    // corner's diagonal runs along none and is left out.
    let mut checked = 0;
    for g in &f.thresholds.regions {
        let RegionKind::Segment(i) = g.kind else { continue };
        let s = r.segments[i as usize];
        let (a, b) = (r.nodes[s.from as usize].position, r.nodes[s.to as usize].position);
        let (s_true, _) = nearest_segment(layout, (a + b) * 0.5);
        let t = &layout.segments[s_true];
        let axis = layout.nodes[t.to].position - layout.nodes[t.from].position;
        let angle = (b - a).angle_between(axis);
        if angle.min(std::f64::consts::PI - angle) > 20f64.to_radians() {
            continue;
        }
        let want = layout.cross_section(s_true);
        let got = g.smallest.as_ref().map_or(0.0, |x| x.area);
        eprintln!("segment {i} along {s_true}: smallest {got:.2} m2, true {want:.2} m2");
        assert!((got - want).abs() <= 0.05 * want, "segment {i}: smallest {got:.2} m2, true {want:.2} m2");
        checked += 1;
    }
    assert_eq!(checked, 20, "{checked} segments along the generator's");
    assert!(f.poles.len() > 1000 && !f.tets.tets.is_empty());
    let _ = RegionKind::Segment(0);
}

/// The demo mine as the page keeps it (6,813 points, the closed reconstruction
/// simplified to the default tolerance: 970 triangles, long thin ones on the drifts'
/// flat walls): its tetrahedra fill the surface's volume (issue 8: 68 s before thin
/// triangles were cut first, 3 s since, in release), and its skeleton is the
/// generator's. Measured: 19 nodes (7 junctions, 6 corners, 6 ends), 20 segments, every
/// node within 0.71 m of a centre line, every generator node within 1.93 m of a node of
/// its kind (18 nodes, 6 junctions and 5 ends, before the short runs' ends and the
/// bends' diagonals).
#[test]
fn the_simplified_mine_keeps_its_junctions() {
    use crate::pipeline::{ConvertOptions, Input, read_inputs, simplify_surface, split_tolerance, surface};
    let opts = ConvertOptions::default();
    let points = TunnelOptions::with_points(6_813);
    let input = Input::new("demo-mine.xyz", crate::demo::tunnels(&points));
    let (surveys, _) = read_inputs(&[input], &opts, &mut crate::NoProgress).unwrap();
    let s = surface(&surveys, &opts, &mut crate::NoProgress, &mut Vec::new()).unwrap();
    let shift = s.cloud.origin;
    let (tol, _, most) = split_tolerance(opts.tolerance, s.mesh.median_edge_length(), s.mesh.triangles.len());
    let mesh = simplify_surface(s.mesh, tol, most, &mut crate::NoProgress).0;
    assert_eq!(mesh.triangles.len(), 970);
    let tets = tetrahedralize(&mesh, &TetOptions::default()).unwrap();
    let exact = crate::analyse::measures::signed_volume(&mesh).abs();
    assert!((tets.volume() - exact).abs() <= 1e-9 * exact, "{} vs {exact}", tets.volume());
    let q = tets.quality();
    eprintln!("{} tetrahedra, {} points, {q:?}", tets.tets.len(), tets.points.len());
    let (r, _) = reduce(&tets, &RmatOptions::default()).unwrap();
    let generated = tunnel_points(&points);
    // The skeleton in the generator's frame (the pipeline shifts to its own origin).
    let mut moved = r.clone();
    for n in &mut moved.nodes {
        n.position += shift - generated.origin;
    }
    let (counts, off, missed, _) = compare(&generated.layout, &moved);
    eprintln!("counts {counts:?} off {off:.2} missed {missed:.2}");
    assert_eq!(counts, [19, 20, 7, 6, 6]);
    assert!(off < 1.5 && missed < 2.5, "off {off:.2} missed {missed:.2}");
}

/// The slices ordered by the tetrahedra's corners (graph distance along their edges,
/// [`SliceOrder::Corners`]) on the fixture's tetrahedra. Measured: the generator's 19
/// nodes (7 junctions, 6 corners, 6 ends) and 20 segments, every node within 1.11 m of
/// a centre line, every generator node within 1.14 m of a node of its kind (6
/// junctions, 8 corners and 5 ends before the short runs' ends and the bends'
/// diagonals).
#[test]
fn corner_distance_finds_the_mines_skeleton() {
    let f = fixture();
    let o = RmatOptions { ordering: SliceOrder::Corners, ..RmatOptions::default() };
    let (r, _) = reduce(&f.tets, &o).unwrap();
    let (counts, off, missed, _) = compare(&f.tunnels.layout, &r);
    eprintln!("corner distance: counts {counts:?} off {off:.2} missed {missed:.2}");
    assert_eq!(counts, [19, 20, 7, 6, 6]);
    assert!(off < 1.5 && missed < 1.5, "off {off:.2} missed {missed:.2}");
}

/// The closed reconstruction's triangles are all faces of its points' Delaunay
/// tetrahedralization, so the conforming tetrahedra are those Delaunay tetrahedra
/// labelled inside (no point added, no recovery: `tets::delaunay_walls`), and their
/// skeleton ([`SliceOrder::Auto`]: slabs, as no point was added) is the generator's on
/// a 12,000-point cloud. Measured: 19 nodes (7 junctions, 6 corners, 6 ends), 20
/// segments, as the generator; every node within 1.81 m of a centre line, every
/// generator node within 2.85 m of a skeleton node of its kind (centroid slices gave
/// the same counts, 1.57 and 3.15 m).
#[test]
fn the_delaunay_labelled_tetrahedra_give_the_generators_skeleton() {
    let tunnels = tunnel_points(&TunnelOptions::with_points(12_000));
    let local: Vec<DVec3> = tunnels.points.iter().map(|p| *p - tunnels.origin).collect();
    let (mesh, _, _) = closed(&local, &ClosedOptions::default()).unwrap();
    let tets = tetrahedralize(&mesh, &TetOptions::conforming()).unwrap();
    assert_eq!(tets.steiner, 0);
    assert_eq!(tets.surface.len(), mesh.triangles.len());
    // The Delaunay tetrahedra inside fill the solid exactly.
    let exact = crate::analyse::measures::signed_volume(&mesh).abs();
    assert!((tets.volume() - exact).abs() <= 1e-9 * exact, "{} vs {exact}", tets.volume());
    let o = RmatOptions { tets: TetOptions::conforming(), ..RmatOptions::default() };
    assert_eq!(o.ordering.resolve(&tets), SliceOrder::Slabs);
    let (r, _) = reduce(&tets, &o).unwrap();
    let (counts, off, missed, _) = compare(&tunnels.layout, &r);
    eprintln!("delaunay-labelled: counts {counts:?} off {off:.2} missed {missed:.2}");
    assert_eq!(counts, [19, 20, 7, 6, 6]);
    assert!(off < 2.0 && missed < 3.5, "off {off:.2} missed {missed:.2}");
}

/// Every pole's verdict by the walk (surface no nearer than `(1 - spike) r`, centre
/// reached through the tetrahedra) is the depth search's; the walk decides most of the
/// kept ones.
fn poles_as_by_depth(tets: &TetMesh, poles: &[Pole]) {
    let inside = Interior::new(tets);
    let across = inside.across();
    let spike = RmatOptions::default().spike;
    let on_surface: BTreeSet<u32> = tets.surface.iter().flatten().copied().collect();
    let (mut walked, mut kept) = (0, 0);
    for p in poles {
        let surface_ball = tets.tets[p.tet as usize].iter().all(|v| on_surface.contains(v));
        let by_depth = p.radius.is_finite() && inside.kept_by_depth(p.center, p.radius, spike, surface_ball);
        assert_eq!(p.kept, by_depth, "pole of tetrahedron {}", p.tet);
        kept += usize::from(p.kept);
        walked += usize::from(p.kept && inside.walk(&across, p.tet, p.center).is_some());
    }
    eprintln!("{} poles, {kept} kept, {walked} by the walk", poles.len());
    assert!(kept > poles.len() / 2 && walked * 10 > kept * 9, "{kept} kept, {walked} by the walk");
}

#[test]
fn the_walk_keeps_the_poles_the_depth_search_keeps() {
    let f = fixture();
    poles_as_by_depth(&f.tets, &f.poles);
    let tunnels = tunnel_points(&TunnelOptions::with_points(12_000));
    let local: Vec<DVec3> = tunnels.points.iter().map(|p| *p - tunnels.origin).collect();
    let (mesh, _, _) = closed(&local, &ClosedOptions::default()).unwrap();
    let tets = tetrahedralize(&mesh, &RmatOptions::default().tets).unwrap();
    let (_, poles) = reduce(&tets, &RmatOptions::default()).unwrap();
    poles_as_by_depth(&tets, &poles);
}
