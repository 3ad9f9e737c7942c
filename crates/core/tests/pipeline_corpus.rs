//! The whole path on real third-party files from ../shared/data (read in place).
//! Each test says plainly on stderr when it skips because the folder is absent.

#![allow(clippy::unwrap_used)] // test helpers: a failure should stop the test

mod common;

use common::data;
use quarry_core::geom::Plane;
use quarry_core::pipeline::{ConvertOptions, Input, Products, convert};
use quarry_core::solid::{Surface, sanity_check};
use quarry_core::write::quake3::parse_map;

fn run(rel: &str, opts: &ConvertOptions) -> Option<Products> {
    let bytes = data(rel)?;
    let name = rel.rsplit('/').next().unwrap_or(rel).to_string();
    Some(convert(&[Input::new(name, bytes)], opts, &mut quarry_core::NoProgress).unwrap())
}

/// Every visible side of every prism faces the way the level is seen from.
fn visible_normals(p: &Products) -> Vec<quarry_core::DVec3> {
    p.level
        .brushes
        .iter()
        .filter(|b| b.source.is_surface())
        .flat_map(|b| b.sides.iter().filter(|s| s.surface == Surface::Visible))
        .map(|s| Plane::from_map_points(&s.points).unwrap().normal)
        .collect()
}

#[test]
fn kirra_pit_shell_keeps_its_489_faces_and_area() {
    let Some(p) = run("dxf/kirra_pitshell_3dface_r2000.dxf", &ConvertOptions::default()) else { return };
    assert_eq!(p.stats.faces, 489);
    let want = 273_702.0;
    assert!((p.stats.area - want).abs() / want < 1e-3, "area {}", p.stats.area);
    assert!(p.stats.intruded, "an open pit is intruded");
    // At the default tolerance (2% of the median edge, half for each reduction) the
    // surface is simplified, then its coplanar faces merged.
    let simplified = p.stats.simplified.as_ref().unwrap();
    assert_eq!((simplified.triangles_before, simplified.triangles_after), (489, 443), "{simplified:?}");
    assert!(simplified.deviation <= simplified.tolerance, "{simplified:?}");
    let m = p.stats.merge.unwrap();
    assert_eq!((m.before, m.after), (443, 267), "{m:?}");
    assert!(m.deviation <= m.tolerance, "{m:?}");
    assert!((m.tolerance + simplified.tolerance - 0.7486).abs() < 1e-3, "{m:?}");
    assert_eq!(p.stats.prisms, 267);
    assert_eq!(p.stats.brushes, 267 + 6);
    assert!(sanity_check(&p.level).is_empty(), "{:?}", sanity_check(&p.level));
    // The shell is an open pit seen from above: every visible face looks up-ish.
    let normals = visible_normals(&p);
    assert_eq!(normals.len(), 267);
    assert!(normals.iter().all(|n| n.z > 0.0), "a visible face points down");
    // The written map has exactly those brushes, and the bots' floor (solid::botclip:
    // every side common/botclip) in worldspawn.
    let text = String::from_utf8(p.map.clone()).unwrap();
    let parsed = parse_map(&text).unwrap();
    let all = parsed.entities.iter().flat_map(|e| e.brushes.iter());
    let floor =
        |b: &&quarry_core::write::quake3::ParsedBrush| b.sides.iter().all(|s| s.texture == "common/botclip");
    assert_eq!(all.clone().filter(|b| !floor(b)).count(), 273);
    assert_eq!(all.filter(floor).count(), 1870);
    // UTM coordinates were shifted: the map sits well inside the world.
    assert!(p.level.bounds.min.abs().max_element() < 65536.0);
    assert!(p.level.bounds.max.abs().max_element() < 65536.0);
    assert!(p.stats.origin[0] > 4.7e5 && p.stats.origin[1] > 6.7e6);
}

#[test]
fn kirra_pit_scan_meshes_and_every_brush_is_sane() {
    // The 2.5D mesh of the scan folds over itself on near-vertical faces: left as it
    // is, 7 prisms there reach through other faces (two of them 3 mm apart) after
    // convergence propagation has cut 219 others short.
    let Some(bytes) = data("points/kirra_pit_cloud_semicolon.xyz") else { return };
    let input = Input::new("kirra_pit_cloud_semicolon.xyz", bytes);
    // The thesis's way (`--overlap none`): the 4 overlap faces left after convergence
    // propagation are refused.
    // One prism per face (`--tolerance none`): this test's figures are the thesis's.
    let mut every_face = ConvertOptions::default();
    every_face.tolerance = quarry_core::reconstruct::Tolerance::None;
    let mut thesis = every_face.clone();
    thesis.overlap = None;
    let refused = convert(std::slice::from_ref(&input), &thesis, &mut quarry_core::NoProgress);
    match refused {
        Err(quarry_core::pipeline::ConvertError::Solid(quarry_core::solid::SolidError::Overlap {
            faces,
            min_separation,
            handler: None,
            ..
        })) => {
            assert_eq!(faces, 4);
            assert!((min_separation - 0.0033).abs() < 5e-5, "{min_separation}");
        }
        other => panic!("the scan's overlap went unreported: {:?}", other.map(|p| p.stats)),
    }
    // By default (`any`) the first handler that clears them is used: deform.
    let p = convert(&[input], &every_face, &mut quarry_core::NoProgress).unwrap();
    assert_eq!((p.stats.overlap.found_faces, p.stats.overlap.propagated), (424, 219));
    assert_eq!(p.stats.overlap.handler, Some(quarry_core::solid::OverlapHandler::Deform));
    assert!(p.stats.overlap.max_displacement < 1.0, "{:?}", p.stats.overlap);
    assert_eq!(p.stats.points_read, 78_690);
    assert_eq!(p.stats.points + p.stats.duplicates_removed, 78_690);
    // A 2.5D Delaunay of n points has about 2n faces; a few border ones are peeled.
    assert!(p.stats.faces > 150_000 && p.stats.faces < 2 * p.stats.points, "{}", p.stats.faces);
    assert_eq!(p.stats.brushes, p.stats.prisms + 6);
    let problems = sanity_check(&p.level);
    assert!(
        problems.is_empty(),
        "{} problems, e.g. {:?}",
        problems.len(),
        &problems[..problems.len().min(5)]
    );
    // Seen from above, except where deform tilted a face of a fold past vertical
    // (a face has three corners; at most every face round a moved vertex).
    let down = visible_normals(&p).iter().filter(|n| n.z <= 0.0).count();
    assert!(down <= 6 * p.stats.overlap.moved_vertices, "{down} faces look down");
}

#[test]
fn closed_sphere_keeps_120_faces_and_is_extruded_outward() {
    let mut prisms = ConvertOptions::default();
    prisms.tolerance = quarry_core::reconstruct::Tolerance::None;
    let Some(p) = run("dxf/jscad_sphere_r12_3dface.dxf", &prisms) else { return };
    assert_eq!(p.stats.faces, 120);
    assert!(!p.stats.intruded, "a closed surface is extruded");
    let v = p.surface.signed_volume();
    let ball = 4.0 / 3.0 * std::f64::consts::PI * 1000.0;
    assert!(v > 0.8 * ball && v < ball, "volume {v}");
    assert_eq!(p.stats.prisms, 120);
    assert!(sanity_check(&p.level).is_empty(), "{:?}", sanity_check(&p.level));
    // Extruded: the visible faces look into the sphere (towards its centre).
    let centre = p.level.units.to_map(quarry_core::DVec3::from_array(p.stats.origin));
    for b in p.level.brushes.iter().filter(|b| b.source.is_surface()) {
        let s = b.sides.iter().find(|s| s.surface == Surface::Visible).unwrap();
        let pl = Plane::from_map_points(&s.points).unwrap();
        assert!(pl.normal.dot(centre - s.points[0]) > 0.0);
    }
}

/// bspc's plane reserve (`solid::reserve`) goes to the corpus level whose axial ledges
/// outnumber its distinct planes (ezdxf_3dface_r2018: 94 on 68, no `.aas` without it) and
/// not to ezdxf_uncommon_mesh_polyface_r2018 (36 on 61, which bspc builds as it is): 20
/// hidden prisms of 18 sides, 16 planes of their own each, inside the hull's floor slab.
#[test]
fn the_plane_reserve_goes_to_the_level_whose_ledges_outnumber_its_planes() {
    use quarry_core::solid::reserve::{axial_ledges, distinct_planes};
    use quarry_core::solid::{Brush, BrushSource, brush_vertices, check_brush};
    let mut opts = ConvertOptions::default();
    opts.leak.search = false;
    let split = |p: &Products| {
        let of = |f: fn(BrushSource) -> bool| -> Vec<Brush> {
            p.level.brushes.iter().filter(|b| f(b.source)).cloned().collect()
        };
        (of(|s| s.is_surface()), of(|s| s == BrushSource::Hull), of(|s| s == BrushSource::Reserve))
    };
    let Some(p) = run("dxf/ezdxf_3dface_r2018.dxf", &opts) else { return };
    let (ground, hull, reserve) = split(&p);
    assert!(p.level.bot_clip.is_empty());
    fn refs(v: &[Brush]) -> Vec<&Brush> {
        v.iter().collect()
    }
    assert_eq!(axial_ledges(&refs(&ground), &refs(&hull)), 94);
    assert_eq!(distinct_planes(ground.iter().chain(&hull)), 68);
    // 4 planes a ledge: 376 - 68 = 308 missing, 20 prisms of 16.
    assert_eq!((ground.len(), hull.len(), reserve.len(), p.stats.reserve), (28, 6, 20, 20));
    // And the prisms' top and bottom, two planes they share.
    assert_eq!(distinct_planes(&p.level.brushes), 68 + 20 * 16 + 2);
    let text = String::from_utf8(p.map.clone()).unwrap();
    assert!(text.starts_with(
        "// Quarry level: 54 brushes (28 prisms detail, 6 hull structural, 20 hidden prisms of bspc's plane reserve)"
    ));
    // The hull's floor slab: its lowest brush.
    let bounds = |b: &Brush| {
        let v = brush_vertices(b);
        let lo = v.iter().fold(quarry_core::DVec3::INFINITY, |a, p| a.min(*p));
        let hi = v.iter().fold(quarry_core::DVec3::NEG_INFINITY, |a, p| a.max(*p));
        (lo, hi)
    };
    let floor = hull.iter().map(bounds).min_by(|a, b| a.1.z.total_cmp(&b.1.z)).unwrap();
    for b in &reserve {
        assert!(b.detail && b.sides.len() == 18 && check_brush(b).is_empty());
        assert!(b.sides.iter().all(|s| s.surface == Surface::Hidden));
        let (lo, hi) = bounds(b);
        assert!(lo.cmpgt(floor.0).all() && hi.cmplt(floor.1).all(), "{lo} {hi} not inside {floor:?}");
    }

    let Some(u) = run("dxf/ezdxf_uncommon_mesh_polyface_r2018.dxf", &opts) else { return };
    let (ground, hull, reserve) = split(&u);
    assert_eq!(axial_ledges(&refs(&ground), &refs(&hull)), 36);
    assert_eq!(distinct_planes(ground.iter().chain(&hull)), 61);
    assert_eq!((reserve.len(), u.stats.reserve), (0, 0));
}
