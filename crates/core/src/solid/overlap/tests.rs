use super::*;
use crate::demo::{ChannelOptions, RidgeOptions, channel, ridge};
use crate::geom::DVec3;
use crate::mesh::Adjacency;
use crate::reconstruct::Length;
use crate::solid::{Built, SolidError, SolidOptions, build_level, extrude, sanity_check};

fn options(offset: f64, handler: Option<OverlapHandler>) -> SolidOptions {
    let mut o = SolidOptions { offset: Length::Absolute(offset), ..SolidOptions::default() };
    o.overlap.handler = handler;
    o
}

fn build(mesh: &Mesh, o: &SolidOptions) -> Result<Built, SolidError> {
    build_level(mesh, DVec3::ZERO, o)
}

/// Every pair by testing every prism against every face (the BVH's oracle).
fn all_pairs(mesh: &Mesh, ex: &Extrusion, touch: f64) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    let mut planes = Vec::new();
    for (i, b) in ex.brushes.iter().enumerate() {
        let crate::solid::BrushSource::Triangle(t) = b.source else { continue };
        assert!(detect::brush_planes(b, &mut planes));
        let has_back = ex.converged_at[i].is_none();
        for u in 0..mesh.triangles.len() as u32 {
            let (a, c) = (mesh.triangles[t as usize], mesh.triangles[u as usize]);
            if u == t || a.iter().any(|x| c.contains(x)) {
                continue;
            }
            if detect::crossing_for_tests(&planes, has_back, mesh.corners(u as usize), touch) {
                out.push((t, u));
            }
        }
    }
    out
}

#[test]
fn two_patches_closer_than_the_offset_are_four_overlap_faces() {
    // Two unit squares (two triangles each) 0.3 apart, each seen from outside the gap:
    // the lower one looks down (its prisms go up), the upper one looks up.
    let v = vec![
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(10.0, 0.0, 0.0),
        DVec3::new(10.0, 10.0, 0.0),
        DVec3::new(0.0, 10.0, 0.0),
        DVec3::new(0.0, 0.0, 3.0),
        DVec3::new(10.0, 0.0, 3.0),
        DVec3::new(10.0, 10.0, 3.0),
        DVec3::new(0.0, 10.0, 3.0),
    ];
    let m = Mesh::new(v, vec![[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7]]);
    let adj = Adjacency::new(&m);
    let ex = extrude(&m, &adj, 5.0, 0.25);
    let pairs = detect(&m, &ex, OverlapOptions::DEFAULT_TOUCH);
    assert_eq!(overlap_faces(&pairs), vec![0, 1, 2, 3]);
    assert_eq!(min_separation(&pairs), 3.0);
    // Each prism reaches the face straight across (and only rests on the other one
    // along their diagonal): 4 pairs, first met 3 units deep.
    assert_eq!(pairs.len(), 4);
    assert!(pairs.iter().all(|p| (p.first_contact - 3.0).abs() < 1e-9), "{pairs:?}");
    let brute = all_pairs(&m, &ex, OverlapOptions::DEFAULT_TOUCH);
    assert_eq!(pairs.iter().map(|p| (p.owner, p.other)).collect::<Vec<_>>(), brute);
    // At a depth of 2.5 they stay clear.
    let ex = extrude(&m, &adj, 2.5, 0.25);
    assert!(detect(&m, &ex, OverlapOptions::DEFAULT_TOUCH).is_empty());
}

#[test]
fn the_channel_is_refused_without_a_handler() {
    let m = channel(&ChannelOptions::default());
    let err = build(&m, &options(1.0, None)).map(|_| ()).unwrap_err();
    let SolidError::Overlap { faces, min_separation, offset, handler, largest_offset, first, found, .. } =
        &err
    else {
        panic!("{err}")
    };
    // The wall is 0.4 thick at the patch centre, where two vertices face each other.
    assert!((min_separation - 0.4).abs() < 1e-9, "{min_separation}");
    assert_eq!((*offset, *handler, *largest_offset), (1.0, None, None));
    assert_eq!((*faces, *found), (60, 60));
    assert_eq!(first.len(), 5);
    let text = err.to_string();
    assert!(text.starts_with("Found 60 overlap faces. (Minimum separation: 0.4000)"), "{text}");
    assert!(text.contains("--overlap deform|dynamicoffset|merge|any"), "{text}");
    // Half a metre thinner than the wall there, it builds.
    assert!(build(&m, &options(0.35, None)).is_ok());
}

#[test]
fn channel_detection_matches_brute_force() {
    let m = channel(&ChannelOptions::default());
    let built = build(&m, &options(0.35, None)).unwrap();
    assert_eq!(built.overlap.found_faces, 0);
    // Redo detection by hand in map units at the refused offset.
    let mut mm = m.clone();
    mm.vertices.iter_mut().for_each(|v| *v *= 32.0);
    let adj = Adjacency::new(&mm);
    let ex = extrude(&mm, &adj, 32.0, 0.25);
    let pairs = detect(&mm, &ex, OverlapOptions::DEFAULT_TOUCH);
    let got: Vec<(u32, u32)> = pairs.iter().map(|p| (p.owner, p.other)).collect();
    assert_eq!(got, all_pairs(&mm, &ex, OverlapOptions::DEFAULT_TOUCH));
    // Symmetric walls: half the faces on each. The bulge tilts the faces round the thin
    // patch towards it, so prisms up to 2 m from its centre reach the other side.
    let faces = overlap_faces(&pairs);
    assert_eq!(faces.len(), 60);
    let west = faces.iter().filter(|&&f| mm.corners(f as usize)[0].x < 0.0).count();
    assert_eq!(west, 30);
}

fn resolved(handler: OverlapHandler) -> Built {
    let m = channel(&ChannelOptions::default());
    let built = build(&m, &options(1.0, Some(handler))).unwrap_or_else(|e| panic!("{handler}: {e}"));
    assert!(sanity_check(&built.level).is_empty(), "{handler}: {:?}", sanity_check(&built.level));
    assert_eq!(built.overlap.found_faces, 60);
    assert_eq!(built.overlap.faces, 60);
    assert!((built.overlap.min_separation - 0.4).abs() < 1e-9);
    // The faces found, as the page draws them in red: on the channel's two walls, in
    // the surface's own frame (file units), half on each side.
    assert_eq!(built.overlap_faces.len(), 60);
    let on_surface = |p: DVec3| m.vertices.iter().any(|v| v.distance(p) < 1e-9);
    assert!(
        built.overlap_faces.iter().flatten().all(|&p| on_surface(p)),
        "corners are the surface's vertices"
    );
    assert_eq!(built.overlap_faces.iter().filter(|t| t[0].x < 0.0).count(), 30);
    built
}

#[test]
fn deform_pushes_the_walls_apart() {
    let b = resolved(OverlapHandler::Deform);
    let r = &b.overlap;
    assert_eq!(r.handler, Some(OverlapHandler::Deform));
    // One round: the 34 corners of the 30 + 30 faces whose prisms reach through.
    assert_eq!((r.rounds, r.moved_vertices), (1, 34), "{r:?}");
    // The wall must grow from 0.4 to the offset (1): each side moves half of 0.6,
    // plus q3map2's weld (0.1 map units, 0.003 m at 32 units a metre) as a margin.
    assert!((r.max_displacement - 0.3).abs() < 0.002, "{r:?}");
    let s = b.altered_surface.as_ref().unwrap();
    assert_eq!(s.triangles, channel(&ChannelOptions::default()).triangles);
    // The patch centres are now at least an offset apart.
    let c: Vec<DVec3> =
        s.vertices.iter().copied().filter(|v| v.y == 10.0 && (v.z + 5.0).abs() < 0.5).collect();
    let gap = c.iter().map(|p| c.iter().map(|q| (p.x - q.x).abs()).fold(0.0, f64::max)).fold(0.0, f64::max);
    assert!(gap > 0.95, "{gap}");
}

#[test]
fn dynamic_offset_shortens_the_prisms_only() {
    let b = resolved(OverlapHandler::DynamicOffset);
    let r = &b.overlap;
    assert_eq!(r.handler, Some(OverlapHandler::DynamicOffset));
    assert!(b.altered_surface.is_none());
    // The 40 faces whose own prisms reach through (20 a side; the other 20 are only
    // reached), in one round.
    assert_eq!((r.shortened, r.rounds), (40, 1), "{r:?}");
    assert_eq!(r.moved_vertices, 0);
}

#[test]
fn merge_opens_a_passage_through_the_wall() {
    let b = resolved(OverlapHandler::Merge);
    let r = &b.overlap;
    assert_eq!(r.handler, Some(OverlapHandler::Merge));
    assert!(r.removed_faces >= 40 && r.added_faces > 0, "{r:?}");
    let s = b.altered_surface.as_ref().unwrap();
    let adj = Adjacency::new(s);
    // Still one manifold sheet with the same open border, one handle more.
    assert_eq!(adj.non_manifold_edges, 0);
    assert_eq!(adj.border_edges, 2 * 20 + 2 * 39);
    let before = channel(&ChannelOptions::default()).triangles.len();
    assert_eq!(s.triangles.len(), before - r.removed_faces + r.added_faces);
    // Euler characteristic of the sheet drops by 2 (a disk becomes an annulus-with-handle).
    let used: std::collections::BTreeSet<u32> = s.triangles.iter().flatten().copied().collect();
    let edges = (3 * s.triangles.len() + adj.border_edges) / 2;
    let chi = used.len() as i64 - edges as i64 + s.triangles.len() as i64;
    assert_eq!(chi, 1 - 2);
}

#[test]
fn any_picks_the_least_change() {
    let b = resolved(OverlapHandler::Any);
    let r = &b.overlap;
    assert_eq!(r.evaluated.len(), 3);
    let best = r
        .evaluated
        .iter()
        .filter_map(|(h, c)| c.map(|c| (c, *h)))
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap();
    assert_eq!(r.handler, Some(best.1));
    assert!((r.change - best.0).abs() < 1e-9);
    // Moving both walls by half the overlap changes about half the volume cutting
    // both sides' prisms does (thesis 4.4's run chose deform too).
    assert_eq!(r.handler, Some(OverlapHandler::Deform));
    let change = |h| r.evaluated.iter().find(|e| e.0 == h).and_then(|e| e.1).unwrap();
    let ratio = change(OverlapHandler::DynamicOffset) / change(OverlapHandler::Deform);
    assert!(ratio > 1.6 && ratio < 2.4, "{ratio}");
    assert!(change(OverlapHandler::Merge) > change(OverlapHandler::DynamicOffset));
}

#[test]
fn the_sharp_ridge_is_handled_by_convergence_propagation() {
    let m = ridge(&RidgeOptions::default());
    let mut o = options(4.0, None);
    o.overlap.propagate = false;
    let err = build(&m, &o).map(|_| ()).unwrap_err();
    let SolidError::Overlap { faces, .. } = err else { panic!("{err}") };
    assert!(faces > 20, "{faces}");
    let b = build(&m, &options(4.0, None)).unwrap();
    assert_eq!(b.overlap.found_faces, faces);
    assert_eq!(b.overlap.faces, 0);
    // Per metre of ridge and flank, the first-row triangle that meets the crest at a
    // corner only (its border planes are square to the flank) and both of the second
    // row take the depth of the converged crest triangle: 3 x 20 x 2.
    assert_eq!(b.overlap.propagated, 120);
    assert!(b.altered_surface.is_none());
    assert!(sanity_check(&b.level).is_empty());
}

#[test]
fn precalc_gives_the_largest_offset_that_needs_no_fixing() {
    let m = channel(&ChannelOptions::default());
    let p = precalc(&m, 1.0, &PrecalcOptions::default());
    let d = p.largest_offset().unwrap();
    assert!((d - 0.4).abs() < 0.02, "{d}");
    assert!(p.overlap_faces >= 20, "{p:?}");
    // Below it: nothing to fix; above it: overlap.
    assert!(build(&m, &options(0.95 * d, None)).is_ok());
    assert!(build(&m, &options(1.2 * d, None)).is_err());
    // The ridge's narrow balls are all at its sharp crest.
    let r = ridge(&RidgeOptions::default());
    let p = precalc(&r, 4.0, &PrecalcOptions::default());
    assert!(p.channel.is_none(), "{p:?}");
    assert!(p.sharp.unwrap().diameter < 2.0);
}

#[test]
fn handler_names_round_trip() {
    for h in
        [OverlapHandler::Deform, OverlapHandler::DynamicOffset, OverlapHandler::Merge, OverlapHandler::Any]
    {
        assert_eq!(h.name().parse::<OverlapHandler>(), Ok(h));
    }
    assert!("smooth".parse::<OverlapHandler>().unwrap_err().contains("deform, dynamicoffset, merge or any"));
}

#[test]
fn none_and_the_handlers_parse_and_the_default_is_any() {
    assert_eq!(parse_choice("none"), Ok(None));
    assert_eq!(parse_choice("Any"), Ok(Some(OverlapHandler::Any)));
    assert!(parse_choice("smooth").is_err());
    assert_eq!(OverlapOptions::default().handler, Some(OverlapHandler::Any));
    assert_eq!(crate::pipeline::ConvertOptions::default().overlap, Some(OverlapHandler::Any));
    // In the URL: "none" or a handler's name; an unknown word lists them (the page's form
    // reads its choices from that).
    let word = |w: &str| {
        toml::from_str::<crate::pipeline::ConvertOptions>(&format!("overlap = \"{w}\"")).map(|o| o.overlap)
    };
    assert_eq!(word("none").unwrap(), None);
    assert_eq!(word("merge").unwrap(), Some(OverlapHandler::Merge));
    let text = toml::to_string(&crate::pipeline::ConvertOptions::default()).unwrap();
    assert!(text.contains("overlap = \"any\""), "{text}");
    let e = word("?").unwrap_err().to_string();
    assert!(e.contains("expected one of `none`, `deform`, `dynamicoffset`, `merge`, `any`"), "{e}");
}

/// Two parallel patches `gap` apart (file units), prisms `offset` deep, at 32 map
/// units per file unit: the prisms reach `offset - gap` into the other patch.
fn patches_reaching(gap: f64, offset: f64) -> Result<Built, SolidError> {
    let v = vec![
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(10.0, 0.0, 0.0),
        DVec3::new(10.0, 10.0, 0.0),
        DVec3::new(0.0, 10.0, 0.0),
        DVec3::new(0.0, 0.0, gap),
        DVec3::new(10.0, 0.0, gap),
        DVec3::new(10.0, 10.0, gap),
        DVec3::new(0.0, 10.0, gap),
    ];
    let m = Mesh::new(v, vec![[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7]]);
    let mut o = options(offset, None);
    o.scale = Some(32.0);
    o.side = crate::solid::SideChoice::Intrude;
    build(&m, &o)
}

#[test]
fn a_penetration_under_the_weld_after_the_scale_is_no_overlap() {
    // The rule: a face must reach more than DEFAULT_TOUCH (0.1 map units, q3map2's
    // weld) into a brush to count. 3 file units apart at 32 units a file unit.
    assert_eq!(OverlapOptions::DEFAULT_TOUCH, 0.1);
    let under = patches_reaching(3.0, 3.0 + 0.09 / 32.0).expect("0.09 map units is within the weld");
    assert_eq!(under.overlap.found_faces, 0);
    let err = patches_reaching(3.0, 3.0 + 0.11 / 32.0).map(|_| ()).unwrap_err();
    let SolidError::Overlap { faces, handler, .. } = &err else { panic!("{err}") };
    assert_eq!((*faces, *handler), (4, None));
    assert!(err.to_string().contains("nothing was written (--overlap none)"), "{err}");
}

#[test]
fn thinning_clears_what_is_left_down_to_under_twice_the_weld() {
    // The channel's wall is 0.4 thick; thinned prisms stop at 1.5 x 0.1 map units.
    let m = channel(&ChannelOptions::default());
    let adj = Adjacency::new(&m);
    let work = Work::new(m, adj, 1.0, 0.25, OverlapOptions::DEFAULT_TOUCH);
    let ex = work.extrude();
    let pairs = work.detect(&ex);
    assert!(!pairs.is_empty());
    assert!((handlers::thin_floor(&work) - 0.15).abs() < 1e-12);
    let (work, ex, left, rounds, shortened, change) =
        handlers::thin_out(work, &ex, &pairs, &OverlapOptions::default());
    assert!(left.is_empty(), "{left:?}");
    assert!(work.detect(&ex).is_empty());
    assert_eq!((rounds, shortened), (1, 16), "{change}");
    assert!(change > 0.0);
    assert!(work.depths.iter().all(|&d| d >= 0.15 - 1e-12));
}
