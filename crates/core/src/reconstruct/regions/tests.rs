use super::*;
use crate::demo::{PitOptions, pit_points};
use crate::reconstruct::{MaxEdge, plan_delaunay};

/// The whole cloud's faces from `mesher` in one piece, in merge order.
fn whole(points: &[DVec3], mesher: &dyn Mesher) -> Vec<[u32; 3]> {
    let mut boundary = mesher.boundary(points);
    boundary.sort_unstable();
    let frame = Frame::of(mesher.space(), points, boundary.clone());
    let mut t = mesher.mesh(points, &boundary, &frame).unwrap().triangles;
    for x in &mut t {
        let m = (0..3).min_by_key(|&k| x[k]).unwrap_or(0);
        x.rotate_left(m);
    }
    t.sort_unstable();
    t
}

fn opts(max_points: usize, margin: f64) -> RegionOptions {
    RegionOptions { max_points, margin }
}

/// xorshift, for test clouds.
fn rng(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed;
    move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn the_demo_pit_in_regions_is_the_whole_mesh() {
    let pts = pit_points(&PitOptions { grid: 90, ..Default::default() });
    let (whole_mesh, whole_warnings) = terrain(&pts, &TerrainOptions::default()).unwrap();
    for (max, margin) in [(400, 4.0), (1000, 4.0), (3000, 1.0), (2025, 0.05)] {
        let (mesh, stats, warnings) =
            terrain_in_regions(&pts, &TerrainOptions::default(), &opts(max, margin)).unwrap();
        assert!(stats.leaves >= 8100 / max, "{stats:?}");
        assert_eq!(mesh.triangles.len(), whole_mesh.triangles.len(), "max {max}, margin {margin}");
        assert!(mesh == whole_mesh, "max {max}, margin {margin}: the face sets differ");
        assert_eq!(warnings, whole_warnings);
        if margin < 0.1 {
            // A border far too thin: every leaf must widen, and the result is the same.
            assert!(stats.widened > stats.leaves / 2, "{stats:?}");
        }
    }
}

#[test]
fn grids_holes_repeats_and_outliers_in_regions_are_the_whole_mesh() {
    // A regular grid (every cell co-circular), a hole (long triangles across it),
    // repeated plan positions, a straight collinear edge, far outliers.
    let mut pts = Vec::new();
    for j in 0..60 {
        for i in 0..80 {
            let (x, y) = (i as f64, j as f64);
            if (x - 40.0).hypot(y - 30.0) < 12.0 {
                continue;
            }
            pts.push(DVec3::new(x, y, (x * 0.1).sin() + y * 0.05));
        }
    }
    for k in 0..40 {
        let p = pts[k * 97];
        pts.push(DVec3::new(p.x, p.y, p.z + 3.0));
    }
    pts.push(DVec3::new(300.0, 30.0, 0.0));
    pts.push(DVec3::new(-150.0, -90.0, 0.0));
    let (whole_mesh, whole_warnings) = terrain(&pts, &TerrainOptions::default()).unwrap();
    let no_peel = TerrainOptions { max_edge: MaxEdge::None };
    let (whole_hull, _) = terrain(&pts, &no_peel).unwrap();
    assert!(whole_warnings.iter().any(|w| w.to_string().contains("40 points share a plan position")));
    for max in [150, 600, 2000] {
        let (mesh, stats, warnings) =
            terrain_in_regions(&pts, &TerrainOptions::default(), &opts(max, 2.0)).unwrap();
        assert!(mesh == whole_mesh, "max {max}: peeled face sets differ ({stats:?})");
        assert_eq!(warnings, whole_warnings);
        let (mesh, _, _) = terrain_in_regions(&pts, &no_peel, &opts(max, 2.0)).unwrap();
        assert!(mesh == whole_hull, "max {max}: Delaunay face sets differ");
    }
}

#[test]
fn random_clouds_of_uneven_density_in_regions_are_the_whole_mesh() {
    let mut r = rng(99);
    let mut pts = Vec::new();
    for _ in 0..3000 {
        pts.push(DVec3::new(r() * 100.0, r() * 60.0, r()));
    }
    // A dense patch and a ring of sparse points.
    for _ in 0..3000 {
        pts.push(DVec3::new(20.0 + r() * 5.0, 20.0 + r() * 5.0, r()));
    }
    for k in 0..50 {
        let a = k as f64 * 0.1256;
        pts.push(DVec3::new(50.0 + 120.0 * a.cos(), 30.0 + 90.0 * a.sin(), 0.0));
    }
    let want = whole(&pts, &TerrainMesher);
    for max in [100, 700, 2500] {
        let merged =
            mesh_in_regions(&pts, &TerrainMesher, &opts(max, RegionOptions::DEFAULT_MARGIN)).unwrap();
        assert_eq!(merged.triangles.len(), want.len(), "max {max}: {:?}", merged.stats);
        assert!(merged.triangles == want, "max {max}: face sets differ");
    }
}

#[test]
fn one_thread_or_two_give_the_same_faces() {
    let pts = pit_points(&PitOptions { grid: 70, ..Default::default() });
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| mesh_in_regions(&pts, &TerrainMesher, &opts(300, 3.0)).unwrap())
    };
    assert_eq!(run(1), run(2));
}

/// A 3D mesher for the test: the plan-view Delaunay of the points' own plane (a steep
/// tilted plane, points a little off it), with each face's witness the ball holding
/// its empty circle's cylinder within the plane's thickness. Split in space, the z axis
/// is the longest, so the k-d tree cuts across z.
struct TiltedPlane {
    thickness: f64,
}

impl TiltedPlane {
    const U: DVec3 = DVec3::new(0.316_227_766_016_838, 0.0, 0.948_683_298_050_514);
    fn local(&self, p: DVec3) -> DVec3 {
        DVec3::new(p.dot(Self::U), p.y, 0.0)
    }
}

impl Mesher for TiltedPlane {
    fn space(&self) -> Space {
        Space::Volume
    }
    fn boundary(&self, points: &[DVec3]) -> Vec<[u32; 2]> {
        let local: Vec<DVec3> = points.iter().map(|p| self.local(*p)).collect();
        plan_hull(&local)
    }
    fn mesh(
        &self,
        points: &[DVec3],
        boundary: &[[u32; 2]],
        frame: &Frame,
    ) -> Result<Meshed, ReconstructError> {
        let local: Vec<DVec3> = points.iter().map(|p| self.local(*p)).collect();
        // The frame in the plane's own coordinates.
        let corners = frame.corners.iter().map(|&(i, p)| (i, self.local(p))).collect();
        let flat = Frame::new(Space::Plan, frame.bounds, frame.boundary.clone(), frame.points, corners);
        let mut m = TerrainMesher.mesh(&local, boundary, &flat)?;
        let t = self.thickness;
        for w in &mut m.witnesses {
            *w = match *w {
                Witness::Ball { centre, radius } => {
                    Witness::ball(Self::U * centre.x + DVec3::Y * centre.y, (radius * radius + t * t).sqrt())
                }
                Witness::Box(b) => {
                    let mut out = Aabb::EMPTY;
                    for (u, v) in
                        [(b.min.x, b.min.y), (b.max.x, b.min.y), (b.min.x, b.max.y), (b.max.x, b.max.y)]
                    {
                        out.extend(Self::U * u + DVec3::Y * v);
                    }
                    Witness::Box(Aabb { min: out.min - DVec3::splat(t), max: out.max + DVec3::splat(t) })
                }
            };
        }
        Ok(m)
    }
}

#[test]
fn a_mesher_in_space_is_split_across_z_and_gives_the_whole_mesh() {
    let mut r = rng(5);
    let normal = DVec3::new(-0.948_683_298_050_514, 0.0, 0.316_227_766_016_838);
    let thickness = 0.01;
    let pts: Vec<DVec3> = (0..4000)
        .map(|_| {
            let (u, v) = (r() * 60.0, r() * 20.0);
            TiltedPlane::U * u + DVec3::Y * v + normal * ((r() - 0.5) * thickness)
        })
        .collect();
    let mesher = TiltedPlane { thickness };
    let want = whole(&pts, &mesher);
    let plan = Plan::new(&pts, &mesher, &opts(300, 4.0));
    assert!(plan.leaves.iter().any(|l| l.cell.min.z.is_finite() && l.cell.min.z > plan.frame.bounds.min.z));
    for max in [300, 1000] {
        let merged = mesh_in_regions(&pts, &mesher, &opts(max, 4.0)).unwrap();
        assert!(merged.triangles == want, "max {max}: face sets differ ({:?})", merged.stats);
    }
}

#[test]
fn merge_refuses_missing_repeated_unknown_and_conflicting_leaves() {
    let face = |leaf: usize, t: [u32; 3]| RegionFaces { leaf, triangles: vec![t], ..RegionFaces::default() };
    assert_eq!(merge(vec![face(0, [0, 1, 2])], 2, 3), Err(MergeError::Missing(1)));
    assert_eq!(merge(vec![face(0, [0, 1, 2]), face(0, [0, 1, 2])], 2, 3), Err(MergeError::Repeated(0)));
    assert_eq!(merge(vec![face(5, [0, 1, 2])], 2, 3), Err(MergeError::Unknown { leaf: 5, leaves: 2 }));
    assert_eq!(
        merge(vec![face(0, [0, 1, 9]), face(1, [0, 1, 2])], 2, 3),
        Err(MergeError::PointOutOfRange { leaf: 0, point: 9, points: 3 })
    );
    assert_eq!(merge(vec![face(0, [0, 1, 2]), face(1, [0, 1, 2])], 2, 3), Err(MergeError::Conflict(0, 1, 0)));
    assert_eq!(merge(vec![face(0, [0, 1, 2]), face(1, [0, 2, 3])], 2, 4), Err(MergeError::Conflict(0, 1, 0)));
    assert_eq!(merge(vec![face(0, [1, 0, 2]), face(1, [3, 4, 5])], 2, 6), Err(MergeError::Unsorted(0)));
    let twice = RegionFaces { leaf: 1, triangles: vec![[3, 4, 5], [3, 4, 5]], ..RegionFaces::default() };
    assert_eq!(merge(vec![face(0, [0, 1, 2]), twice], 2, 6), Err(MergeError::RepeatedFace(1, vec![3, 4, 5])));
    let ok = merge(vec![face(1, [1, 2, 3]), face(0, [0, 1, 2])], 2, 4).unwrap();
    assert_eq!(ok.triangles, vec![[0, 1, 2], [1, 2, 3]]);
}

#[test]
fn region_files_round_trip_and_refuse_damage() {
    let pts = pit_points(&PitOptions { grid: 30, ..Default::default() });
    let plan = Plan::new(&pts, &TerrainMesher, &opts(200, 3.0));
    let k = 2;
    let input = plan.gather(&pts, k, &plan.leaves[k].covered);
    let n = plan.leaves.len();
    let bytes = encode_points("00ff", k, n, &input);
    let back = decode_points(&bytes).unwrap();
    assert_eq!((back.region, back.regions, back.plan.as_str()), (k, n, "00ff"));
    assert_eq!(back.input(input.cell, input.covered.clone()), input);
    // Cut short, damaged, not such a file.
    assert!(matches!(decode_points(&bytes[..bytes.len() - 5]), Err(RegionFileError::Truncated { .. })));
    let mut bad = bytes.clone();
    let last = bad.len() - 3;
    bad[last] ^= 1;
    assert_eq!(decode_points(&bad), Err(RegionFileError::Damaged));
    assert!(matches!(
        decode_points(b"ply\nformat ascii 1.0\nend_header\n"),
        Err(RegionFileError::NotRegionFile { .. })
    ));
    assert!(matches!(decode_points(b"hello"), Err(RegionFileError::NotRegionFile { .. })));

    let (faces, _) = mesh_leaf(&plan.frame, &TerrainMesher, input.covered.clone(), |c| {
        Ok::<_, ReconstructError>(plan.gather(&pts, k, c))
    })
    .unwrap();
    assert!(!faces.triangles.is_empty());
    let bytes = encode_faces("00ff", n, &faces, 1);
    let back = decode_faces::<3>(&bytes).unwrap();
    assert_eq!((back.plan.as_str(), back.regions, back.widenings), ("00ff", n, 1));
    assert_eq!(
        (back.faces.leaf, &back.faces.triangles, back.faces.border),
        (k, &faces.triangles, faces.border)
    );
    assert!(matches!(decode_faces::<3>(&bytes[..bytes.len() - 1]), Err(RegionFileError::Truncated { .. })));
    assert!(matches!(decode_faces::<3>(&bytes[1..]), Err(RegionFileError::NotRegionFile { .. })));
}

#[test]
fn the_manifest_keeps_boxes_with_infinite_sides() {
    let pts = pit_points(&PitOptions { grid: 30, ..Default::default() });
    let plan = Plan::new(&pts, &TerrainMesher, &opts(200, 3.0));
    let about = About {
        id: "1".into(),
        method: "terrain".into(),
        settings: Default::default(),
        input: "pit.xyz".into(),
        origin: DVec3::new(1.0, 2.0, 3.0),
        duplicates_removed: 0,
    };
    let m = Manifest::new(&plan, about, &[]);
    assert_eq!(m.regions.len(), plan.leaves.len());
    assert_eq!(m.frame(), plan.frame);
    for k in 0..plan.leaves.len() {
        assert_eq!(m.cell(k), plan.leaves[k].cell);
        assert_eq!(m.covered(k), plan.leaves[k].covered);
        // Plan-view leaves are columns.
        assert_eq!(m.regions[k].cell[0][2], None);
    }
    assert_eq!(m.regions_meeting(&plan.leaves[0].covered[0]).first(), Some(&0));
}

#[test]
fn regions_parse_and_resolve() {
    assert_eq!("auto".parse::<Regions>(), Ok(Regions::Auto));
    assert_eq!("off".parse::<Regions>(), Ok(Regions::Off));
    assert_eq!("100000".parse::<Regions>(), Ok(Regions::MaxPoints(100_000)));
    assert!("10".parse::<Regions>().is_err());
    assert!("lots".parse::<Regions>().is_err());
    assert_eq!(Regions::MaxPoints(5000).to_string(), "5000");
    assert_eq!(Regions::Auto.resolve(1000), None);
    assert_eq!(Regions::Auto.resolve(Regions::AUTO_MIN_POINTS), Some(RegionOptions::default()));
    assert_eq!(Regions::MaxPoints(5000).resolve(5000), None);
    assert_eq!(Regions::MaxPoints(5000).resolve(5001).map(|o| o.max_points), Some(5000));
}

#[test]
fn a_tiny_cloud_or_a_line_in_regions_fails_like_the_whole() {
    let line: Vec<DVec3> = (0..500).map(|i| DVec3::new(i as f64, 2.0 * i as f64, 0.0)).collect();
    let whole = terrain(&line, &TerrainOptions::default()).unwrap_err();
    let split = terrain_in_regions(&line, &TerrainOptions::default(), &opts(64, 2.0)).unwrap_err();
    assert_eq!(whole, split);
    let dt = plan_delaunay(&line).unwrap();
    assert!(dt.triangles.is_empty());
}

#[test]
fn long_hull_edges_across_many_leaves_need_no_wider_border() {
    // Clouds whose hull is a few long edges (a rectangle or a triangle given by its
    // corners only, dense inside): the flat triangles along an edge reach along all of
    // it, past leaves that hold neither end. The thin strip along every hull edge that
    // crosses a leaf's border covers them, so almost no leaf widens.
    let mut r = rng(11);
    let mut rectangle = vec![
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(90.0, 0.0, 0.0),
        DVec3::new(90.0, 40.0, 0.0),
        DVec3::new(0.0, 40.0, 0.0),
    ];
    rectangle.extend((0..3000).map(|_| DVec3::new(r() * 90.0, r() * 40.0, r())));
    let c = [(0.0, 0.0), (100.0, 7.0), (45.0, 60.0)];
    let mut triangle: Vec<DVec3> = c.iter().map(|p| DVec3::new(p.0, p.1, 0.0)).collect();
    triangle.extend((0..3000).map(|_| {
        let (mut a, mut b) = (r(), r());
        if a + b > 1.0 {
            (a, b) = (1.0 - a, 1.0 - b);
        }
        let (x, y) = (a * c[1].0 + b * c[2].0, a * c[1].1 + b * c[2].1);
        DVec3::new(x, y, r())
    }));
    for (name, pts) in [("rectangle", rectangle), ("triangle", triangle)] {
        assert_eq!(plan_hull(&pts).len(), 4 - usize::from(name == "triangle"), "{name}");
        let want = whole(&pts, &TerrainMesher);
        for max in [64, 200] {
            let merged =
                mesh_in_regions(&pts, &TerrainMesher, &opts(max, RegionOptions::DEFAULT_MARGIN)).unwrap();
            assert!(merged.triangles == want, "{name}, max {max}: face sets differ ({:?})", merged.stats);
            assert!(merged.stats.leaves >= 3000 / max, "{name}: {:?}", merged.stats);
            assert!(
                merged.stats.widened * 20 <= merged.stats.leaves,
                "{name}, max {max}: {:?}",
                merged.stats
            );
        }
    }
}
