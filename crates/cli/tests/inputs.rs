//! Every survey format through the command line: LAS/LAZ, Surpac STR/DTM pairs, text
//! files whose layout is not x y z, registration of combined data sets.
//!
//! LAS and LAZ come from `quarry demo` (our own generator); the Surpac pair and the
//! LAS files of PDAL from the corpus at `../shared/data`, whose tests say when they skip.

mod common;

/// The core's generators and its corpus of broken files.
#[path = "../../core/tests/common/mod.rs"]
mod surveys;

use common::*;

/// The number before `what` in the line of `log` that contains `key`.
fn figure(log: &str, key: &str, what: &str) -> usize {
    let line = log.lines().find(|l| l.contains(key)).unwrap_or_else(|| panic!("no '{key}' in\n{log}"));
    let before = &line[..line.find(what).unwrap_or_else(|| panic!("no '{what}' in {line}"))];
    before
        .split_whitespace()
        .last()
        .and_then(|w| w.parse().ok())
        .unwrap_or_else(|| panic!("no number in {line}"))
}

#[test]
fn las_and_laz_convert_end_to_end() {
    let dir = scratch("las");
    let (las, laz, xyz) = (dir.join("pit.las"), dir.join("pit.laz"), dir.join("pit.xyz"));
    ok(&["demo", "--grid", "50", "-o", s(&las)]);
    ok(&["demo", "--grid", "50", "-o", s(&laz)]);
    ok(&["demo", "--grid", "50", "-o", s(&xyz)]);
    let laz_bytes = std::fs::read(&laz).expect("laz");
    assert!(laz_bytes.len() < std::fs::read(&las).expect("las").len(), "LAZ is compressed");
    for f in [&las, &laz] {
        let log = ok(&["ascii2points", "-o", s(&dir.join("p.points")), s(f)]);
        assert!(log.contains(&format!("ascii2points - {} contains 2500 points", s(f))), "{log}");
        assert!(
            log.contains(&format!("ascii2points - {} contains 2500 points", s(&dir.join("p.points")))),
            "{log}"
        );
    }
    let map_las = dir.join("las.map");
    let log = ok(&["convert", "-o", s(&map_las), s(&las)]);
    assert!(log.contains("convert - Read 2500 points"), "{log}");
    let map_laz = dir.join("laz.map");
    ok(&["convert", "-o", s(&map_laz), s(&laz)]);
    let map_xyz = dir.join("xyz.map");
    ok(&["convert", "-o", s(&map_xyz), s(&xyz)]);
    let (a, b) = (std::fs::read(&map_las).expect("map"), std::fs::read(&map_laz).expect("map"));
    assert!(a == b, "LAS and LAZ of the same points make the same map");
    // Ground only and thinning leave fewer points.
    let log = ok(&["points2tss", "--classes", "ground", "-o", s(&dir.join("g.tss")), s(&laz)]);
    let kept = figure(&log, "points, ", "of them kept");
    assert!(kept > 100 && kept < 2500, "{log}");
    let log = ok(&["ascii2points", "--thin", "10", "-o", s(&dir.join("t.points")), s(&las)]);
    assert!(log.contains(&format!("{} contains 250 points", s(&dir.join("t.points")))), "{log}");
    // A real LAS 1.4 file from PDAL.
    if let Some(pf6) = corpus("points/pdal_test1_4_pf6.las") {
        // Its 2.5D surface folds over itself at its cliffs: 113 offset-overlap faces
        // 0.0012 apart that no handler clears alone; by default (--overlap any) the
        // prisms left are thinned until no face reaches 0.1 map units into them.
        let pf6_map = dir.join("pf6.map");
        let log = ok(&["convert", "--tolerance", "none", "-o", s(&pf6_map), s(&pf6)]);
        assert!(log.contains("contains 1000 points"), "{log}");
        assert!(log.contains("WARNING - Found 113 overlap faces. (Minimum separation: 0.0012)"), "{log}");
        assert!(
            log.contains("none clears them all (deform cannot, dynamicoffset cannot, merge cannot)"),
            "{log}"
        );
        assert!(log.contains("pf6.map has altered geometry"), "{log}");
        assert!(std::fs::read(&pf6_map).expect("map").starts_with(b"// "), "a map was written");
        // The thesis's behaviour: --overlap none refuses it and writes nothing.
        let refused = dir.join("pf6-none.map");
        let log = fails(&["convert", "--tolerance", "none", "--overlap", "none", "-o", s(&refused), s(&pf6)]);
        assert!(log.contains("ERROR - Found 113 overlap faces. (Minimum separation: 0.0012)"), "{log}");
        assert!(log.contains("nothing was written (--overlap none)"), "{log}");
        assert!(!refused.exists());
    }
}

#[test]
fn a_surpac_pair_converts_and_a_dtm_alone_names_its_string_file() {
    let (Some(dtm), Some(strings)) =
        (corpus("surpac/mka_pd_stg4_202406_v1.dtm"), corpus("surpac/mka_pd_stg4_202406_v1.str"))
    else {
        return;
    };
    let dir = scratch("surpac");
    // Only the DTM given: its string file is read from beside it.
    let map = dir.join("pit.map");
    // Its long slivers on the steep benches no longer fan their prisms across the pit
    // (they are built straight), so it converts by default with no overlap handling.
    let log = ok(&["convert", "-o", s(&map), s(&dtm)]);
    assert!(!log.contains("overlap faces. (Minimum separation"), "no handler was needed: {log}");
    assert!(!log.contains("outside the"), "no brush leaves the world: {log}");
    assert!(log.contains("names its string file mka_pd_stg4_202406_v1.str: reading"), "{log}");
    assert!(log.contains("contains 18528 faces on the 12677 points of"), "{log}");
    assert!(log.contains("convert - Surface of "), "{log}");
    assert!(std::fs::read(&map).expect("map").starts_with(b"// "), "a map was written");
    // Both given: the same map.
    let both = dir.join("both.map");
    ok(&["convert", "-o", s(&both), s(&dtm), s(&strings)]);
    assert!(std::fs::read(&map).expect("map") == std::fs::read(&both).expect("map"));
    // The DTM copied away from its string file.
    let lonely = dir.join("lonely.dtm");
    std::fs::copy(&dtm, &lonely).expect("copy");
    let log = fails(&["convert", "-o", s(&dir.join("x.map")), s(&lonely)]);
    assert!(log.contains("convert - ERROR - ") && log.contains("lonely.dtm"), "{log}");
    assert!(log.contains("'mka_pd_stg4_202406_v1.str'") && log.contains("beside the DTM"), "{log}");
    // The string file alone is points and strings.
    let log = ok(&["ascii2points", "-o", s(&dir.join("s.points")), s(&strings)]);
    assert!(log.contains("contains 12677 points in "), "{log}");
}

#[test]
fn a_text_file_that_is_not_x_y_z_is_refused_with_the_flag_to_use() {
    let dir = scratch("columns");
    let ids = dir.join("ids.csv");
    std::fs::write(&ids, "1,477791.06,6771773.94,297.07\n2,477790.80,6771773.94,297.22\n3,477790.1,6771773.1,297.3\n4,477789.1,6771772.1,297.9\n")
        .expect("write");
    let log = fails(&["ascii2points", "-o", s(&dir.join("o.points")), s(&ids)]);
    assert!(log.contains("ascii2points - ERROR - ") && log.contains("ids.csv:1"), "{log}");
    assert!(log.contains("small integers (1, 2, 3, 4)") && log.contains("with --columns"), "{log}");
    let log = ok(&["ascii2points", "--columns", "2,3,4", "-o", s(&dir.join("o.points")), s(&ids)]);
    assert!(log.contains("contains 4 points, 0 faces"), "{log}");
    // A Surpac string file under a text name is read as one (its content says so).
    if let Some(text) = corpus("surpac/test310text.str") {
        let renamed = dir.join("holes.txt");
        std::fs::copy(&text, &renamed).expect("copy");
        let log = ok(&["ascii2points", "-o", s(&dir.join("h.points")), s(&renamed)]);
        assert!(log.contains("contains 417 points in 21 strings"), "{log}");
    }
}

#[test]
fn combined_data_sets_are_registered_by_frame_and_by_pairs() {
    let dir = scratch("register");
    let xyz = dir.join("pit.xyz");
    ok(&["demo", "--grid", "30", "-o", s(&xyz)]);
    let text = std::fs::read_to_string(&xyz).expect("xyz");
    let pts: Vec<[f64; 3]> = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().expect("number")).collect();
            [v[0], v[1], v[2]]
        })
        .collect();
    // The same survey in a local frame: global = (y_l + 499000, -x_l + 7000000, z_l / 0.5),
    // i.e. local = (7000000 - y, x - 499000, 0.5 z): a rotation, a shift and a z scale.
    let local: Vec<[f64; 3]> =
        pts.iter().map(|p| [7_000_000.0 - p[1], p[0] - 499_000.0, 0.5 * p[2]]).collect();
    let local_file = dir.join("local.xyz");
    let body: String = local.iter().map(|p| format!("{:.4} {:.4} {:.4}\n", p[0], p[1], p[2])).collect();
    std::fs::write(&local_file, body).expect("write");
    // Its 4-point frame: the local coordinates of the global origin and unit ends.
    let to_local = |g: [f64; 3]| [7_000_000.0 - g[1], g[0] - 499_000.0, 0.5 * g[2]];
    let f: Vec<String> = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
        .iter()
        .flat_map(|g| to_local(*g))
        .map(|v| v.to_string())
        .collect();
    let frame = format!("{}={}", s(&local_file), f.join(","));
    let out = dir.join("both.points");
    let log = ok(&[
        "ascii2points",
        "--combine",
        s(&local_file),
        "--frame",
        &frame,
        "--merge-distance",
        "0.001",
        "-o",
        s(&out),
        s(&xyz),
    ]);
    assert!(log.contains("placed into the global frame by its 4-point frame"), "{log}");
    assert_eq!(
        figure(&log, "Removed", "repeated points"),
        900,
        "every registered point meets its twin:\n{log}"
    );
    // The same by 6 noisy reference pairs (z is scaled on its own: affine it is).
    let pairs: String = [0, 100, 250, 400, 650, 899]
        .iter()
        .enumerate()
        .map(|(k, &i)| {
            let (l, g) = (local[i], pts[i]);
            let e = if k % 2 == 0 { 0.002 } else { -0.002 };
            format!("{} {} {} {} {} {}\n", l[0], l[1], l[2], g[0] + e, g[1] - e, g[2] + e / 2.0)
        })
        .collect();
    let pairs_file = dir.join("pairs.txt");
    std::fs::write(&pairs_file, pairs).expect("write");
    let reg = format!("{}={}", s(&local_file), s(&pairs_file));
    let log = ok(&[
        "ascii2points",
        "--combine",
        s(&local_file),
        "--pairs",
        &reg,
        "--merge-distance",
        "0.05",
        "-o",
        s(&out),
        s(&xyz),
    ]);
    assert!(log.contains("registered by 6 reference pairs (affine): residuals rms 0.00"), "{log}");
    assert!(!log.contains("residuals rms 0.0000"), "the noise shows in the residuals: {log}");
    // 2 mm of noise on 6 pairs places every point within 5 cm of its twin.
    assert_eq!(figure(&log, "Removed", "repeated points"), 900, "{log}");
    // A flag naming no input is refused.
    let log =
        fails(&["ascii2points", "--frame", "nothing.xyz=1,2,3,4,5,6,7,8,9,10,11,12", "-o", s(&out), s(&xyz)]);
    assert!(log.contains("'nothing.xyz' is not one of the inputs"), "{log}");
}

#[test]
fn inputs_that_do_not_overlap_are_named_on_stderr() {
    // A dense scan and, far from it, a coarse wall of faces: the re-mesh peels the wall off.
    let dir = scratch("overlap");
    let (scan, wall, map) = (dir.join("scan.xyz"), dir.join("pit-wall.dxf"), dir.join("both.map"));
    ok(&["demo", "--grid", "60", "-o", s(&scan)]);
    let (v, t) = surveys::wall_of(6, 60.0, 50.0);
    std::fs::write(&wall, surveys::dxf(&v, &t)).expect("write");
    let log = ok(&["convert", "-o", s(&map), s(&scan), "--combine", s(&wall)]);
    let warning = |source: &str, words: &str| {
        log.lines().any(|l| l.contains("WARNING") && l.contains(&format!("{source}: ")) && l.contains(words))
    };
    assert!(warning("scan.xyz", "pit-wall.dxf in plan view"), "{log}");
    assert!(warning("pit-wall.dxf", "49 of its 49 points are in no face of the surface"), "{log}");
    // In the words of the command line: flags, not settings.
    assert!(
        warning("pit-wall.dxf", "(set --mesh to keep) or allow longer border edges (--max-edge)"),
        "{log}"
    );
    assert!(log.contains("its 72 faces were re-meshed"), "{log}");
}

#[test]
fn broken_files_are_refused_naming_the_file_the_place_and_what_was_expected() {
    let root = scratch("broken");
    let mut failures = Vec::new();
    for (k, c) in surveys::broken::cases().iter().enumerate() {
        let dir = root.join(k.to_string());
        std::fs::create_dir_all(&dir).expect("folder");
        let path = dir.join(&c.name);
        std::fs::write(&path, &c.bytes).expect("write");
        let mut args =
            vec!["convert".to_string(), "-o".into(), s(&dir.join("out.map")).into(), s(&path).into()];
        for (n, b) in &c.with {
            std::fs::write(dir.join(n), b).expect("write");
            args.push(s(&dir.join(n)).into());
        }
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = run(&args);
        let log = stderr(&out);
        let error = log.lines().find(|l| l.starts_with("convert - ERROR - ")).unwrap_or_default();
        if out.status.success() || log.contains("panicked") {
            failures.push(format!("{}: exit {:?}\n{log}", c.name, out.status.code()));
            continue;
        }
        if !error.contains(&c.name) || (!c.bytes.is_empty() && !surveys::broken::placed(error)) {
            failures.push(format!("{}: no file name or place in: {error}", c.name));
        }
        for want in &c.expect {
            if !error.contains(want) {
                failures.push(format!("{}: no '{want}' in: {error}", c.name));
            }
        }
        if error.chars().any(char::is_control) || std::fs::metadata(dir.join("out.map")).is_ok() {
            failures.push(format!("{}: control characters, or a map was written: {error:?}", c.name));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
