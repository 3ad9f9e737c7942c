//! The walkthrough's player on real levels: spawned at the level's `info_player_start`,
//! run in every direction against the brushes the level writes, it never enters a
//! brush, never falls out, and ends standing on a floor.

#![allow(clippy::unwrap_used)] // test helpers: a failure should stop the test

use quarry_core::DVec3;
use quarry_core::bsp::walk::{Intent, MAXS, MINS, TICK, Walker};
use quarry_core::bsp::{BrushTree, player_start};
use quarry_core::demo::{self, PitOptions, TunnelOptions};
use quarry_core::pipeline::{ConvertOptions, Input, convert};

fn level(name: &str, bytes: Vec<u8>) -> (BrushTree, DVec3, f64) {
    let mut opts = ConvertOptions::default();
    opts.torque = false;
    let out = convert(&[Input::new(name, bytes)], &opts, &mut quarry_core::NoProgress).unwrap();
    assert!(out.leak.is_none(), "{name} is sealed");
    let tree = BrushTree::new(&out.level.brushes);
    (tree, player_start(&out.level).unwrap(), out.level.units.scale)
}

/// Where one heading of [`tour`] ended.
struct End {
    /// Feet height at the end.
    feet: f64,
    /// On a floor at the end.
    standing: bool,
    /// Farthest from the start, plan distance.
    far: f64,
}

/// Run 8 headings for `seconds` each from the start (a fresh spawn each): the box never
/// enters a brush and the player never falls out of the level.
fn tour(tree: &BrushTree, start: DVec3, seconds: f64) -> Vec<End> {
    (0..8)
        .map(|k| {
            let mut w = Walker::new(tree, start);
            assert!(!w.player.stuck, "spawned free at {start}");
            let yaw = f64::from(k) * std::f64::consts::FRAC_PI_4;
            let intent = Intent { forward: 1.0, yaw, ..Intent::default() };
            let mut far = 0.0f64;
            for _ in 0..(seconds / TICK) as usize {
                w.advance(tree, &intent, TICK);
                assert!(
                    w.player.is_clear(tree),
                    "heading {k}: the box went into a brush at {}",
                    w.player.origin
                );
                far = far.max((w.player.origin - start).truncate().length());
            }
            assert_eq!(w.respawns, 0, "heading {k}: fell out of the level");
            let end = End { feet: w.player.origin.z + MINS.z, standing: w.player.ground.is_some(), far };
            eprintln!(
                "heading {k}: ran {:.0}, ends at {} standing {}",
                end.far, w.player.origin, end.standing
            );
            end
        })
        .collect()
}

#[test]
fn the_player_walks_the_demo_pit_on_its_benches() {
    let (tree, start, scale) =
        level("demo-pit.xyz", demo::pit(&PitOptions { grid: 60, ..Default::default() }));
    let ends = tour(&tree, start, 4.0);
    // Over the pit floor and up and down its benches, always on a floor at the end,
    // never below the level's lowest brush.
    assert!(ends.iter().all(|e| e.standing && e.feet > tree.bounds().min.z), "every heading ends standing");
    let far = ends.iter().map(|e| e.far).fold(0.0, f64::max);
    assert!(far > 600.0, "ran {far} units (at {scale} units a metre) in 4 s");
}

#[test]
fn the_player_walks_inside_a_drift_of_the_mine() {
    let mine = demo::tunnels(&TunnelOptions::with_points(6_813));
    let (tree, start, scale) = level("demo-mine.xyz", mine);
    let ends = tour(&tree, start, 3.0);
    // The start is in a drift, not the shaft's sump a player cannot climb out of: most
    // headings end standing on the start's level, one runs on for 10 m and more (a
    // heading may reach the open shaft and fall down it, as a player would).
    let floor = start.z - 32.0; // the start is 32 units over its floor
    let on_level: Vec<&End> = ends.iter().filter(|e| e.standing && (e.feet - floor).abs() < scale).collect();
    assert!(on_level.len() >= 6, "{} of 8 headings end on the start's level", on_level.len());
    let far = on_level.iter().map(|e| e.far).fold(0.0, f64::max);
    assert!(far > 10.0 * scale, "ran {far} units along the drift");
    assert!(MAXS.z - MINS.z < 4.0 * scale, "the player fits the 4 m drift");
}
