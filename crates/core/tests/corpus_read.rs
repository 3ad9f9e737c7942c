//! The readers against real third-party files in `../shared/data` (known answers from
//! its README, cross-checked with ezdxf 1.4.5 and numpy), and a seeded robustness run:
//! hundreds of mutated inputs per file must give `Ok` or `Err`, never a panic or a hang.
//!
//! When the corpus folder is absent each corpus test says so on stderr and passes.

#![allow(clippy::unwrap_used)] // tests may unwrap what they built

use std::collections::HashMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use quarry_core::read::{self, Format, ReadOptions, dxf, obj, ply, points, stl};
use quarry_core::{DVec3, Survey};

mod common;

use common::mutate::{Rng, mutate};

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data");

/// The corpus file `rel` (e.g. `dxf/x.dxf`), or `None` (after saying so) when the
/// corpus folder is absent.
fn data(rel: &str) -> Option<(String, Vec<u8>)> {
    let root = Path::new(DATA);
    if !root.is_dir() {
        eprintln!("skipped: ../shared/data is absent");
        return None;
    }
    let path = root.join(rel);
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or(rel).to_string();
    Some((name, bytes))
}

fn read_ok(rel: &str) -> Option<Survey> {
    let (name, bytes) = data(rel)?;
    match read::read(&name, &bytes, &ReadOptions::default()) {
        Ok(s) => Some(s),
        Err(e) => panic!("{e}"),
    }
}

fn area(s: &Survey) -> f64 {
    s.triangles
        .iter()
        .map(|t| {
            let v = |i: u32| s.vertices[i as usize];
            0.5 * (v(t[1]) - v(t[0])).cross(v(t[2]) - v(t[0])).length()
        })
        .sum()
}

/// Signed volume of a closed mesh (positive when counter-clockwise seen from outside).
fn volume(s: &Survey) -> f64 {
    s.triangles
        .iter()
        .map(|t| {
            let v = |i: u32| s.vertices[i as usize];
            v(t[0]).dot(v(t[1]).cross(v(t[2]))) / 6.0
        })
        .sum()
}

/// Directed edges used more than once and undirected edges not used exactly twice.
fn edge_defects(s: &Survey) -> (usize, usize) {
    let mut directed: HashMap<(u32, u32), usize> = HashMap::new();
    for t in &s.triangles {
        for k in 0..3 {
            *directed.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
        }
    }
    let repeated = directed.values().filter(|&&n| n > 1).count();
    let open = directed.keys().filter(|&&(a, b)| !directed.contains_key(&(b, a))).count();
    (repeated, open)
}

fn bounds(v: &[DVec3]) -> (DVec3, DVec3) {
    v.iter().fold((DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)), |(lo, hi), p| {
        (lo.min(*p), hi.max(*p))
    })
}

fn within(value: f64, want: f64, rel: f64) -> bool {
    (value - want).abs() <= rel * want.abs()
}

fn warned(s: &Survey, needle: &str) -> bool {
    s.warnings.iter().any(|w| w.message.contains(needle))
}

// ---------------------------------------------------------------- DXF

#[test]
fn kirra_pitshell_3dface_r2000() {
    let Some(s) = read_ok("dxf/kirra_pitshell_3dface_r2000.dxf") else {
        return;
    };
    assert_eq!(s.triangles.len(), 489);
    assert_eq!(s.counts.faces, 489);
    assert_eq!(s.vertices.len(), 264, "exactly equal corners are merged");
    let a = area(&s);
    assert!(within(a, 273_702.0, 0.001), "area {a}");
    let (lo, hi) = bounds(&s.vertices);
    assert!(lo.z >= 225.9 && hi.z <= 274.1, "z {} .. {}", lo.z, hi.z);
    assert!(lo.x > 4.7e5 && lo.y > 6.77e6, "real UTM coordinates kept in f64");
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
}

#[test]
fn jscad_sphere_r12_3dface() {
    let Some(s) = read_ok("dxf/jscad_sphere_r12_3dface.dxf") else {
        return;
    };
    // The file holds 120 3DFACEs, every one a triangle (4th corner = 3rd).
    assert_eq!(s.counts.faces, 120);
    assert_eq!(s.triangles.len(), 120);
    assert_eq!(s.vertices.len(), 62);
    assert_eq!(edge_defects(&s), (0, 0), "a closed sphere with consistent winding");
    // A coarse polyhedron inside the sphere: 0.891 of 4/3 pi 10^3 (numpy on ezdxf's
    // corners gives the same 3732.0508).
    let sphere = 4.0 / 3.0 * std::f64::consts::PI * 1000.0;
    let vol = volume(&s).abs();
    assert!(within(vol, 3732.050782306133, 1e-9) && vol < sphere, "volume {vol} vs {sphere}");
}

#[test]
fn jscad_pyramid_polygon_meshes() {
    let Some(s) = read_ok("dxf/jscad_pyramid-base_polygonmesh_r2000.dxf") else {
        return;
    };
    // 60 POLYLINE polygon meshes of M x N = 6 x 3: 18 vertices and 5 x 2 quads each.
    assert_eq!(s.vertices.len(), 1080);
    assert_eq!(s.counts.faces, 600);
    // 1200 triangles, of which 480 have zero area (collapsed grid rows; ezdxf agrees).
    assert_eq!(s.triangles.len(), 720);
    assert!(warned(&s, "(480 times"), "{:?}", s.warnings);
    assert!(within(area(&s), 22_081_527.529, 1e-9), "area {}", area(&s));
}

#[test]
fn ezdxf_uncommon_mesh_polyface_r2018() {
    let Some(s) = read_ok("dxf/ezdxf_uncommon_mesh_polyface_r2018.dxf") else {
        return;
    };
    // MESH 56 v / 54 quads, POLYFACE 8 v / 3 quads, POLYFACE 8 v / 0 faces.
    assert_eq!(s.counts.faces, 54 + 3);
    assert_eq!(s.triangles.len(), 108 + 6);
    assert_eq!(s.counts.points, 6);
    let skipped = &s.warnings[0].message;
    for kind in ["3DSOLID", "RAY", "XLINE", "MULTILEADER", "13 DIMENSION", "19 MTEXT"] {
        assert!(skipped.contains(kind), "{kind} missing in {skipped}");
    }
    assert!(
        warned(&s, "skipped 3 curves (1 SPLINE, 1 CIRCLE, 1 ARC): give a chord tolerance"),
        "{:?}",
        s.warnings
    );
    assert_eq!(s.counts.curves, 3);
    // With a chord tolerance the spline becomes points.
    let (name, bytes) = data("dxf/ezdxf_uncommon_mesh_polyface_r2018.dxf").unwrap();
    let mut o = ReadOptions::default();
    o.chord = Some(0.01);
    let c = read::read(&name, &bytes, &o).unwrap();
    assert!(!warned(&c, "curve"));
    // ezdxf 1.4.5's flattening(0.01) of the same curves: the SPLINE runs from
    // (26.24452338423296, 52.12407284762216) to (28.569773167589197, 57.50420326482517);
    // the ARC from (68.11342579170096, 51.14722058669589) to (63.13537936201241, 57.093297216864215).
    let new: Vec<DVec3> = c.vertices.iter().filter(|v| !s.vertices.contains(v)).copied().collect();
    for want in [
        DVec3::new(26.24452338423296, 52.12407284762216, 0.0),
        DVec3::new(28.569773167589197, 57.50420326482517, 0.0),
        DVec3::new(68.11342579170096, 51.14722058669589, 0.0),
        DVec3::new(63.13537936201241, 57.093297216864215, 0.0),
        DVec3::new(49.65942820059196, 54.16002082875706, 0.0),
    ] {
        assert!(new.iter().any(|v| (*v - want).length() < 1e-9), "no curve point at {want}");
    }
    eprintln!("curve points at chord 0.01: {} (ezdxf: 109 + 40 + 14)", new.len());
    assert!(new.len() > 100 && new.len() < 400, "{}", new.len());
    assert!(warned(&s, "paper space"));
    // The MESH's own 56 vertices come first among the mesh vertices, in file order;
    // every triangle indexes a vertex that exists.
    assert!(s.triangles.iter().flatten().all(|&i| (i as usize) < s.vertices.len()));
    // The INSERT of DATE_BLOCK (a 4-vertex LWPOLYLINE, an ATTDEF) is expanded.
    let want = DVec3::new(53.144127736473244, 45.75947299105849, 0.0);
    assert!(s.vertices.iter().any(|v| (*v - want).length() < 1e-9), "DATE_BLOCK corner missing");
}

#[test]
fn ezdxf_3dface_r2018() {
    let Some(s) = read_ok("dxf/ezdxf_3dface_r2018.dxf") else {
        return;
    };
    // 44 3DFACEs in model space: 8 triangles and 36 quads = 80 triangles, 30 of zero
    // area. The 2 faces inside block A$Cbfa36cea are reached by no INSERT (the file
    // has none), so they are not model-space geometry.
    assert_eq!(s.counts.faces, 44);
    assert_eq!(s.triangles.len(), 50);
    assert!(within(area(&s), 1_853_203.186, 1e-6), "area {}", area(&s));
    assert_eq!(s.counts.skipped, 22, "6 TEXT + 16 MTEXT");
    assert_eq!(s.counts.segments, 20, "5 LWPOLYLINE");
}

#[test]
fn ezdxf_minimal_r10_3dface() {
    let Some(s) = read_ok("dxf/ezdxf_minimal_r10_3dface.dxf") else {
        return;
    };
    assert_eq!(s.counts.faces, 2);
    assert_eq!(s.triangles.len(), 3, "a triangle and a quad");
    assert_eq!(s.counts.segments, 1);
    assert!(within(area(&s), 1.5, 1e-12));
}

#[test]
fn ezdxf_bin_dxf_r12_one_byte_codes() {
    let Some(s) = read_ok("dxf/ezdxf_bin_dxf_r12.dxf") else {
        return;
    };
    assert_eq!(s.counts.segments, 3);
    assert_eq!(s.vertices.len(), 6);
    let starts = [
        DVec3::new(335.7175512218761, 383.1616235910567, 0.0),
        DVec3::new(533.2468418052385, 304.2703520470918, 0.0),
        DVec3::new(595.8780802828901, 439.7706275997033, 0.0),
    ];
    for (k, p) in starts.iter().enumerate() {
        assert_eq!(s.vertices[2 * k], *p);
    }
}

#[test]
fn ezdxf_bin_dxf_r2000_two_byte_codes() {
    let Some(s) = read_ok("dxf/ezdxf_bin_dxf_r2000.dxf") else {
        return;
    };
    assert!(s.vertices.is_empty());
    assert_eq!(s.counts.skipped, 1);
    assert!(warned(&s, "skipped 1 TEXT"));
}

#[test]
fn dxfrs_diamond_headerless_binary() {
    let Some(s) = read_ok("dxf/dxfrs_diamond-bin.dxf") else {
        return;
    };
    assert_eq!(s.counts.segments, 12);
    assert_eq!(s.vertices.len(), 24);
    assert_eq!(s.vertices[0], DVec3::new(45.0, 45.0, 0.0));
    assert_eq!(s.vertices[1], DVec3::new(45.0, -45.0, 0.0));
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
}

#[test]
fn ezdxf_leica_disto_points() {
    let Some(s) = read_ok("dxf/ezdxf_Leica_Disto_S910_r12_points.dxf") else {
        return;
    };
    assert_eq!(s.counts.points, 11);
    assert_eq!(s.counts.segments, 10);
    assert_eq!(s.counts.skipped, 11);
    assert_eq!(s.vertices.len(), 11 + 20);
    assert_eq!(s.vertices[0], DVec3::new(0.0, 0.0, -1.078038));
}

#[test]
fn ezdxf_cc_dxflib_3d_polyline() {
    let Some(s) = read_ok("dxf/ezdxf_cc_dxflib_r12.dxf") else {
        return;
    };
    assert_eq!(s.vertices.len(), 5);
    assert_eq!(s.counts.segments, 4);
    assert_eq!(s.vertices[1], DVec3::new(0.3028616905212402, -1.579_475_760_459_9, 0.4912891387939453));
}

#[test]
fn kirra_holes_duplicate_handles() {
    let Some(s) = read_ok("dxf/kirra_holes_3dpolyline_r12_duphandles.dxf") else {
        return;
    };
    // 324 3D POLYLINEs of 3 vertices each.
    assert_eq!(s.vertices.len(), 972);
    assert_eq!(s.counts.segments, 648);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
}

#[test]
fn kirra_pitshell_contours_2d_polylines() {
    let Some(s) = read_ok("dxf/kirra_pitshell_contours_r12.dxf") else {
        return;
    };
    // 13 2D POLYLINEs (10 closed) with 299 vertices; 4 TEXT skipped.
    assert_eq!(s.vertices.len(), 299);
    assert_eq!(s.counts.segments, 295);
    assert_eq!(s.counts.skipped, 4);
    let (lo, hi) = bounds(&s.vertices);
    assert_eq!((lo.z, hi.z), (238.0, 274.0), "contour heights kept");
    let (shell_lo, shell_hi) =
        read_ok("dxf/kirra_pitshell_3dface_r2000.dxf").map(|s| bounds(&s.vertices)).unwrap_or((lo, hi));
    assert!(lo.x > shell_lo.x - 100.0 && hi.x < shell_hi.x + 100.0, "same footprint as the shell");
}

#[test]
fn jscad_malformed_lwpolyline() {
    let Some(s) = read_ok("dxf/jscad_circle10_malformed_lwpolyline.dxf") else {
        return;
    };
    assert_eq!(s.vertices.len(), 33);
    assert!(s.vertices.iter().all(|v| (v.length() - 10.0).abs() < 1e-9), "a circle of radius 10");
    assert!(warned(&s, "'AcDbPolyline' subclass marker"));
}

// ---------------------------------------------------------------- points, meshes

#[test]
fn kirra_pit_cloud_semicolon() {
    let Some((name, bytes)) = data("points/kirra_pit_cloud_semicolon.xyz") else {
        return;
    };
    let mut best = Duration::MAX;
    let mut s = Survey::default();
    for _ in 0..5 {
        let t = Instant::now();
        s = read::read(&name, &bytes, &ReadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        best = best.min(t.elapsed());
    }
    eprintln!("{name}: {} points in {best:?} (best of 5)", s.vertices.len());
    assert_eq!(s.vertices.len(), 78_690);
    assert_eq!(s.counts.points, 78_690);
    let (lo, hi) = bounds(&s.vertices);
    assert!(lo.x >= 477_790.0 && hi.x <= 478_154.0, "x {} .. {}", lo.x, hi.x);
    assert!(lo.y >= 6_771_620.0 && hi.y <= 6_771_774.0, "y {} .. {}", lo.y, hi.y);
    assert!(lo.z >= 155.0 && hi.z <= 298.0, "z {} .. {}", lo.z, hi.z);
    assert_eq!(s.vertices[0], DVec3::new(477791.06843567, 6771773.94158936, 297.07928467));
    assert!(s.warnings.is_empty());
}

#[test]
fn pdal_gdal_grid_terrain() {
    let Some(s) = read_ok("points/pdal_gdal_grid_terrain.xyz") else {
        return;
    };
    assert_eq!(s.vertices.len(), 400);
    assert_eq!(s.vertices[1].x - s.vertices[0].x, 60.0);
    let (lo, hi) = bounds(&s.vertices);
    assert_eq!((hi.x - lo.x, hi.y - lo.y), (19.0 * 60.0, 19.0 * 60.0));
}

// ---------------------------------------------------------------- LAS, LAZ

fn las_bounds_check(s: &Survey, n: usize) {
    assert_eq!(s.vertices.len(), n, "{}", s.name);
    assert_eq!(s.counts.points, n);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
}

#[test]
fn pdal_las_1_2_point_format_3() {
    let Some(s) = read_ok("points/pdal_1.2-with-color.las") else {
        return;
    };
    las_bounds_check(&s, 1065);
    // laspy 2.7: the first point is (637012.24, 849028.31, 431.66) in the header's
    // scale (0.01) and offset.
    assert_eq!(s.vertices[0], DVec3::new(637012.24, 849028.31, 431.66));
    let (lo, hi) = bounds(&s.vertices);
    assert!(lo.x >= 635619.85 && hi.x <= 638982.55 && lo.y >= 848899.70 && hi.y <= 853535.43, "{lo} {hi}");
}

#[test]
fn pdal_laz_decompresses_to_the_same_points() {
    let (Some(las), Some(laz)) =
        (read_ok("points/pdal_1.2-with-color.las"), read_ok("points/pdal_simple.laz"))
    else {
        return;
    };
    las_bounds_check(&laz, 1065);
    assert_eq!(laz.vertices, las.vertices, "LAZ and LAS give the same coordinates, bit for bit");
}

#[test]
fn pdal_4_6_crop_terrain() {
    let Some(s) = read_ok("points/pdal_4_6_crop.las") else {
        return;
    };
    las_bounds_check(&s, 23_875);
    let (lo, hi) = bounds(&s.vertices);
    assert!(lo.x >= 1_639_600.0 && hi.x <= 1_639_800.0, "x {} .. {}", lo.x, hi.x);
    assert!(lo.y >= 1_454_500.0 && hi.y <= 1_454_700.0, "y {} .. {}", lo.y, hi.y);
    // The README's 7078-7140 rounded: 7077.92 .. 7139.70.
    assert!(lo.z.round() == 7078.0 && hi.z.round() == 7140.0, "z {} .. {}", lo.z, hi.z);
    // Ground only keeps class 2.
    let (name, bytes) = data("points/pdal_4_6_crop.las").unwrap();
    let mut o = ReadOptions::default();
    o.classes = read::Classes::Ground;
    let g = read::read(&name, &bytes, &o).unwrap();
    assert!(g.vertices.len() < s.vertices.len() && !g.vertices.is_empty(), "{} ground", g.vertices.len());
    assert_eq!(g.vertices.len() + g.counts.left_out, 23_875);
    o.classes = read::Classes::All;
    o.thin = 10;
    let t = read::read(&name, &bytes, &o).unwrap();
    assert_eq!(t.vertices.len(), 2388);
    assert_eq!(t.vertices[1], s.vertices[10]);
}

#[test]
fn pdal_las_1_4_point_formats_6_and_7() {
    if let Some(s) = read_ok("points/pdal_test1_4_pf6.las") {
        las_bounds_check(&s, 1000);
    }
    // Its legacy 32-bit count is 0: only the 1.4 count holds the number.
    if let Some(s) = read_ok("points/pdal_autzen_bmx_2010_pf7.las") {
        las_bounds_check(&s, 829);
    }
}

// ---------------------------------------------------------------- Surpac

#[test]
fn surpac_text_and_binary_strings_agree() {
    let (Some(t), Some(b)) = (read_ok("surpac/test310text.str"), read_ok("surpac/test310binary.str")) else {
        return;
    };
    // 417 points of string 511 in 21 strings (the README's 22 counts the END record
    // with the 21 segment ends).
    assert_eq!(t.vertices.len(), 417);
    assert_eq!(t.counts.polylines + t.counts.points, 21);
    assert_eq!(b.vertices, t.vertices);
    assert_eq!(b.counts, t.counts);
    // Northing before easting: x is the easting (~4.78e5), y the northing (~6.77e6).
    assert_eq!(t.vertices[0], DVec3::new(478337.755, 6772122.145, 310.0));
    assert!(t.vertices.iter().all(|v| v.z == 310.0));
    assert!(t.warnings.is_empty(), "{:?}", t.warnings);
}

#[test]
fn surpac_binary_dtm_with_its_string_file() {
    let (Some((dn, db)), Some((sn, sb))) =
        (data("surpac/mka_pd_stg4_202406_v1.dtm"), data("surpac/mka_pd_stg4_202406_v1.str"))
    else {
        return;
    };
    let alone = read::read(&sn, &sb, &ReadOptions::default()).unwrap();
    assert_eq!(alone.vertices.len(), 12_677);
    let e = read::read(&dn, &db, &ReadOptions::default()).unwrap_err();
    assert!(e.message.contains("'mka_pd_stg4_202406_v1.str'"), "{e}");
    let set = read::read_set(&[(&dn, &db), (&sn, &sb)], &ReadOptions::default()).unwrap();
    assert_eq!(set.len(), 1, "the string file is read with its DTM, not again alone");
    let s = &set[0].1;
    assert_eq!(s.counts.faces, 18_528);
    assert_eq!(s.triangles.len(), 18_528);
    assert_eq!(s.vertices.len(), 12_677);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    // Every triangle counter-clockwise seen from above (x east, y north): a pit
    // surface whose faces look up.
    let plan: Vec<f64> = s
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| s.vertices[i as usize]);
            (b - a).x * (c - a).y - (b - a).y * (c - a).x
        })
        .collect();
    assert!(plan.iter().all(|&a| a > 0.0));
    let plan_area: f64 = plan.iter().sum::<f64>() / 2.0;
    assert!(within(plan_area, 1_193_020.075, 1e-6), "plan area {plan_area}");
    assert!(within(area(s), 1_519_248.354, 1e-6), "area {}", area(s));
    let (lo, hi) = bounds(&s.vertices);
    assert!(lo.x > 477_581.0 && hi.x < 478_657.0 && lo.y > 6_770_716.0 && hi.y < 6_772_554.0, "{lo} {hi}");
}

#[test]
fn kirra_pitshell_cloudcompare_obj() {
    let Some(s) = read_ok("mesh/kirra_pitshell_cloudcompare.obj") else {
        return;
    };
    assert_eq!(s.vertices.len(), 264);
    assert_eq!(s.triangles.len(), 489);
    let a = area(&s);
    assert!(within(a, 273_702.0, 0.001), "area {a}");
    // The same shell as the 3DFACE file.
    if let Some(d) = read_ok("dxf/kirra_pitshell_3dface_r2000.dxf") {
        assert!(within(a, area(&d), 1e-6), "OBJ {a} vs DXF {}", area(&d));
    }
}

#[test]
fn pymeshlab_bunny_watertight() {
    let Some(s) = read_ok("mesh/pymeshlab_bunny_watertight.obj") else {
        return;
    };
    assert_eq!(s.vertices.len(), 28_088);
    assert_eq!(s.triangles.len(), 56_172);
    assert_eq!(edge_defects(&s), (0, 0), "watertight, consistent winding");
    assert!(volume(&s) > 0.0, "outward normals");
}

#[test]
fn trimesh_busted_stl() {
    let Some(s) = read_ok("mesh/trimesh_busted.STL") else {
        return;
    };
    assert_eq!(s.counts.faces, 3_878);
    assert_eq!(s.triangles.len(), 3_878);
    assert_eq!(s.vertices.len(), 1_941, "exactly equal corners merged");
    assert!(within(area(&s), 349.2798, 1e-5), "area {}", area(&s));
    // Merged exactly, every one of its 5,817 edges joins two facets with opposite
    // directions (V - E + F = 2); trimesh calls it not watertight after merging
    // vertices with a tolerance.
    assert_eq!(edge_defects(&s), (0, 0));
    assert!(within(volume(&s), 526.4489099443632, 1e-6), "volume {}", volume(&s));
}

#[test]
fn ply_round_trip_of_corpus_geometry() {
    let Some(s) = read_ok("dxf/kirra_pitshell_3dface_r2000.dxf") else {
        return;
    };
    let bytes =
        quarry_core::write::ply::write_mesh(&s.vertices, &s.triangles, "quarry origin 477971 6771696 226");
    let r = read::read("shell.tss", &bytes, &ReadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(r.vertices, s.vertices);
    assert_eq!(r.triangles, s.triangles);
    assert_eq!(ply::read_comments(&bytes), ["quarry origin 477971 6771696 226"]);
    let p = quarry_core::write::ply::write_points(&s.vertices, "");
    let mut opts = ReadOptions::default();
    opts.format = Some(Format::Ply);
    let r = read::read("shell.points", &p, &opts).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(r.vertices, s.vertices);
}

#[test]
fn same_bytes_same_survey() {
    for rel in ["dxf/ezdxf_uncommon_mesh_polyface_r2018.dxf", "mesh/trimesh_busted.STL"] {
        let Some((name, bytes)) = data(rel) else {
            return;
        };
        let a = read::read(&name, &bytes, &ReadOptions::default());
        let b = read::read(&name, &bytes, &ReadOptions::default());
        assert_eq!(a, b);
    }
}

// ---------------------------------------------------------------- robustness

type Reader = fn(&str, &[u8]) -> Result<Survey, read::ReadError>;

/// Every reader on `bytes` (the named format first): returns a failure description.
fn try_all(name: &str, bytes: &[u8], all: bool) -> Option<String> {
    let run = |what: &str, f: &dyn Fn() -> Result<Survey, read::ReadError>| -> Option<String> {
        match catch_unwind(AssertUnwindSafe(f)) {
            Ok(Ok(s)) => {
                if s.triangles.iter().flatten().any(|&i| i as usize >= s.vertices.len()) {
                    return Some(format!("{what}: a triangle indexes past the vertices"));
                }
                if s.vertices.iter().any(|v| !v.is_finite()) {
                    return Some(format!("{what}: a non-finite vertex"));
                }
                None
            }
            Ok(Err(_)) => None,
            Err(_) => Some(format!("{what} panicked")),
        }
    };
    if let Some(f) = run("read", &|| read::read(name, bytes, &ReadOptions::default())) {
        return Some(f);
    }
    if all {
        let readers: [(&str, Reader); 5] = [
            ("dxf", dxf::read),
            ("points", points::read),
            ("ply", ply::read),
            ("obj", obj::read),
            ("stl", stl::read),
        ];
        for (what, r) in readers {
            if let Some(f) = run(what, &|| r(name, bytes)) {
                return Some(f);
            }
        }
    }
    None
}

/// Inline samples of every format (small, so they run in full).
fn samples() -> Vec<(String, Vec<u8>)> {
    let dxf = common::ENTITIES_DXF;
    let verts = [
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(0.0, 1.0, 2.0),
        DVec3::new(1.0, 1.0, 1.0),
    ];
    let tris = [[0, 1, 2], [1, 3, 2]];
    let stl = "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n\
               facet normal 0 0 1\nouter loop\nvertex 1 0 0\nvertex 1 1 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid s\n";
    let mut bin_stl = vec![b' '; 80];
    bin_stl.extend_from_slice(&2u32.to_le_bytes());
    for t in tris {
        bin_stl.extend_from_slice(&[0; 12]);
        for i in t {
            for c in verts[i as usize].to_array() {
                bin_stl.extend_from_slice(&(c as f32).to_le_bytes());
            }
        }
        bin_stl.extend_from_slice(&[0, 0]);
    }
    let ascii_ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                     element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    vec![
        ("sample.dxf".into(), dxf.as_bytes().to_vec()),
        ("sample.xyz".into(), b"//X;Y;Z\n1;2;3\n4;5;6\n7,8,9\n1 2 3 4\n".to_vec()),
        ("sample.ply".into(), ascii_ply.as_bytes().to_vec()),
        ("sample.tss".into(), quarry_core::write::ply::write_mesh(&verts, &tris, "quarry origin 1 2 3")),
        ("sample.points".into(), quarry_core::write::ply::write_points(&verts, "")),
        (
            "sample.obj".into(),
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 1\nf 1/1 2/2 3/3\nf -3//1 -1//1 -2//1\n".to_vec(),
        ),
        ("sample.stl".into(), stl.as_bytes().to_vec()),
        ("sample_bin.stl".into(), bin_stl),
    ]
}

/// The corpus files (when present), text files cut to their first 48 KB at a line end
/// so that ~200 mutants each stay fast in debug builds.
fn corpus() -> Vec<(String, Vec<u8>)> {
    let root = PathBuf::from(DATA);
    if !root.is_dir() {
        eprintln!("skipped: ../shared/data is absent (robustness runs on the inline samples only)");
        return Vec::new();
    }
    let mut out = Vec::new();
    for sub in ["dxf", "points", "mesh", "surpac"] {
        let Ok(dir) = std::fs::read_dir(root.join(sub)) else {
            continue;
        };
        let mut files: Vec<PathBuf> = dir.filter_map(|e| e.ok().map(|e| e.path())).collect();
        files.sort();
        for f in files {
            let Ok(mut bytes) = std::fs::read(&f) else {
                continue;
            };
            const CAP: usize = 48 * 1024;
            if bytes.len() > CAP {
                let cut = bytes[..CAP].iter().rposition(|&b| b == b'\n').map_or(CAP, |i| i + 1);
                bytes.truncate(cut);
            }
            let name = f.file_name().and_then(|n| n.to_str()).unwrap_or("file").to_string();
            out.push((name, bytes));
        }
    }
    out
}

#[test]
fn mutated_inputs_never_panic_or_hang() {
    // QUARRY_MUTANTS=5000 for a longer local run.
    let mutants: usize = std::env::var("QUARRY_MUTANTS").ok().and_then(|v| v.parse().ok()).unwrap_or(200);
    let start = Instant::now();
    let mut inputs = samples();
    inputs.extend(corpus());
    let mut failures = Vec::new();
    for (k, (name, base)) in inputs.into_iter().enumerate() {
        let (tx, rx) = mpsc::channel();
        let seed = 0x5155_4152_5259 ^ (k as u64).wrapping_mul(0x1000_0001);
        let label = name.clone();
        std::thread::spawn(move || {
            let mut rng = Rng(seed);
            let mut found = Vec::new();
            if let Some(f) = try_all(&name, &base, true) {
                found.push(format!("{name} unmutated: {f}"));
            }
            for m in 0..mutants {
                let bytes = mutate(&base, &mut rng);
                if let Some(f) = try_all(&name, &bytes, m % 8 == 0) {
                    found.push(format!("{name} mutant {m} (seed {seed:#x}): {f}"));
                }
            }
            let _ = tx.send(found);
        });
        match rx.recv_timeout(Duration::from_secs(120)) {
            Ok(found) => failures.extend(found),
            Err(_) => failures.push(format!("{label}: the mutants did not finish within 120 s (a hang?)")),
        }
    }
    eprintln!("robustness: {:?}", start.elapsed());
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Prints what every corpus file reads as (counts, area, warnings):
/// `cargo test -p quarry-core --test corpus_read -- --ignored --nocapture`.
#[test]
#[ignore = "a report, not a check"]
fn print_corpus_figures() {
    for (name, bytes) in corpus_full() {
        let t = Instant::now();
        match read::read(&name, &bytes, &ReadOptions::default()) {
            Ok(s) => {
                eprintln!(
                    "{name}: {} vertices, {} triangles, area {:.3}, {:?} in {:?}",
                    s.vertices.len(),
                    s.triangles.len(),
                    area(&s),
                    s.counts,
                    t.elapsed()
                );
                for w in &s.warnings {
                    eprintln!("    warning: {w}");
                }
            }
            Err(e) => eprintln!("{name}: error: {e}"),
        }
    }
}

/// Every corpus file in full.
fn corpus_full() -> Vec<(String, Vec<u8>)> {
    let root = PathBuf::from(DATA);
    let mut out = Vec::new();
    for sub in ["dxf", "points", "mesh", "surpac"] {
        let Ok(dir) = std::fs::read_dir(root.join(sub)) else {
            continue;
        };
        let mut files: Vec<PathBuf> = dir.filter_map(|e| e.ok().map(|e| e.path())).collect();
        files.sort();
        for f in files {
            if let Ok(bytes) = std::fs::read(&f) {
                let name = f.file_name().and_then(|n| n.to_str()).unwrap_or("file").to_string();
                out.push((name, bytes));
            }
        }
    }
    out
}
