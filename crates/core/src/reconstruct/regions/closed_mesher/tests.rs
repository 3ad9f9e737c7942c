use super::*;
use crate::demo::{TunnelOptions, tunnel_points};
use crate::reconstruct::regions::{decode_faces, decode_points, encode_faces, encode_points};

fn tunnels(n: usize) -> Vec<DVec3> {
    tunnel_points(&TunnelOptions::with_points(n)).points
}

#[test]
fn the_hull_facets_are_the_whole_tetrahedralizations() {
    let pts = tunnels(3000);
    let dt = delaunay3(&pts, &Delaunay3Options::default()).unwrap();
    let mut whole: Vec<[u32; 3]> = dt
        .hull()
        .into_iter()
        .map(|mut f| {
            f.sort_unstable();
            f
        })
        .collect();
    whole.sort_unstable();
    let facets = hull_facets(&pts).unwrap();
    assert_eq!(facets, whole);
    // The filter leaves out most points.
    assert!(hull_candidates(&pts).len() < pts.len() / 2, "{}", hull_candidates(&pts).len());
}

#[test]
fn the_merged_tetrahedra_rebuild_the_one_piece_tetrahedralization() {
    let pts = tunnels(3000);
    let whole = delaunay3(&pts, &Delaunay3Options::default()).unwrap();
    let mut finite: Vec<[u32; 4]> = whole.finite_tets().map(|t| whole.tets()[t]).collect();
    finite.reverse();
    let again = from_tets(&pts, &finite, Delaunay3Options::default().seed).unwrap();
    assert!(again == whole, "the rebuilt tetrahedralization differs");
}

#[test]
fn tunnels_in_regions_are_the_one_piece_surface() {
    let pts = tunnels(4000);
    let opts = ClosedOptions::default();
    let (whole, whole_report, whole_warnings) = closed(&pts, &opts).unwrap();
    assert_eq!((whole_report.surfaces, whole_report.genus > 0), (1, true), "{whole_report:?}");
    for (max, margin) in [(1000, 4.0), (600, 1.0), (1500, 0.1)] {
        let r = RegionOptions::with_max_points(max).with_margin(margin);
        let (mesh, report, warnings, stats) = closed_in_regions(&pts, &opts, &r).unwrap();
        assert!(stats.leaves >= 4, "{stats:?}");
        assert_eq!(mesh.triangles.len(), whole.triangles.len(), "max {max}, margin {margin}");
        assert!(mesh == whole, "max {max}, margin {margin}: the surfaces differ");
        assert_eq!(report, whole_report);
        assert_eq!(warnings, whole_warnings);
    }
}

#[test]
fn tunnels_through_region_files_are_the_one_piece_surface() {
    // What `points2tss --plan/--region/--merge` do, as bytes: each leaf meshed from its
    // points file alone, widening from the other leaves' files.
    let pts = tunnels(3000);
    let opts = ClosedOptions::default();
    let (whole, _, _) = closed(&pts, &opts).unwrap();
    let plan = closed_plan(&pts, &RegionOptions::with_max_points(700)).unwrap();
    let n = plan.leaves.len();
    assert!(n >= 4);
    let files: Vec<Vec<u8>> =
        (0..n).map(|k| encode_points("p", k, n, &plan.gather(&pts, k, &plan.leaves[k].covered))).collect();
    let mut faces = Vec::new();
    for k in 0..n {
        let own = decode_points(&files[k]).unwrap();
        let cell = plan.leaves[k].cell;
        let (f, _) = mesh_closed_leaf(&plan.frame, plan.leaves[k].covered.clone(), |covered| {
            // Every leaf's own points, from its file.
            let mut cands: Vec<(u32, DVec3, bool)> = own.points.clone();
            for (j, file) in files.iter().enumerate() {
                if j != k {
                    let other = decode_points(file).unwrap();
                    cands.extend(other.points.iter().filter(|p| p.2).map(|p| (p.0, p.1, false)));
                }
            }
            Ok::<_, ReconstructError>(RegionInput::collect(k, cell, covered.to_vec(), &plan.frame, cands))
        })
        .unwrap();
        let bytes = encode_faces("p", n, &f, 0);
        assert!(decode_faces::<3>(&bytes).is_err(), "a tetrahedra file is no faces file");
        faces.push(decode_faces::<4>(&bytes).unwrap().faces);
    }
    let merged = merge(faces, n, pts.len()).unwrap();
    let (mesh, _, _) = closed_from_merged(&pts, merged, &opts).unwrap();
    assert!(mesh == whole, "the surfaces differ");
}

#[test]
fn a_cubic_grid_in_regions_is_the_one_piece_result() {
    // Every cell co-spherical, the hull's faces flat: decided by the perturbation alike.
    let mut pts = Vec::new();
    for k in 0..10 {
        for j in 0..10 {
            for i in 0..10 {
                pts.push(DVec3::new(f64::from(i), f64::from(j), f64::from(k)));
            }
        }
    }
    let opts = ClosedOptions::default();
    let whole = closed(&pts, &opts).unwrap();
    let (mesh, report, warnings, stats) =
        closed_in_regions(&pts, &opts, &RegionOptions::with_max_points(200)).unwrap();
    assert!(stats.leaves >= 4, "{stats:?}");
    assert!(mesh == whole.0);
    assert_eq!((report, warnings), (whole.1, whole.2));
}

#[test]
fn a_flat_sheet_in_regions_is_the_one_piece_error() {
    let pts: Vec<DVec3> = (0..400).map(|i| DVec3::new(f64::from(i % 20), f64::from(i / 20), 5.0)).collect();
    let opts = ClosedOptions::default();
    let e = closed_in_regions(&pts, &opts, &RegionOptions::with_max_points(64)).unwrap_err();
    assert_eq!(e, closed(&pts, &opts).unwrap_err());
}
