//! End to end: the built `quarry` binary, run as a user would.
//!
//! Small demo inputs everywhere except where a corpus file is needed; the corpus at
//! `../shared/data` (beside the project) is optional and its tests say when they skip.

use quarry_core::write::quake3::{CAULK, parse_map};
use std::path::Path;

mod common;

use common::*;

#[test]
fn the_four_steps_give_the_same_map_as_convert() {
    let dir = scratch("steps");
    let (xyz, points, tss) = (dir.join("pit.xyz"), dir.join("pit.points"), dir.join("pit.tss"));
    let (steps_map, convert_map) = (dir.join("steps.map"), dir.join("convert.map"));
    let log = ok(&["demo", "--grid", "40", "-o", s(&xyz)]);
    assert!(log.contains("demo - ") && log.contains("contains 1600 points"), "{log}");

    let log = ok(&["ascii2points", "--output", s(&points), s(&xyz)]);
    assert!(log.contains(&format!("ascii2points - Reading {}...", s(&xyz))), "{log}");
    assert!(log.contains(&format!("ascii2points - {} contains 1600 points, 0 faces", s(&xyz))), "{log}");
    assert!(log.contains(&format!("ascii2points - {} contains 1600 points", s(&points))), "{log}");

    let log = ok(&["points2tss", "-o", s(&tss), s(&points)]);
    assert!(log.contains(&format!("points2tss - {} contains ", s(&tss))) && log.contains(" faces"), "{log}");

    let log = ok(&["tss2map", "-o", s(&steps_map), s(&tss)]);
    for want in
        ["tss2map - Offset is ", "tss2map - Scale is 32 map units per unit, origin (", " hull brushes"]
    {
        assert!(log.contains(want), "no '{want}' in\n{log}");
    }
    assert!(log.contains(&format!("tss2map - {} is complete", s(&steps_map))), "{log}");

    let log = ok(&["convert", "--output", s(&convert_map), s(&xyz)]);
    assert!(log.contains("convert - total"), "{log}");
    for stage in ["read", "cloud", "reconstruct", "repair", "solid", "write"] {
        assert!(log.contains(&format!("convert - {stage} ")), "no time for {stage} in\n{log}");
    }
    let a = std::fs::read(&steps_map).expect("steps map");
    let b = std::fs::read(&convert_map).expect("convert map");
    assert!(!a.is_empty());
    assert!(a == b, "the four steps and convert made different maps ({} and {} bytes)", a.len(), b.len());

    // The .points and .tss files keep absolute coordinates and say where the origin is.
    let head = std::fs::read(&tss).expect("tss");
    let text = String::from_utf8_lossy(&head[..head.len().min(400)]).into_owned();
    assert!(text.starts_with("ply\n") && text.contains("comment quarry origin "), "{text}");
}

#[test]
fn stdin_and_stdout_pipe_through_every_step() {
    let dir = scratch("pipes");
    let demo = run(&["demo", "--grid", "24"]);
    assert!(demo.status.success(), "{}", stderr(&demo));
    let points = run_with(&["ascii2points"], Some(&demo.stdout));
    assert!(points.status.success(), "{}", stderr(&points));
    let log = stderr(&points);
    assert!(log.contains("ascii2points - Reading <stdin>..."), "{log}");
    assert!(log.contains("ascii2points - <stdout> contains 576 points"), "{log}");
    let tss = run_with(&["points2tss", "-"], Some(&points.stdout));
    assert!(tss.status.success(), "{}", stderr(&tss));
    assert!(stderr(&tss).contains("points2tss - <stdout> contains "));
    let map = run_with(&["tss2map", "--output", "-"], Some(&tss.stdout));
    assert!(map.status.success(), "{}", stderr(&map));
    assert!(stderr(&map).contains("tss2map - <stdout> is complete"));

    // The same through files.
    std::fs::write(dir.join("pit.xyz"), &demo.stdout).expect("write");
    let file_map = dir.join("pit.map");
    ok(&["convert", "--mesh", "delaunay", "-o", s(&file_map), s(&dir.join("pit.xyz"))]);
    let through_files = std::fs::read(&file_map).expect("map");
    assert!(map.stdout == through_files, "piped and file maps differ");

    // Torque to stdout is a zip.
    let zip = run_with(&["tss2map", "--engine", "torque"], Some(&tss.stdout));
    assert!(zip.status.success(), "{}", stderr(&zip));
    assert!(zip.stdout.starts_with(b"PK"), "not a zip");
    // The early-Torque profile writes whole numbers; deflate makes the zip smaller.
    let int = run_with(&["tss2map", "--engine", "torque", "--torque-profile", "integer"], Some(&tss.stdout));
    assert!(int.status.success(), "{}", stderr(&int));
    assert!(int.stdout.starts_with(b"PK") && int.stdout != zip.stdout, "the profile changes nothing");
    let text = String::from_utf8_lossy(&int.stdout);
    let side = text.lines().find(|l| l.starts_with("( ")).expect("a stored piece's side");
    let coords = &side[..side.rfind(')').expect("points")];
    assert!(!coords.contains('.'), "not whole numbers: {side}");
    let small = run_with(&["tss2map", "--engine", "torque", "--torque-deflate"], Some(&tss.stdout));
    assert!(small.status.success() && small.stdout.len() < zip.stdout.len(), "{}", stderr(&small));
}

/// `convert --torque` writes the Torque package for an open pit and for the closed,
/// underground tunnels of the demo mine alike: a zip with the mission placing one
/// `InteriorInstance` a piece and the pieces' Valve 220 text.
#[test]
fn convert_writes_the_torque_package_for_an_open_pit_and_closed_tunnels() {
    let dir = scratch("torque");
    let (pit, tunnels) = (dir.join("pit.xyz"), dir.join("tunnels.xyz"));
    ok(&["demo", "--grid", "24", "-o", s(&pit)]);
    ok(&["demo", "--shape", "tunnels", "--points", "6813", "-o", s(&tunnels)]);
    for (input, name) in [(&pit, "pit"), (&tunnels, "tunnels")] {
        let (map, zip) = (dir.join(format!("{name}.map")), dir.join(format!("{name}.zip")));
        let log = ok(&["convert", "--torque", s(&zip), "-o", s(&map), s(input)]);
        let done = format!("{} is complete (", s(&zip));
        let at = log.find(&done).unwrap_or_else(|| panic!("no '{done}' in\n{log}")) + done.len();
        let pieces: usize = log[at..].split(' ').next().and_then(|n| n.parse().ok()).expect("pieces");
        assert!(pieces >= 1, "{log}");
        let bytes = std::fs::read(&zip).expect("zip");
        assert!(bytes.starts_with(b"PK"), "{name}: not a zip");
        // Stored entries (the default): the mission and the pieces are plain text inside.
        let text = String::from_utf8_lossy(&bytes);
        assert_eq!(text.matches("new InteriorInstance() {").count(), pieces, "{name}");
        assert!(text.matches("\"classname\" \"detail\"").count() >= pieces, "{name}");
        assert!(text.matches("\"mapversion\" \"220\"").count() >= pieces, "{name}");
    }
}

#[test]
fn bad_input_exits_non_zero_naming_the_file() {
    let dir = scratch("bad");
    let missing = dir.join("no-such-pit.dxf");
    for tool in ["dxf2points", "ascii2points", "points2tss", "tss2map"] {
        let out = run(&[tool, "-o", s(&dir.join("out")), s(&missing)]);
        assert!(!out.status.success(), "{tool} accepted a missing file");
        let log = stderr(&out);
        assert!(log.contains(&format!("{tool} - ERROR - ")) && log.contains("no-such-pit.dxf"), "{log}");
        assert!(!log.contains("panicked"), "{log}");
    }
    let out = run(&["convert", "-o", s(&dir.join("out.map")), s(&missing)]);
    assert!(!out.status.success() && stderr(&out).contains("no-such-pit.dxf"), "{}", stderr(&out));

    // Garbage: random-looking bytes under a few names.
    let mut state = 0x2545_F491_4F6C_DD1D_u64;
    let garbage: Vec<u8> = (0..4096)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 24) as u8
        })
        .collect();
    for name in ["garbage.bin", "garbage.dxf", "garbage.ply", "garbage.xyz", "garbage.tss"] {
        let path = dir.join(name);
        std::fs::write(&path, &garbage).expect("write");
        for tool in ["dxf2points", "points2tss", "tss2map"] {
            let out = run(&[tool, "-o", s(&dir.join("out")), s(&path)]);
            let log = stderr(&out);
            assert!(!out.status.success(), "{tool} accepted {name}:\n{log}");
            assert!(log.contains(&format!("{tool} - ERROR - ")) && log.contains(name), "{log}");
            assert!(!log.contains("panicked"), "{log}");
        }
    }
    // Garbage on stdin is named <stdin>.
    let out = run_with(&["tss2map"], Some(&garbage));
    assert!(!out.status.success() && stderr(&out).contains("<stdin>"), "{}", stderr(&out));
    // Points where faces are needed.
    let demo = run(&["demo", "--grid", "8"]);
    let out = run_with(&["tss2map"], Some(&demo.stdout));
    assert!(!out.status.success() && stderr(&out).contains("points2tss"), "{}", stderr(&out));
    // Bad option values are refused by the parser.
    let out = run(&["tss2map", "--offset=-3", s(&missing)]);
    assert!(!out.status.success() && stderr(&out).contains("--offset"), "{}", stderr(&out));
}

/// The core names the setting; the command line words the fix as its flag.
#[test]
fn setting_errors_name_the_flag() {
    let dir = scratch("setting-errors");
    let pit = dir.join("pit.xyz");
    ok(&["demo", "--grid", "8", "-o", s(&pit)]);
    let map = dir.join("pit.map");
    let convert = |flags: &[&str]| run(&[&["convert", "-o", s(&map)], flags, &[s(&pit)]].concat());
    let out = convert(&["--offset", "0.00001"]);
    let log = stderr(&out);
    assert!(!out.status.success(), "{log}");
    assert!(
        log.contains("convert - ERROR - ") && log.contains("under the minimum of 0.25: raise --offset"),
        "{log}"
    );
    let out = convert(&["--scale", "1000000"]);
    let log = stderr(&out);
    assert!(!out.status.success() && log.contains("or less") && log.contains(": use --scale "), "{log}");
    let out = convert(&["--mesh", "keep"]);
    let log = stderr(&out);
    assert!(!out.status.success() && log.contains(": use --mesh delaunay"), "{log}");
}

#[test]
fn corpus_pit_shell_dxf_gives_264_points() {
    let Some(dxf) = corpus("dxf/kirra_pitshell_3dface_r2000.dxf") else {
        return;
    };
    let dir = scratch("shell-points");
    let points = dir.join("shell.points");
    let log = ok(&["dxf2points", "-o", s(&points), s(&dxf)]);
    assert!(
        log.contains(&format!("dxf2points - {} contains 0 points, 0 segments, 489 faces, 0 curves", s(&dxf))),
        "{log}"
    );
    assert!(log.contains(&format!("dxf2points - {} contains 264 points", s(&points))), "{log}");
    let bytes = std::fs::read(&points).expect("points");
    let survey = quarry_core::read::read("shell.points", &bytes, &Default::default()).expect("reads back");
    assert_eq!(survey.vertices.len(), 264);
    assert!(survey.triangles.is_empty());
    // Absolute UTM coordinates.
    assert!(survey.vertices.iter().all(|v| v.x > 4.7e5 && v.y > 6.7e6), "not absolute");
}

#[test]
fn corpus_pit_shell_faces_become_upward_prisms() {
    let Some(dxf) = corpus("dxf/kirra_pitshell_3dface_r2000.dxf") else {
        return;
    };
    let dir = scratch("shell-map");
    let map = dir.join("shell.map");
    // The thesis's one prism a face, all in worldspawn (no bots' floor).
    let log = ok(&["tss2map", "--tolerance", "none", "--bot-clip", "off", "--output", s(&map), s(&dxf)]);
    assert!(log.contains(&format!("tss2map - {} contains 489 faces", s(&dxf))), "{log}");

    // "P prisms (C converged), H hull brushes" and maybe "N of 489 faces made no prism".
    let figures = log.lines().find(|l| l.contains(" hull brushes")).expect("brush line");
    let figures = figures.split(" - ").nth(1).expect("tool prefix");
    let numbers: Vec<usize> = figures
        .split(|c: char| !c.is_ascii_digit())
        .filter(|w| !w.is_empty())
        .filter_map(|w| w.parse().ok())
        .collect();
    let (prisms, hull) = (numbers[0], numbers[2]);
    let dropped = log
        .lines()
        .find(|l| l.contains("faces made no prism"))
        .and_then(|l| l.split_whitespace().nth(2)?.parse::<usize>().ok())
        .unwrap_or(0);
    assert_eq!(prisms, 489 - dropped, "{log}");
    assert_eq!(hull, 6, "{log}");

    let text = std::fs::read_to_string(&map).expect("map text");
    let parsed = parse_map(&text).expect("the map parses");
    assert_eq!(parsed.brush_count(), prisms + hull);
    let world = parsed.worldspawn().expect("worldspawn");
    assert_eq!(world.brushes.len(), prisms + hull);
    // An open pit is intruded: every prism shows its face to the sky.
    for (i, brush) in world.brushes[..prisms].iter().enumerate() {
        let visible: Vec<_> = brush.sides.iter().filter(|s| s.texture != CAULK).collect();
        assert_eq!(visible.len(), 1, "prism {i} has {} visible sides", visible.len());
        let plane = visible[0].plane().expect("a plane");
        assert!(plane.normal.z > 0.0, "prism {i} faces down: {:?}", plane.normal);
    }
}

#[test]
fn tunnels_mesh_closed_by_auto_and_verbosity_adds_detail() {
    let dir = scratch("closed");
    let (xyz, tss, map) = (dir.join("tunnels.xyz"), dir.join("tunnels.tss"), dir.join("tunnels.map"));
    ok(&["demo", "--shape", "tunnels", "--points", "6813", "-o", s(&xyz)]);
    // Plain: the choice and the closed figures, no stage times.
    let log = ok(&["points2tss", "-o", s(&tss), s(&xyz)]);
    assert!(log.contains("points2tss - Meshing with method closed (auto: "), "{log}");
    assert!(log.contains("points2tss - Closed surface in 1 piece, genus 2, encloses "), "{log}");
    assert!(!log.contains("points2tss - reconstruct "), "{log}");
    // -v: stage times; -vv: inner counts; -vvv: every reported place.
    let v1 = ok(&["-v", "points2tss", "-o", s(&tss), s(&xyz)]);
    assert!(v1.contains("points2tss - reconstruct ") && !v1.contains(" tetrahedra, "), "{v1}");
    let v2 = ok(&["points2tss", "-vv", "-o", s(&tss), s(&xyz)]);
    assert!(v2.contains(" tetrahedra, ") && v2.contains(" inside; "), "{v2}");
    let v3 = ok(&["-vvv", "points2tss", "-o", s(&tss), s(&xyz)]);
    assert!(v3.lines().count() > v2.lines().count(), "{v3}");
    let log = ok(&["-v", "tss2map", "-o", s(&map), s(&tss)]);
    assert!(log.contains("tss2map - solid ") && log.contains("tss2map - total "), "{log}");
    let level = std::fs::read_to_string(&map).expect("map");
    assert_eq!(level.matches("info_player_start").count(), 1);
    // convert takes the same choice; forcing terrain is obeyed and said (its level
    // would be refused for overlap: a height field over tunnels folds on itself).
    let log = ok(&["convert", "-o", s(&map), s(&xyz)]);
    assert!(log.contains("convert - Meshing with method closed (auto: "), "{log}");
    assert!(log.contains("no leak"), "{log}");
    let log = ok(&["points2tss", "--method", "terrain", "-o", s(&tss), s(&xyz)]);
    assert!(log.contains("points2tss - Meshing with method terrain\n"), "{log}");
    let log = ok(&["-v", "dxf2points", "-o", s(&dir.join("t.points")), s(&xyz)]);
    assert!(log.contains("dxf2points - 1 data sets combined, origin ("), "{log}");
}

#[test]
fn a_flat_sheet_cannot_be_closed_and_says_what_to_use() {
    let dir = scratch("sheet");
    let sheet = dir.join("sheet.xyz");
    let text: String = (0..100).map(|i| format!("{} {} 7\n", i % 10, i / 10)).collect();
    std::fs::write(&sheet, text).expect("write");
    let out = run(&["points2tss", "--method", "closed", "-o", s(&dir.join("s.tss")), s(&sheet)]);
    assert!(!out.status.success());
    let log = stderr(&out);
    assert!(
        log.contains("ERROR - cannot triangulate") && log.contains("all 100 points lie in one plane"),
        "{log}"
    );
    assert!(log.contains("method terrain"), "{log}");
    let bad = run(&["points2tss", "--method", "tin", s(&sheet)]);
    assert!(!bad.status.success() && stderr(&bad).contains("terrain, closed or auto"), "{}", stderr(&bad));
}

/// The number of regions a plan folder holds, from its manifest.
fn plan_regions(dir: &Path) -> usize {
    let text = std::fs::read(dir.join("manifest.json")).expect("manifest");
    let m: serde_json::Value = serde_json::from_slice(&text).expect("manifest is JSON");
    m["regions"].as_array().expect("regions").len()
}

#[test]
fn regions_as_separate_processes_merge_to_the_one_process_surface() {
    let dir = scratch("regions");
    let xyz = dir.join("pit.xyz");
    ok(&["demo", "--grid", "50", "-o", s(&xyz)]);
    let one = dir.join("one.tss");
    ok(&["points2tss", "--regions", "off", "-o", s(&one), s(&xyz)]);
    let one = std::fs::read(&one).expect("one-process surface");

    // In one process, in regions.
    let split = dir.join("split.tss");
    let log = ok(&["points2tss", "--regions", "300", "-o", s(&split), s(&xyz)]);
    assert!(log.contains("points2tss - Meshed in ") && log.contains(" k-d regions"), "{log}");
    assert!(std::fs::read(&split).expect("split") == one, "regions in one process changed the surface");

    // As separate processes: plan, each region (in reverse order, as a batch engine
    // may), merge. A thin first border makes some regions read their neighbours' files.
    let plan = dir.join("plan");
    let log = ok(&["points2tss", "--plan", s(&plan), "--regions", "300", "--margin", "1", s(&xyz)]);
    assert!(log.contains("manifest.json: plan ") && log.contains("--region "), "{log}");
    let n = plan_regions(&plan);
    assert!(n >= 8, "{n} regions");
    let mut widened = 0;
    for k in (0..n).rev() {
        let log = ok(&["points2tss", "--region", s(&plan), &k.to_string()]);
        assert!(log.contains(&format!("points2tss - Region {k} of {n}: ")), "{log}");
        widened += usize::from(log.contains("border widened"));
    }
    assert!(widened > 0, "no region needed its neighbours at a one-spacing border");
    let merged = dir.join("merged.tss");
    let log = ok(&["points2tss", "--merge", s(&plan), "-o", s(&merged)]);
    assert!(log.contains(&format!("points2tss - Merged {n} regions of ")), "{log}");
    assert!(
        std::fs::read(&merged).expect("merged") == one,
        "the merged surface differs from the one-process run"
    );

    // Re-running a region is harmless (a batch engine's retry).
    ok(&["points2tss", "--region", s(&plan), "0"]);
    ok(&["points2tss", "--merge", s(&plan), "-o", s(&merged)]);
    assert!(std::fs::read(&merged).expect("merged") == one);

    // convert meshes in regions to the same level.
    let (a, b) = (dir.join("a.map"), dir.join("b.map"));
    ok(&["convert", "--regions", "off", "-o", s(&a), s(&xyz)]);
    let log = ok(&["convert", "--regions", "300", "-o", s(&b), s(&xyz)]);
    assert!(log.contains("convert - Meshed in "), "{log}");
    assert!(
        std::fs::read(&a).expect("a") == std::fs::read(&b).expect("b"),
        "convert in regions made another map"
    );
}

#[test]
fn closed_regions_as_separate_processes_merge_to_the_one_process_surface() {
    let dir = scratch("closed-regions");
    let xyz = dir.join("tunnels.xyz");
    ok(&["demo", "--shape", "tunnels", "--points", "3000", "-o", s(&xyz)]);
    let one = dir.join("one.tss");
    ok(&["points2tss", "--method", "closed", "--regions", "off", "-o", s(&one), s(&xyz)]);
    let one = std::fs::read(&one).expect("one-process surface");

    let split = dir.join("split.tss");
    let log = ok(&["points2tss", "--method", "closed", "--regions", "700", "-o", s(&split), s(&xyz)]);
    assert!(log.contains(" k-d regions"), "{log}");
    assert!(std::fs::read(&split).expect("split") == one, "closed in regions changed the surface");

    let plan = dir.join("plan");
    let log = ok(&["points2tss", "--method", "closed", "--plan", s(&plan), "--regions", "700", s(&xyz)]);
    assert!(log.contains("manifest.json: plan "), "{log}");
    let n = plan_regions(&plan);
    assert!(n >= 4, "{n} regions");
    for k in (0..n).rev() {
        let log = ok(&["points2tss", "--region", s(&plan), &k.to_string()]);
        assert!(
            log.contains(&format!("points2tss - Region {k} of {n}: ")) && log.contains("tetrahedra"),
            "{log}"
        );
    }
    let merged = dir.join("merged.tss");
    let log = ok(&["points2tss", "--merge", s(&plan), "-o", s(&merged)]);
    assert!(log.contains(&format!("points2tss - Merged {n} regions of ")), "{log}");
    assert!(std::fs::read(&merged).expect("merged") == one, "the merged closed surface differs");
}

/// Run and insist on failure; return stderr.
fn fails(args: &[&str]) -> String {
    let out = run(args);
    let log = stderr(&out);
    assert!(!out.status.success(), "quarry {args:?} succeeded:\n{log}");
    assert!(!log.contains("panicked"), "{log}");
    log
}

#[test]
fn bad_region_files_are_named_with_what_to_run() {
    let dir = scratch("regions-bad");
    let xyz = dir.join("pit.xyz");
    ok(&["demo", "--grid", "30", "-o", s(&xyz)]);
    let plan = dir.join("plan");
    let p = s(&plan);
    // No plan yet.
    let log = fails(&["points2tss", "--region", p, "0"]);
    assert!(log.contains("manifest.json") && log.contains("--plan"), "{log}");
    let log = fails(&["points2tss", "--plan", p, "--regions", "off", s(&xyz)]);
    assert!(log.contains("--regions N"), "{log}");

    ok(&["points2tss", "--plan", p, "--regions", "200", s(&xyz)]);
    let n = plan_regions(&plan);
    // A region past the plan.
    let log = fails(&["points2tss", "--region", p, &n.to_string()]);
    assert!(log.contains(&format!("the plan has {n} regions, numbered 0 to {}", n - 1)), "{log}");
    let log = fails(&["points2tss", "--region", p, "x"]);
    assert!(log.contains("K must be a region number"), "{log}");
    // Merging before every region is meshed names the missing ones.
    ok(&["points2tss", "--region", p, "0"]);
    let log = fails(&["points2tss", "--merge", p, "-o", s(&dir.join("m.tss"))]);
    assert!(log.contains(&format!("{} of {n} regions", n - 1)) && log.contains("--region"), "{log}");
    for k in 1..n {
        ok(&["points2tss", "--region", p, &k.to_string()]);
    }
    ok(&["points2tss", "--merge", p, "-o", s(&dir.join("m.tss"))]);

    // A damaged points file.
    let points1 = plan.join("region-0001.points");
    let good = std::fs::read(&points1).expect("points");
    let mut bad = good.clone();
    let last = bad.len() - 2;
    bad[last] ^= 0x40;
    std::fs::write(&points1, &bad).expect("write");
    let log = fails(&["points2tss", "--region", p, "1"]);
    assert!(log.contains("region-0001.points") && log.contains("damaged") && log.contains("--plan"), "{log}");
    std::fs::write(&points1, &good[..good.len() / 2]).expect("write");
    let log = fails(&["points2tss", "--merge", p, "-o", s(&dir.join("m.tss"))]);
    assert!(log.contains("region-0001.points") && log.contains("cut short"), "{log}");
    std::fs::write(&points1, &good).expect("write");

    // A faces file cut short, or from another plan.
    let faces2 = plan.join("region-0002.faces");
    let good = std::fs::read(&faces2).expect("faces");
    std::fs::write(&faces2, &good[..good.len() - 7]).expect("write");
    let log = fails(&["points2tss", "--merge", p, "-o", s(&dir.join("m.tss"))]);
    assert!(
        log.contains("region-0002.faces") && log.contains("cut short") && log.contains("--region"),
        "{log}"
    );
    let other = dir.join("other");
    ok(&["points2tss", "--plan", s(&other), "--regions", "300", s(&xyz)]);
    ok(&["points2tss", "--region", s(&other), "2"]);
    std::fs::copy(other.join("region-0002.faces"), &faces2).expect("copy");
    let log = fails(&["points2tss", "--merge", p, "-o", s(&dir.join("m.tss"))]);
    assert!(log.contains("region-0002.faces belongs to plan"), "{log}");
    std::fs::write(&faces2, &good).expect("write");
    ok(&["points2tss", "--merge", p, "-o", s(&dir.join("m.tss"))]);

    // A manifest that is not one.
    std::fs::write(plan.join("manifest.json"), b"{\"format\": 3}").expect("write");
    let log = fails(&["points2tss", "--merge", p, "-o", s(&dir.join("m.tss"))]);
    assert!(log.contains("is not a region plan") && log.contains("line 1"), "{log}");
}

/// Compile a map with the real q3map2 (`../shared/tools/q3map2/compile.sh`); `None`
/// (and a line saying so) when the tool cannot run here.
fn q3map2(map: &Path) -> Option<String> {
    let (code, text) = q3map2_run(map)?;
    assert_eq!(code, Some(0), "q3map2 rejected {}:\n{text}", map.display());
    Some(text)
}

#[test]
fn the_narrow_channel_is_refused_then_fixed_by_each_handler_and_compiles() {
    let dir = scratch("channel");
    let obj = dir.join("channel.obj");
    let log = ok(&["demo", "--shape", "channel", "-o", s(&obj)]);
    assert!(log.contains("contains 840 points, 1560 faces"), "{log}");
    // With --overlap none: the thesis's error (4.4), the option to set, nothing written.
    let refused = dir.join("refused.map");
    let out = run(&["tss2map", "--offset", "1", "--overlap", "none", "-o", s(&refused), s(&obj)]);
    let log = stderr(&out);
    assert!(!out.status.success(), "{log}");
    assert!(log.contains("tss2map - ERROR - Found 60 overlap faces. (Minimum separation: 0.4000)"), "{log}");
    assert!(log.contains("--overlap deform|dynamicoffset|merge|any"), "{log}");
    assert!(!refused.exists(), "a refused level was written");
    // --precalc names the largest offset that needs no fixing.
    let out =
        run(&["tss2map", "--offset", "1", "--overlap", "none", "--precalc", "-o", s(&refused), s(&obj)]);
    assert!(
        stderr(&out).contains("an --offset below 0.4000 (the narrowest channel, from --precalc)"),
        "{}",
        stderr(&out)
    );
    // Without --overlap it is handled by `any`, the default.
    let default = dir.join("channel-default.map");
    let log = ok(&["tss2map", "--offset", "1", "-o", s(&default), s(&obj)]);
    assert!(log.contains("tss2map - Overlap will be handled by: any"), "{log}");
    assert!(log.contains("Evaluating possible changes... choosing deform"), "{log}");
    for how in ["deform", "dynamicoffset", "merge", "any"] {
        let map = dir.join(format!("channel-{how}.map"));
        let log = ok(&["tss2map", "--offset", "1", "--overlap", how, "-o", s(&map), s(&obj)]);
        assert!(log.contains(&format!("tss2map - Overlap will be handled by: {how}")), "{log}");
        assert!(
            log.contains("tss2map - WARNING - Found 60 overlap faces. (Minimum separation: 0.4000)"),
            "{log}"
        );
        assert!(log.contains("Starting over..."), "{log}");
        assert!(log.contains(&format!("{} has altered geometry", s(&map))), "{log}");
        if how == "any" {
            assert!(log.contains("Evaluating possible changes... choosing deform"), "{log}");
        }
        if let Some(compiled) = q3map2(&map) {
            assert!(compiled.contains("leaked=no") && compiled.contains("bad_planes=0"), "{how}: {compiled}");
        }
    }
}

#[test]
fn the_sharp_ridge_is_handled_by_convergence_propagation() {
    let dir = scratch("ridge");
    let obj = dir.join("ridge.obj");
    ok(&["demo", "--shape", "ridge", "-o", s(&obj)]);
    let map = dir.join("ridge.map");
    let log = ok(&["tss2map", "--tolerance", "none", "--offset", "4", "-o", s(&map), s(&obj)]);
    assert!(log.contains("convergence propagation: 120 prisms"), "{log}");
    assert!(!log.contains("altered geometry"), "{log}");
    let out =
        run(&["tss2map", "--offset", "4", "--no-propagation", "--overlap", "none", "-o", s(&map), s(&obj)]);
    assert!(!out.status.success() && stderr(&out).contains("overlap faces"), "{}", stderr(&out));
}

#[test]
fn a_holed_room_is_a_leak_with_its_lin_and_a_sealed_one_is_complete() {
    let dir = scratch("leak");
    let sealed = dir.join("room.obj");
    let log = ok(&["demo", "--shape", "room", "-o", s(&sealed)]);
    assert!(log.contains("contains 1218 points, 2432 faces"), "{log}");
    let map = dir.join("room.map");
    let log = ok(&["tss2map", "--extrude", "-o", s(&map), s(&sealed)]);
    assert!(log.contains("cells flooded from the player start; no leak"), "{log}");
    assert!(log.contains(&format!("{} is complete", s(&map))), "{log}");
    assert!(!dir.join("room.lin").exists());

    let holed = dir.join("holed.obj");
    ok(&["demo", "--shape", "holed-room", "-o", s(&holed)]);
    let map = dir.join("holed.map");
    // By default an extruded surface's holes are filled (and said so): no leak.
    let log = ok(&["tss2map", "--extrude", "-o", s(&map), s(&holed)]);
    assert!(log.contains("filled 1 holes with 2 triangles (the largest had 4 edges)"), "{log}");
    assert!(log.contains("no leak") && log.contains("is complete"), "{log}");
    // Left open, the hole leaks.
    let out = run(&["tss2map", "--extrude", "--holes", "off", "-o", s(&map), s(&holed)]);
    let log = stderr(&out);
    assert!(!out.status.success(), "{log}");
    assert!(!log.contains("is complete"), "{log}");
    let lin = dir.join("holed.lin");
    assert!(
        log.contains(&format!("tss2map - ERROR - {} leaks: the flood from the player start", s(&map))),
        "{log}"
    );
    assert!(log.contains(&format!("the path is in {}", s(&lin))), "{log}");
    // The hole: 4 edges round the middle of the +x wall (x 40, y 17, z 9 metres).
    assert!(log.contains("the surface has 1 hole, the largest 4 edges round (40.0 17.0 9.0)"), "{log}");
    assert!(log.contains("--no-leak-search"), "{log}");
    // The map is there to look at, with the path beside it: q3map2's "%f %f %f" lines.
    assert!(map.exists());
    let text = std::fs::read_to_string(&lin).unwrap();
    let points: Vec<Vec<f64>> =
        text.lines().map(|l| l.split(' ').map(|x| x.parse().unwrap()).collect()).collect();
    assert!(points.len() >= 3 && points.iter().all(|p| p.len() == 3), "{text}");
    assert!(text.lines().all(lin_line), "{text}");
    // q3map2's own .lin, of the sealed room with one hull slab taken out, has the same lines.
    let room = std::fs::read_to_string(dir.join("room.map")).unwrap();
    let cut = dir.join("hull-cut.map");
    std::fs::write(&cut, without_a_structural_brush(&room)).unwrap();
    if let Some((_, log)) = q3map2_run(&cut) {
        assert!(log.contains("leaked=yes"), "{log}");
        let theirs = std::fs::read_to_string(dir.join("hull-cut.lin")).unwrap();
        assert!(theirs.lines().count() >= 2 && theirs.lines().all(lin_line), "{theirs}");
    }
    // Turned off, the level is written and called complete, and says so.
    let log = ok(&["tss2map", "--extrude", "--holes", "off", "--no-leak-search", "-o", s(&map), s(&holed)]);
    assert!(log.contains("Leak search: not made") && log.contains("is complete"), "{log}");
}

/// A `.lin` line as q3map2 writes it (`%f %f %f`).
fn lin_line(l: &str) -> bool {
    let xs: Vec<&str> = l.split(' ').collect();
    xs.len() == 3
        && xs.iter().all(|x| {
            x.split_once('.').is_some_and(|(i, f)| {
                f.len() == 6
                    && f.bytes().all(|b| b.is_ascii_digit())
                    && i.trim_start_matches('-').bytes().all(|b| b.is_ascii_digit())
                    && !i.trim_start_matches('-').is_empty()
            })
        })
}

/// The map's text with its first structural (non-detail) worldspawn brush left out.
fn without_a_structural_brush(map: &str) -> String {
    let lines: Vec<&str> = map.lines().collect();
    let (mut depth, mut open) = (0, 0);
    for (i, l) in lines.iter().enumerate() {
        match *l {
            "{" => {
                depth += 1;
                if depth == 2 {
                    open = i;
                }
            }
            "}" => {
                if depth == 2 && !lines[open..i].iter().any(|s| s.contains("134217728")) {
                    return [&lines[..open], &lines[i + 1..]].concat().join("\n");
                }
                depth -= 1;
            }
            _ => {}
        }
    }
    panic!("no structural brush")
}

/// The planes of every side of every brush of a `.map` file, in order.
fn planes_of(path: &Path) -> Vec<(quarry_core::DVec3, f64)> {
    let text = std::fs::read_to_string(path).expect("map");
    let map = parse_map(&text).expect("the map parses");
    map.entities
        .iter()
        .flat_map(|e| &e.brushes)
        .flat_map(|b| &b.sides)
        .map(|s| s.plane().map(|p| (p.normal, p.dist)).expect("a plane"))
        .collect()
}

/// A grid of `n` x `n` text points `size` file units across with a bump in the middle.
fn grid_points(path: &Path, n: usize, size: f64) {
    let mut text = String::new();
    for j in 0..n {
        for i in 0..n {
            let (u, v) = (i as f64 / (n - 1) as f64 - 0.5, j as f64 / (n - 1) as f64 - 0.5);
            let z = size * 0.2 * (1.0 - 4.0 * (u * u + v * v)).max(0.0) + size * 0.01 * (i % 2) as f64;
            text.push_str(&format!("{} {} {}\n", u * size, v * size, z));
        }
    }
    std::fs::write(path, text).expect("write");
}

#[test]
fn engine_profiles_refuse_a_level_past_their_limits_with_the_figure() {
    let dir = scratch("engines");
    let xyz = dir.join("pit.xyz");
    ok(&["demo", "--grid", "82", "-o", s(&xyz)]);
    let map = dir.join("pit.map");
    // One prism a face (no reduction), so the level passes q3map's limits.
    let log = fails(&["convert", "--tolerance", "none", "--engine", "q3map", "-o", s(&map), s(&xyz)]);
    let error = log.lines().find(|l| l.starts_with("convert - ERROR - ")).unwrap_or_default();
    assert!(
        error.contains(" brush sides, over the limit of 131,072 of id's q3map (Quake III Arena 1.32) by "),
        "{log}"
    );
    assert!(error.ends_with(": use --engine q3map2-gtk"), "{error}");
    assert!(!map.exists(), "nothing is written past the limit");
    // GtkRadiant's q3map2 takes it; past 10,000 brushes the engine's drawn entities are named.
    let log = ok(&["convert", "--tolerance", "none", "--engine", "q3map2-gtk", "-o", s(&map), s(&xyz)]);
    assert!(log.contains("brushes: the Quake III engine draws at most 2,048 entities a frame"), "{log}");
    let tss = dir.join("pit.tss");
    ok(&["points2tss", "-o", s(&tss), s(&xyz)]);
    let log =
        fails(&["tss2map", "--tolerance", "none", "--engine", "q3map", "-o", s(&dir.join("t.map")), s(&tss)]);
    assert!(
        log.contains("of id's q3map (Quake III Arena 1.32) by ") && log.contains("use --engine q3map2-gtk"),
        "{log}"
    );
    let log = fails(&["convert", "--engine", "quake2", "-o", s(&map), s(&xyz)]);
    assert!(log.contains("expected q3map, q3map2-gtk or q3map2"), "{log}");
}

#[test]
fn valve_220_maps_have_the_quake_maps_planes() {
    let dir = scratch("valve");
    let xyz = dir.join("pit.xyz");
    ok(&["demo", "--grid", "24", "-o", s(&xyz)]);
    let (quake, valve) = (dir.join("q.map"), dir.join("v.map"));
    ok(&["convert", "-o", s(&quake), s(&xyz)]);
    let log = ok(&["convert", "--format", "valve220", "-o", s(&valve), s(&xyz)]);
    assert!(log.contains(&format!("{} is complete", s(&valve))), "{log}");
    let (q, v) = (planes_of(&quake), planes_of(&valve));
    assert!(q.len() > 1000, "{}", q.len());
    assert!(q == v, "the planes differ");
    let text = std::fs::read_to_string(&valve).expect("map");
    let map = parse_map(&text).expect("parses");
    let world = map.worldspawn().expect("worldspawn");
    assert_eq!(world.get("mapversion"), Some("220"));
    assert!(world.brushes.iter().flat_map(|b| &b.sides).all(|s| s.numbers.len() == 14));
}

#[test]
fn a_small_model_is_scaled_up_and_a_huge_survey_refused_unless_the_scale_is_given() {
    let dir = scratch("scale");
    let (small, huge, map) = (dir.join("small.xyz"), dir.join("huge.xyz"), dir.join("out.map"));
    grid_points(&small, 12, 0.15);
    let log = ok(&["convert", "-o", s(&map), s(&small)]);
    // 8 player heights (448 map units) over its 0.15 file units.
    assert!(log.contains("Scale is 2986.66"), "{log}");
    grid_points(&huge, 8, 1e7);
    let map = dir.join("huge.map");
    let log = fails(&["convert", "-o", s(&map), s(&huge)]);
    let error = log.lines().find(|l| l.starts_with("convert - ERROR - ")).unwrap_or_default();
    assert!(error.contains("the surface is 10000000 file units across"), "{log}");
    // Its 8 x 8 points are 1,428,571 apart: the pads of twice the offset widen it to 5.28e6 a side.
    assert!(error.contains("takes 0.0122 map units per file unit, where a player (56 map units) would be 4604 file units tall; nothing was written: crop the survey to at most 3801 file units across"), "{log}");
    assert!(error.ends_with(": use --scale 0.0121 or less"), "{error}");
    assert!(!map.exists());
    let log = ok(&["convert", "--scale", "0.01", "-o", s(&map), s(&huge)]);
    assert!(log.contains("Scale is 0.01 map units per unit"), "{log}");
}

#[test]
fn geometryinfo_reports_the_statistics_block_as_text_and_json() {
    let dir = scratch("geometryinfo");
    let room = dir.join("room.obj");
    ok(&["demo", "--shape", "room", "-o", s(&room)]);
    // The closed room: 40 x 32 x 16 m, 2 (40 x 32 + 40 x 16 + 32 x 16) square metres.
    let out = run(&["geometryinfo", "--no-skeleton", s(&room)]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(!text.contains("Skeleton and regions"), "{text}");
    for row in [
        format!("Statistics of {}\n", s(&room)),
        "Points        1218\n".into(),
        "Faces         2432\n".into(),
        "Dimensions    (40.0, 32.0, 16.0)\n".into(),
        "Surface Area  4864.0\n".into(),
        "Volume        20480.0\n".into(),
        "Closed              yes\n".into(),
    ] {
        assert!(text.contains(&row), "no '{row}' in\n{text}");
    }
    let out = run(&["geometryinfo", "--json", s(&room)]);
    assert!(out.status.success(), "{}", stderr(&out));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["input"], s(&room));
    assert_eq!((json["points"].as_u64(), json["faces"].as_u64()), (Some(1218), Some(2432)));
    assert_eq!(json["dimensions"], serde_json::json!([40.0, 32.0, 16.0]));
    assert!((json["area"].as_f64().unwrap() - 4864.0).abs() < 1e-9, "{json}");
    assert!((json["volume"].as_f64().unwrap() - 20480.0).abs() < 1e-9, "{json}");
    assert_eq!(json["closed"], true);
    assert!(json.get("repair").is_none());
    // A closed surface's skeleton and regions (the page's report says the same).
    let k = &json["skeleton"];
    assert!(k["segments"].as_u64().unwrap_or(0) >= 1, "{k}");
    let regions = k["regions"].as_array().expect("regions");
    let sum: f64 = regions.iter().map(|g| g["volume"].as_f64().unwrap_or(0.0)).sum();
    assert!((sum - 20480.0).abs() < 1e-6 * 20480.0, "the regions fill the room: {sum}");
    assert!((k["volume"].as_f64().unwrap_or(0.0) - 20480.0).abs() < 1e-6 * 20480.0, "{k}");
    assert!(regions.iter().all(|g| g["area"].is_number() && g.get("smallest_section").is_some()), "{k}");

    // The thesis's form, on the holed room: open, no volume.
    let holed = dir.join("holed.obj");
    ok(&["demo", "--shape", "holed-room", "-o", s(&holed)]);
    let report = dir.join("d.txt");
    let log = ok(&["geometryinfo", "--output", s(&report), s(&holed)]);
    assert!(log.contains(&format!("{} holds the report of {}", s(&report), s(&holed))), "{log}");
    let text = std::fs::read_to_string(&report).unwrap();
    assert!(text.contains("Volume        N/A\n") && text.contains("Border edges        4\n"), "{text}");
    // Repaired as a closed surface: the hole is filled, the room's volume is back.
    let out = run(&["geometryinfo", "--repair", "--closed", "--no-skeleton", "--json", s(&holed)]);
    let log = stderr(&out);
    assert!(out.status.success(), "{log}");
    assert!(log.contains("filled 1 holes with 2 triangles"), "{log}");
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["repair"]["holes"]["filled"], 1, "{json}");
    assert_eq!(json["repair"]["holes"]["triangles"], 2, "{json}");
    assert!((json["volume"].as_f64().unwrap() - 20480.0).abs() < 1e-9, "{json}");
    let out = run(&["geometryinfo", "--repair", "--closed", "--no-skeleton", s(&holed)]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("\nRepair\n") && text.contains("  1 found (0 outer rims left as they are)"),
        "{text}"
    );

    // Points: reconstructed as points2tss would, and said so.
    let xyz = dir.join("pit.xyz");
    ok(&["demo", "--grid", "24", "-o", s(&xyz)]);
    let out = run(&["geometryinfo", s(&xyz)]);
    let log = stderr(&out);
    assert!(out.status.success(), "{log}");
    assert!(
        log.contains(&format!("{} has no faces: reconstructing it as points2tss would", s(&xyz))),
        "{log}"
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("Reconstructed  terrain\n") && text.contains("Points         576\n"), "{text}");
    assert!(text.contains("Volume         N/A\n"), "{text}");
}

#[test]
fn points2tss_writes_obj_and_glb_by_the_output_s_name() {
    let dir = scratch("meshes");
    let pts = dir.join("pit.xyz");
    ok(&["demo", "--grid", "12", "-o", s(&pts)]);
    let (obj, glb) = (dir.join("pit.obj"), dir.join("pit.glb"));
    let log = ok(&["points2tss", "-o", s(&obj), s(&pts)]);
    let faces: usize =
        log.split("pit.obj contains ").nth(1).and_then(|t| t.split(' ').next()?.parse().ok()).unwrap();
    let text = std::fs::read_to_string(&obj).unwrap();
    assert_eq!(text.lines().filter(|l| l.starts_with("f ")).count(), faces, "{log}");
    assert_eq!(text.lines().filter(|l| l.starts_with("v ")).count(), 144, "every point a vertex");
    ok(&["points2tss", "-o", s(&glb), s(&pts)]);
    let bytes = std::fs::read(&glb).unwrap();
    assert_eq!(&bytes[..4], b"glTF");
    assert_eq!(u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize, bytes.len());
    let json_len = u32::from_le_bytes([bytes[12], bytes[13], bytes[14], bytes[15]]) as usize;
    let doc: serde_json::Value = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
    assert_eq!(doc["accessors"][0]["count"].as_u64(), Some(144));
    assert_eq!(doc["accessors"][1]["count"].as_u64(), Some(3 * faces as u64));
    // The OBJ reads back as the same surface: tss2map takes it like the .tss.
    let map = dir.join("pit.map");
    ok(&["tss2map", "-o", s(&map), s(&obj)]);
    assert!(std::fs::read_to_string(&map).unwrap().contains("info_player_start"));
}

#[test]
fn aasinfo_reports_what_a_bot_reaches_in_bspcs_file() {
    // bspc's .aas of the ezdxf_minimal level (crates/core/tests/aas), start from the flag
    let aas = Path::new(env!("CARGO_MANIFEST_DIR")).join("../core/tests/aas/ezdxf_minimal_r10_3dface.aas");
    let aas = aas.to_str().unwrap();
    let out = run(&["aasinfo", "--start", "75,-75,-192", "--goal", "-75 -75 -100", aas]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("Player start (75 -75 -192): bot area 10\n"), "{text}");
    assert!(
        text.contains(
            "Reached 4 of 5 grounded areas (80.0%), 639248 of 641651 square units of floor (99.6%)"
        ),
        "{text}"
    );
    assert!(text.contains("Unreached: 1 islands"), "{text}");
    assert!(text.contains("Goal (-75 -75 -100): area "), "{text}");
    assert!(stderr(&out).contains("21 areas, 9 reachabilities, 46 nodes, 1 clusters"), "{}", stderr(&out));
    // from stdin the start must be given; a file that is not an .aas is named
    let bytes = std::fs::read(aas).unwrap();
    let piped = run_with(&["aasinfo"], Some(&bytes));
    assert!(!piped.status.success() && stderr(&piped).contains("give the player start with --start X,Y,Z"));
    let log = fails(&["aasinfo", "--start", "0,0,0", env!("CARGO_MANIFEST_DIR")]);
    assert!(log.contains("cannot read"), "{log}");
    let bad = run_with(&["aasinfo", "--start", "0,0,0", "-"], Some(b"IBSP...."));
    assert!(stderr(&bad).contains("not an .aas file"), "{}", stderr(&bad));
    let log = fails(&["aasinfo", "--start", "1,2", aas]);
    assert!(log.contains("--start \"1,2\": give three numbers"), "{log}");
}
