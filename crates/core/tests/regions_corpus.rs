//! k-d regions (thesis 2.4) on the real corpus in ../shared/data (read in place): the
//! terrain meshed in regions is the unsplit terrain, face for face, at many leaf sizes
//! and borders. Each case says plainly on stderr when it skips because the folder is
//! absent.

#![allow(clippy::unwrap_used)] // test helpers: a failure should stop the test

use quarry_core::cloud::{CombineOptions, combine};
use quarry_core::read::{ReadOptions, read};
use quarry_core::reconstruct::regions::{RegionOptions, terrain_in_regions};
use quarry_core::reconstruct::{TerrainOptions, terrain};
use std::path::PathBuf;

fn points(rel: &str) -> Option<Vec<quarry_core::DVec3>> {
    let path = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data")).join(rel);
    let Ok(bytes) = std::fs::read(&path) else {
        eprintln!("skipped: ../shared/data is absent ({} not found)", path.display());
        return None;
    };
    let survey = read(rel, &bytes, &ReadOptions::default()).unwrap();
    Some(combine(&[survey], &CombineOptions::default()).points)
}

/// `rel` meshed whole has `faces` faces; in regions of each size and border it has the
/// same faces in the same order, in at least `points / max` leaves.
fn same_in_regions(rel: &str, faces: usize, sizes: &[usize], margins: &[f64]) {
    let Some(pts) = points(rel) else { return };
    let opts = TerrainOptions::default();
    let (whole, warnings) = terrain(&pts, &opts).unwrap();
    assert_eq!(whole.triangles.len(), faces, "{rel}");
    for &max in sizes {
        for &margin in margins {
            let r = RegionOptions::with_max_points(max).with_margin(margin);
            let (split, stats, w) = terrain_in_regions(&pts, &opts, &r).unwrap();
            assert!(stats.leaves >= pts.len() / max, "{rel}, max {max}: {stats:?}");
            assert!(split == whole, "{rel}, max {max}, margin {margin}: the face sets differ ({stats:?})");
            assert_eq!(w, warnings, "{rel}, max {max}");
        }
    }
}

#[test]
fn the_kirra_pit_scan_in_regions_is_the_whole_mesh() {
    // 78,690 points, from 308 leaves of 256 points to 4 of 20,000.
    same_in_regions("points/kirra_pit_cloud_semicolon.xyz", 155_339, &[256, 2000, 20_000], &[4.0]);
    same_in_regions("points/kirra_pit_cloud_semicolon.xyz", 155_339, &[5000], &[0.5]);
}

#[test]
fn the_pit_shell_contours_grid_and_blast_holes_in_regions_are_the_whole_mesh() {
    let (sizes, margins) = (&[64, 100, 150][..], &[1.0, 4.0][..]);
    same_in_regions("dxf/kirra_pitshell_3dface_r2000.dxf", 504, sizes, margins);
    same_in_regions("mesh/kirra_pitshell_cloudcompare.obj", 504, sizes, margins);
    same_in_regions("dxf/kirra_pitshell_contours_r12.dxf", 390, sizes, margins);
    // A regular 20 x 20 grid: every cell co-circular.
    same_in_regions("points/pdal_gdal_grid_terrain.xyz", 722, sizes, margins);
    same_in_regions("dxf/kirra_holes_3dpolyline_r12_duphandles.dxf", 726, sizes, margins);
    // Read as Surpac strings (string 511, 22 blast-hole rows).
    same_in_regions("surpac/test310text.str", 502, sizes, margins);
}
