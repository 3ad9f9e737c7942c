//! Coplanar triangles merged into polygon brushes (issue 6, `tolerance`): the benched
//! pit's reduction, the shared border planes of the written map, q3map2 on the result
//! and the same bytes at any thread count.

#![allow(clippy::unwrap_used)] // test helpers: a failure should stop the test

use quarry_core::demo::{PitOptions, pit};
use quarry_core::geom::DVec3;
use quarry_core::mesh::{Adjacency, NO_NEIGHBOUR};
use quarry_core::pipeline::{ConvertOptions, Input, Products, convert};
use quarry_core::reconstruct::Tolerance;
use quarry_core::solid::sanity_check;
use quarry_core::spatial::KdTree;
use quarry_core::write::quake3::parse_map;

fn benched_pit(grid: usize, opts: &ConvertOptions) -> Products {
    let bytes = pit(&PitOptions { grid, ..PitOptions::default() });
    convert(&[Input::new("pit.xyz", bytes)], opts, &mut quarry_core::NoProgress).unwrap()
}

fn with_tolerance(tolerance: Tolerance) -> ConvertOptions {
    let mut o = defaults();
    o.tolerance = tolerance;
    o
}

fn defaults() -> ConvertOptions {
    let mut o = ConvertOptions::default();
    o.torque = false;
    o
}

#[test]
fn the_benched_pit_needs_fewer_brushes_than_triangles() {
    let p = benched_pit(60, &defaults());
    let m = p.stats.merge.expect("the default tolerance merges");
    let simplified = p.stats.simplified.expect("the default tolerance simplifies");
    assert_eq!(simplified.triangles_before, p.stats.faces);
    assert_eq!(m.before, simplified.triangles_after, "one prism a simplified triangle before the merge");
    assert_eq!(m.after, p.stats.prisms);
    // The figure: at least 3x fewer brushes than the survey surface's triangles.
    // Merging alone gives 2.43x here (7,148 triangles -> 2,940 brushes: on this jittered
    // grid few boundaries go straight); simplifying first (half the tolerance each)
    // leaves large flat triangles to merge: 7,148 -> 1,589 -> 1,217 brushes (5.9x).
    assert!(3 * m.after <= p.stats.faces, "{} brushes for {} triangles: {m:?}", m.after, p.stats.faces);
    // auto: 2% of the median edge (the grid spacing of 400 / 59 m, jittered).
    assert!(m.tolerance > 0.05 && m.tolerance < 0.2, "{m:?}");
    assert!(m.deviation <= m.tolerance && m.deviation > 0.0, "{m:?}");
    assert!(sanity_check(&p.level).is_empty(), "{:?}", sanity_check(&p.level));
    assert!(!p.stats.leaked);
    let none = benched_pit(60, &with_tolerance(Tolerance::None));
    assert!(none.stats.merge.is_none());
    assert_eq!(none.stats.prisms, p.stats.faces, "tolerance none: the thesis's one prism a face");
}

/// The border sides of the surface brushes of a written map that have no mirror
/// image (the same three points, the first two swapped) in another brush and do not
/// lie along the surface's rim: each as its edge's two ends (sorted), plus how many
/// sides were mirrored.
fn unmatched_inner_sides(p: &Products) -> (Vec<[[u64; 3]; 2]>, usize) {
    let parsed = parse_map(std::str::from_utf8(&p.map).unwrap()).unwrap();
    // Worldspawn, or with the bots' floor (solid::botclip) the func_pendulum after it.
    let surface: Vec<_> = parsed
        .entities
        .iter()
        .flat_map(|e| e.brushes.iter())
        .filter(|b| {
            b.sides.iter().any(|s| {
                s.texture != "common/caulk"
                    && s.texture != "common/botclip"
                    && !s.texture.starts_with("skies/")
            })
        })
        .collect();
    assert_eq!(surface.len(), p.stats.prisms);
    // Border sides: not the visible face, not parallel to it (the containing plane).
    type Key = [[u64; 3]; 3];
    let key = |pts: &[DVec3; 3]| -> Key { pts.map(|q| q.to_array().map(f64::to_bits)) };
    let mut sides: Vec<(Key, usize)> = Vec::new();
    for (i, b) in surface.iter().enumerate() {
        let front = b.sides.iter().find(|s| s.texture != "common/caulk").unwrap();
        let n = normal(&front.points);
        for s in b.sides.iter().filter(|s| s.texture == "common/caulk") {
            if normal(&s.points).dot(n) < -0.999_999 {
                continue;
            }
            sides.push((key(&s.points), i));
        }
    }
    let mut sorted = sides.clone();
    sorted.sort();
    // The rim of the surface in map units.
    let adj = Adjacency::new(&p.surface);
    let mut rim = Vec::new();
    for (t, tri) in p.surface.triangles.iter().enumerate() {
        for e in 0..3 {
            if adj.neighbours[t][e] == NO_NEIGHBOUR {
                let v = p.surface.vertices[tri[e] as usize] + DVec3::from_array(p.stats.origin);
                rim.push(p.level.units.to_map(v));
            }
        }
    }
    let rim = KdTree::new(&rim);
    let on_rim = |q: [u64; 3]| {
        rim.nearest(DVec3::from_array(q.map(f64::from_bits)), |_| true).is_some_and(|(_, d)| d < 0.01)
    };
    let (mut matched, mut unmatched) = (0, Vec::new());
    for (k, i) in &sides {
        let mirror = [k[1], k[0], k[2]];
        match sorted.binary_search_by(|(x, _)| x.cmp(&mirror)) {
            Ok(j) => {
                assert_ne!(sorted[j].1, *i, "a brush mirrors its own side");
                matched += 1;
            }
            Err(_) if on_rim(k[0]) && on_rim(k[1]) => {}
            Err(_) => unmatched.push(if k[0] < k[1] { [k[0], k[1]] } else { [k[1], k[0]] }),
        }
    }
    unmatched.sort();
    (unmatched, matched)
}

/// Neighbouring brushes write their shared border plane as mirror images: merging
/// leaves no border side without its mirror that the prisms had (the prisms built
/// straight at sharp folds, the thesis's exception, have none either way).
#[test]
fn neighbours_write_their_shared_border_planes_as_mirror_images() {
    let merged = benched_pit(30, &defaults());
    let m = merged.stats.merge.unwrap();
    assert!(m.polygons > 0 && m.after < m.before, "{m:?}");
    let prisms = benched_pit(30, &with_tolerance(Tolerance::None));
    let (merged_odd, matched) = unmatched_inner_sides(&merged);
    let (prism_odd, prism_matched) = unmatched_inner_sides(&prisms);
    assert!(matched > 1000 && prism_matched > matched, "{matched} / {prism_matched} mirrored");
    let new: Vec<_> = merged_odd.iter().filter(|e| prism_odd.binary_search(e).is_err()).collect();
    assert!(
        new.is_empty(),
        "{} border sides lost their mirror in the merge (of {}): {:?}",
        new.len(),
        merged_odd.len(),
        &new[..new.len().min(3)]
    );
}

fn normal(p: &[DVec3; 3]) -> DVec3 {
    (p[2] - p[0]).cross(p[1] - p[0]).normalize()
}

#[test]
fn a_tight_tolerance_keeps_the_curved_walls_in_prisms() {
    // 1 mm on a surface jittered by 10 cm: nothing is that flat.
    let opts = with_tolerance("0.001".parse().unwrap());
    let p = benched_pit(30, &opts);
    let m = p.stats.merge.unwrap();
    assert!(m.merged * 10 < m.before, "{m:?}");
    assert!(m.deviation <= 0.001, "{m:?}");
}

#[test]
fn the_merge_gives_the_same_bytes_at_one_and_two_threads() {
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| benched_pit(30, &defaults()).map)
    };
    assert!(run(1) == run(2), "the merged map differs between 1 and 2 threads");
}

#[test]
fn the_merged_pit_compiles_with_q3map2() {
    let script =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/tools/q3map2/compile.sh");
    if !script.is_file() {
        eprintln!("skipped: {} is absent", script.display());
        return;
    }
    let p = benched_pit(30, &defaults());
    let dir = std::env::temp_dir().join(format!("quarry-merge-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let map = dir.join("merged.map");
    std::fs::write(&map, &p.map).unwrap();
    let out = std::process::Command::new(&script).arg(&map).output().unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    match out.status.code() {
        Some(3) => eprintln!("skipped: q3map2 cannot run here: {text}"),
        Some(0) => {
            // Worldspawn's brushes: the hull and, by default on a pit, the bots' floor
            // (solid::botclip; the prisms are then in a func_pendulum).
            let parsed = parse_map(std::str::from_utf8(&p.map).unwrap()).unwrap();
            let world = parsed.worldspawn().unwrap().brushes.len();
            assert!(
                text.contains(&format!("world_brushes={world} ")),
                "q3map2 counts {world} world brushes: {text}"
            );
        }
        _ => panic!("q3map2 did not compile the merged pit cleanly: {text}"),
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `QUARRY_MAP_OUT=DIR cargo test --test merge -- --ignored write_case_maps`: the maps
/// of the case folders, for compiling them with q3map2 before blessing.
#[test]
#[ignore]
fn write_case_maps() {
    let Some(dir) = std::env::var_os("QUARRY_MAP_OUT") else { return };
    let cases = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/cases");
    let bytes = std::fs::read(cases.join("demo-pit-40/input.xyz")).unwrap();
    let scaled: ConvertOptions = toml::from_str::<toml::Table>(
        "offset = \"1.5\"\nside = \"extrude\"\nscale = 10.0\ntorque = false\nmax_edge = \"none\"",
    )
    .unwrap()
    .try_into()
    .unwrap();
    let mut scaled_none = scaled.clone();
    scaled_none.tolerance = Tolerance::None;
    for (name, opts) in [
        ("demo-pit-40", defaults()),
        ("demo-pit-40-extrude-scaled", scaled),
        ("demo-pit-40-extrude-scaled-prisms", scaled_none),
    ] {
        let p =
            convert(&[Input::new("input.xyz", bytes.clone())], &opts, &mut quarry_core::NoProgress).unwrap();
        std::fs::write(std::path::Path::new(&dir).join(format!("{name}.map")), &p.map).unwrap();
        eprintln!("{name}: {} brushes", p.stats.brushes);
    }
}

/// `QUARRY_MAP_OUT=DIR cargo test --release --test merge -- --ignored merge_figures
/// --nocapture`: the figures of docs/benchmarks.md (brushes before and after at each
/// tolerance) and the maps of the pit shell and the contour pit with and without.
#[test]
#[ignore]
fn merge_figures() {
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data");
    let out = std::env::var_os("QUARRY_MAP_OUT");
    let demo = pit(&PitOptions::default());
    let inputs: Vec<(&str, Option<Vec<u8>>)> = vec![
        ("benched pit (demo, 120 x 120)", Some(demo)),
        ("pit shell", std::fs::read(data.join("dxf/kirra_pitshell_3dface_r2000.dxf")).ok()),
        ("contour pit", std::fs::read(data.join("dxf/kirra_pitshell_contours_r12.dxf")).ok()),
        ("scan", std::fs::read(data.join("points/kirra_pit_cloud_semicolon.xyz")).ok()),
    ];
    let names = ["pit.xyz", "shell.dxf", "contours.dxf", "scan.xyz"];
    for ((what, bytes), file) in inputs.into_iter().zip(names) {
        let Some(bytes) = bytes else {
            eprintln!("{what}: absent");
            continue;
        };
        for tol in ["none", "0.01", "0.05", "0.10", "auto"] {
            let opts = with_tolerance(tol.parse().unwrap());
            match convert(&[Input::new(file, bytes.clone())], &opts, &mut quarry_core::NoProgress) {
                Ok(p) => {
                    let m = p.stats.merge.map_or_else(|| "no merge".to_string(), |m| m.to_string());
                    eprintln!("{what} @ {tol}: {} faces, {} brushes; {m}", p.stats.faces, p.stats.brushes);
                    if let Some(dir) = &out
                        && (tol == "none" || tol == "auto")
                        && file.ends_with(".dxf")
                    {
                        let stem = file.trim_end_matches(".dxf");
                        std::fs::write(std::path::Path::new(dir).join(format!("{stem}-{tol}.map")), &p.map)
                            .unwrap();
                    }
                }
                Err(e) => eprintln!("{what} @ {tol}: {e}"),
            }
        }
    }
}
