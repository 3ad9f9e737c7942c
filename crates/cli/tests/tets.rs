//! `quarry tss2tets`: the thesis's form and the short ones, each format read back
//! (counts and volume), open surfaces refused with their border, points reconstructed.

#![allow(clippy::unwrap_used)] // tests may unwrap what they built

mod common;

use common::*;
use std::path::Path;

/// The volume of tetrahedra given by their corners' indices into `points`.
fn volume(points: &[[f64; 3]], tets: &[[usize; 4]]) -> f64 {
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    tets.iter()
        .map(|t| {
            let [a, b, c, d] = t.map(|i| points[i]);
            let (u, v, w) = (sub(b, a), sub(c, a), sub(d, a));
            let det = u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0])
                + u[2] * (v[0] * w[1] - v[1] * w[0]);
            assert!(det > 0.0, "tetrahedron {t:?} is not positive");
            det / 6.0
        })
        .sum()
}

fn numbers(line: &str) -> Vec<f64> {
    line.split_whitespace().map(|x| x.parse().unwrap()).collect()
}

/// A TetGen pair: points and tetrahedra.
fn read_tetgen(node: &Path, ele: &Path) -> (Vec<[f64; 3]>, Vec<[usize; 4]>) {
    let node = std::fs::read_to_string(node).unwrap();
    let ele = std::fs::read_to_string(ele).unwrap();
    let data = |t: &str| {
        t.lines().filter(|l| !l.starts_with('#') && !l.trim().is_empty()).map(numbers).collect::<Vec<_>>()
    };
    let (n, e) = (data(&node), data(&ele));
    assert_eq!(n[0][1..], [3.0, 0.0, 0.0]);
    assert_eq!(e[0][1..], [4.0, 0.0]);
    let points: Vec<[f64; 3]> = n[1..].iter().map(|r| [r[1], r[2], r[3]]).collect();
    let tets: Vec<[usize; 4]> = e[1..].iter().map(|r| [r[1], r[2], r[3], r[4]].map(|x| x as usize)).collect();
    assert_eq!(points.len(), n[0][0] as usize);
    assert_eq!(tets.len(), e[0][0] as usize);
    (points, tets)
}

/// A legacy VTK unstructured grid of tetrahedra.
fn read_vtk(text: &str) -> (Vec<[f64; 3]>, Vec<[usize; 4]>) {
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "# vtk DataFile Version 3.0");
    assert_eq!(lines[3], "DATASET UNSTRUCTURED_GRID");
    let np: usize =
        lines[4].strip_prefix("POINTS ").unwrap().strip_suffix(" double").unwrap().parse().unwrap();
    let points: Vec<[f64; 3]> =
        lines[5..5 + np].iter().map(|l| numbers(l)).map(|r| [r[0], r[1], r[2]]).collect();
    let cells = numbers(lines[5 + np].strip_prefix("CELLS ").unwrap());
    let nc = cells[0] as usize;
    assert_eq!(cells[1] as usize, 5 * nc);
    let tets: Vec<[usize; 4]> = lines[6 + np..6 + np + nc]
        .iter()
        .map(|l| {
            let r = numbers(l);
            assert_eq!(r[0], 4.0);
            [r[1], r[2], r[3], r[4]].map(|x| x as usize)
        })
        .collect();
    assert_eq!(lines[6 + np + nc], format!("CELL_TYPES {nc}"));
    assert!(lines[7 + np + nc..].iter().all(|&l| l == "10"));
    assert_eq!(lines.len(), 7 + np + 2 * nc);
    (points, tets)
}

fn figure(log: &str, before: &str) -> f64 {
    let at = log.find(before).unwrap_or_else(|| panic!("no '{before}' in {log}")) + before.len();
    log[at..].split(|c: char| !(c.is_ascii_digit() || c == '.')).next().unwrap().parse().unwrap()
}

/// The demo room (40 x 32 x 16 m): the thesis's form, the TetGen pair and VTK on
/// stdout, all with the room's volume and the counts the status line gives.
#[test]
fn the_room_round_trips_through_every_format() {
    let dir = scratch("tets-room");
    let room = dir.join("room.obj");
    ok(&["demo", "--shape", "room", "-o", s(&room)]);
    let exact = 40.0 * 32.0 * 16.0;

    // The thesis's form: --output d.tets (legacy VTK).
    let tets = dir.join("d.tets");
    let log = ok(&["tss2tets", "--output", s(&tets), s(&room)]);
    assert!(log.contains("encloses 20480.000000 cubic units"), "{log}");
    assert!(log.contains(&format!("{} is complete", s(&tets))), "{log}");
    let (p, t) = read_vtk(&std::fs::read_to_string(&tets).unwrap());
    assert!((volume(&p, &t) - exact).abs() < 1e-9 * exact, "{}", volume(&p, &t));
    assert_eq!(figure(&log, "Tetrahedralizing: radius-edge ratio at most "), 2.0);
    assert!(log.contains(&format!("{} tetrahedra on {} points", t.len(), p.len())), "{log}");
    assert!(figure(&log, "radius-edge ratio at most ") <= 2.0, "{log}");

    // The TetGen pair, named by either file; the same tetrahedra.
    let ele = dir.join("room.ele");
    let log2 = ok(&["tss2tets", "-o", s(&ele), s(&room)]);
    assert!(log2.contains("room.node and") && log2.contains("room.ele are complete"), "{log2}");
    let (p2, t2) = read_tetgen(&dir.join("room.node"), &ele);
    assert_eq!((p2.len(), t2.len()), (p.len(), t.len()));
    assert_eq!(t2, t);

    // VTK on stdout, unrefined with -q none: fewer tetrahedra, the same volume.
    let out = run(&["tss2tets", "-q", "none", s(&room)]);
    assert!(out.status.success(), "{}", stderr(&out));
    let (p3, t3) = read_vtk(&String::from_utf8_lossy(&out.stdout));
    assert!(t3.len() < t.len(), "{} vs {}", t3.len(), t.len());
    assert!((volume(&p3, &t3) - exact).abs() < 1e-9 * exact);
    assert!(stderr(&out).contains("no quality refinement (-q none)"));
}

#[test]
fn an_open_surface_is_refused_naming_the_file_and_its_border() {
    let dir = scratch("tets-open");
    let holed = dir.join("holed.obj");
    ok(&["demo", "--shape", "holed-room", "-o", s(&holed)]);
    let log = fails(&["tss2tets", "-o", s(&dir.join("h.vtk")), s(&holed)]);
    assert!(log.contains(&format!("{} is not a closed surface (4 border edges)", s(&holed))), "{log}");
    assert!(log.contains("close it and run tss2tets again"), "{log}");
    assert!(!dir.join("h.vtk").exists());
    let log = fails(&["tss2tets", "-o", s(&dir.join("h.txt")), s(&holed)]);
    assert!(log.contains(".vtk or .tets (legacy VTK), .node or .ele (TetGen)"), "{log}");
}

/// A point file is reconstructed first (as points2tss does), and says so.
#[test]
fn points_are_reconstructed_then_filled() {
    let dir = scratch("tets-points");
    let xyz = dir.join("tunnels.xyz");
    let log = ok(&["demo", "--shape", "tunnels", "--points", "3000", "-o", s(&xyz)]);
    let exact = figure(&log, "the solid encloses ");
    let node = dir.join("t.node");
    let log = ok(&["tss2tets", "--method", "closed", "-o", s(&node), s(&xyz)]);
    assert!(log.contains("tunnels.xyz has no faces: reconstructing its surface as points2tss does"), "{log}");
    let (p, t) = read_tetgen(&node, &dir.join("t.ele"));
    let v = volume(&p, &t);
    let enclosed = figure(&log, "the surface encloses ");
    assert!((v - enclosed).abs() < 1e-6 * enclosed, "{v} vs {enclosed}");
    assert!((v - exact).abs() < 0.05 * exact, "{v} vs the generator's {exact}");
}
