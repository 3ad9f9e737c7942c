use super::*;

/// The three map points of a side with outward normal `n` at distance `d`
/// (normal = (p2 - p0) x (p1 - p0)).
fn side(n: DVec3, d: f64) -> [DVec3; 3] {
    let n = n.normalize();
    let q = n * d;
    let u = n.any_orthonormal_vector();
    let v = n.cross(u);
    [q, q + v * 64.0, q + u * 64.0]
}

fn block(lo: [f64; 3], hi: [f64; 3]) -> Vec<[DVec3; 3]> {
    let (lo, hi) = (DVec3::from_array(lo), DVec3::from_array(hi));
    vec![
        side(-DVec3::X, -lo.x),
        side(DVec3::X, hi.x),
        side(-DVec3::Y, -lo.y),
        side(DVec3::Y, hi.y),
        side(-DVec3::Z, -lo.z),
        side(DVec3::Z, hi.z),
    ]
}

/// A closed room 1024 x 512 inside, floor top at z = 16, ceiling at 496, plus `extra`.
fn room(extra: Vec<Vec<[DVec3; 3]>>) -> BrushTree {
    let mut v = vec![
        block([0.0, 0.0, 0.0], [1024.0, 512.0, 16.0]),
        block([0.0, 0.0, 496.0], [1024.0, 512.0, 512.0]),
        block([-16.0, 0.0, 0.0], [0.0, 512.0, 512.0]),
        block([1024.0, 0.0, 0.0], [1040.0, 512.0, 512.0]),
        block([-16.0, -16.0, 0.0], [1040.0, 0.0, 512.0]),
        block([-16.0, 512.0, 0.0], [1040.0, 528.0, 512.0]),
    ];
    v.extend(extra);
    BrushTree::from_sides(v)
}

fn run(tree: &BrushTree, p: &mut Player, intent: Intent, seconds: f64) {
    for _ in 0..(seconds / TICK).round() as usize {
        p.tick(tree, &intent, TICK);
        assert!(p.is_clear(tree), "the box went into a brush at {}", p.origin);
    }
}

fn feet(p: &Player) -> f64 {
    p.origin.z + MINS.z
}

const AHEAD: Intent = Intent { forward: 1.0, right: 0.0, jump: false, yaw: 0.0 };

#[test]
fn falls_onto_the_floor_and_stands_on_it() {
    let tree = room(Vec::new());
    let mut p = Player::spawn(&tree, DVec3::new(100.0, 256.0, 200.0));
    assert!(!p.stuck && p.ground.is_none());
    // 160 units take sqrt(2 * 160 / 800) = 0.63 s to fall.
    run(&tree, &mut p, Intent::default(), 0.6);
    assert!(p.ground.is_none() && feet(&p) > 16.0, "still falling at 0.6 s: feet {}", feet(&p));
    run(&tree, &mut p, Intent::default(), 0.1);
    assert_eq!(p.ground, Some(DVec3::Z));
    assert!((feet(&p) - 16.0).abs() < 0.05, "feet at {}", feet(&p));
    run(&tree, &mut p, Intent::default(), 1.0);
    assert_eq!(p.velocity, DVec3::ZERO);
    assert!((p.eye().z - (16.0 + 24.0 + VIEW_HEIGHT)).abs() < 0.05, "eye 50 units above the feet");
}

#[test]
fn runs_at_quake_speed_and_stops_when_let_go() {
    let tree = room(Vec::new());
    let mut p = Player::spawn(&tree, DVec3::new(100.0, 256.0, 41.0));
    run(&tree, &mut p, Intent::default(), 0.2);
    let x0 = p.origin.x;
    run(&tree, &mut p, AHEAD, 1.0);
    assert!((p.velocity.x - SPEED).abs() < 0.5 && p.velocity.y.abs() < 1e-9, "{}", p.velocity);
    // Friction and acceleration of Quake III: about 0.3 s to full speed.
    let ran = p.origin.x - x0;
    assert!((250.0..320.0).contains(&ran), "ran {ran} units in a second");
    run(&tree, &mut p, Intent::default(), 0.5);
    assert_eq!(p.velocity, DVec3::ZERO);
    // Strafing right faces +x, moves -y.
    run(&tree, &mut p, Intent { right: 1.0, ..Intent::default() }, 0.5);
    assert!(p.velocity.y < -300.0 && p.velocity.x.abs() < 1e-9, "{}", p.velocity);
}

#[test]
fn walks_up_steps_of_16_units_but_not_a_ledge_of_24() {
    // Five steps of 16 up, 48 deep each, from x = 200.
    let steps: Vec<_> = (0..5)
        .map(|k| {
            let x = 200.0 + 48.0 * f64::from(k);
            block([x, 0.0, 16.0], [1024.0, 256.0, 32.0 + 16.0 * f64::from(k)])
        })
        .collect();
    let tree = room(steps);
    let mut p = Player::spawn(&tree, DVec3::new(100.0, 128.0, 41.0));
    run(&tree, &mut p, AHEAD, 2.5);
    assert_eq!(p.ground, Some(DVec3::Z));
    assert!((feet(&p) - 96.0).abs() < 0.05, "on the top step: feet at {}", feet(&p));
    assert!(p.origin.x > 600.0, "went on along the top: x {}", p.origin.x);

    let ledge = room(vec![block([200.0, 0.0, 16.0], [1024.0, 512.0, 40.0])]);
    let mut p = Player::spawn(&ledge, DVec3::new(100.0, 256.0, 41.0));
    run(&ledge, &mut p, AHEAD, 1.5);
    assert!((feet(&p) - 16.0).abs() < 0.05, "stays down: feet at {}", feet(&p));
    assert!((p.origin.x - (200.0 - 15.0)).abs() < 0.1, "against the ledge: x {}", p.origin.x);
    // It jumps up it.
    run(&ledge, &mut p, Intent { jump: true, ..AHEAD }, 1.0);
    assert!((feet(&p) - 40.0).abs() < 0.05 && p.origin.x > 220.0, "jumped up: {}", p.origin);
}

#[test]
fn slides_along_a_wall_it_runs_into_at_an_angle() {
    let tree = room(Vec::new());
    let mut p = Player::spawn(&tree, DVec3::new(900.0, 100.0, 41.0));
    let y0 = p.origin.y;
    // North-east, into the east wall at x = 1024.
    run(&tree, &mut p, Intent { yaw: std::f64::consts::FRAC_PI_4, ..AHEAD }, 1.0);
    assert!((p.origin.x - (1024.0 - 15.0)).abs() < 0.1, "at the wall: x {}", p.origin.x);
    assert!(p.origin.y - y0 > 150.0, "slid north along it: {} units", p.origin.y - y0);
}

/// A ramp up in +x from x = 200, rising `rise` over 256, 256 wide, on the floor.
fn ramp(rise: f64) -> Vec<[DVec3; 3]> {
    let slope = DVec3::new(-rise, 0.0, 256.0).normalize();
    vec![
        side(-DVec3::Z, -16.0),
        side(DVec3::X, 456.0),
        side(-DVec3::Y, 0.0),
        side(DVec3::Y, 256.0),
        side(slope, slope.dot(DVec3::new(200.0, 0.0, 16.0))),
    ]
}

#[test]
fn walks_up_a_30_degree_ramp_but_not_a_55_degree_one() {
    let rise = 256.0 * 30f64.to_radians().tan();
    let tree = room(vec![ramp(rise), block([456.0, 0.0, 16.0], [1024.0, 256.0, 16.0 + rise])]);
    let mut p = Player::spawn(&tree, DVec3::new(100.0, 128.0, 41.0));
    run(&tree, &mut p, AHEAD, 2.0);
    assert!((feet(&p) - (16.0 + rise)).abs() < 0.05, "up on the top: feet {} of {}", feet(&p), 16.0 + rise);

    let rise = 256.0 * 55f64.to_radians().tan();
    let tree = room(vec![ramp(rise)]);
    let mut p = Player::spawn(&tree, DVec3::new(100.0, 128.0, 41.0));
    run(&tree, &mut p, AHEAD, 2.0);
    assert!(feet(&p) < 16.0 + STEP + 1.0, "slid back down: feet {}", feet(&p));
}

#[test]
fn a_jump_rises_45_units() {
    let tree = room(Vec::new());
    let mut p = Player::spawn(&tree, DVec3::new(100.0, 256.0, 41.0));
    run(&tree, &mut p, Intent::default(), 0.2);
    let mut top = feet(&p);
    for _ in 0..100 {
        run(&tree, &mut p, Intent { jump: true, ..Intent::default() }, TICK);
        top = top.max(feet(&p));
    }
    // 270^2 / (2 * 800) = 45.6 above the floor, less a tick's worth of discreteness.
    assert!((top - 16.0 - 45.6).abs() < 1.5, "peak at {}", top - 16.0);
    assert_eq!(p.ground, Some(DVec3::Z), "landed");
    // Held, jump does not repeat until let go.
    let z = feet(&p);
    run(&tree, &mut p, Intent { jump: true, ..Intent::default() }, 0.3);
    assert!((feet(&p) - z).abs() < 0.05);
}

#[test]
fn a_spawn_sunk_into_the_floor_is_lifted_out_and_a_hole_respawns() {
    let tree = room(Vec::new());
    let p = Player::spawn(&tree, DVec3::new(100.0, 256.0, 30.0));
    assert!(!p.stuck && p.is_clear(&tree) && feet(&p) >= 16.0 && feet(&p) < 17.0, "{}", p.origin);
    // Buried deep: stuck, never a panic.
    let p = Player::spawn(&tree, DVec3::new(100.0, 256.0, -200.0));
    assert!(p.origin.z == -200.0 || p.is_clear(&tree));

    // A floor with a 200-unit hole: the player falls through and is put back.
    let open = BrushTree::from_sides(vec![
        block([0.0, 0.0, 0.0], [400.0, 512.0, 16.0]),
        block([600.0, 0.0, 0.0], [1024.0, 512.0, 16.0]),
    ]);
    let start = DVec3::new(500.0, 256.0, 100.0);
    let mut w = Walker::new(&open, start);
    // 156 units down to a player's height under the brushes: 0.62 s.
    for _ in 0..36 {
        w.advance(&open, &Intent::default(), 1.0 / 60.0);
    }
    assert_eq!(w.respawns, 0);
    for _ in 0..4 {
        w.advance(&open, &Intent::default(), 1.0 / 60.0);
    }
    assert_eq!(w.respawns, 1, "fell out once in 0.67 s");
    assert!((w.player.origin - start).length() < 5.0, "put back at the start: {}", w.player.origin);
}

#[test]
fn frames_become_whole_ticks() {
    let tree = room(Vec::new());
    let mut w = Walker::new(&tree, DVec3::new(100.0, 256.0, 41.0));
    assert_eq!(w.advance(&tree, &AHEAD, 0.02), 2);
    assert_eq!(w.advance(&tree, &AHEAD, 0.004), 1, "the carried 4 ms make a tick");
    assert_eq!(w.advance(&tree, &AHEAD, 60.0), MAX_TICKS, "a stall catches up 0.2 s only");
    // The same ticks give the same path, whatever frames they came in.
    let mut a = Walker::new(&tree, DVec3::new(100.0, 256.0, 41.0));
    let mut b = a;
    for _ in 0..50 {
        a.advance(&tree, &AHEAD, TICK * 4.0);
    }
    for _ in 0..200 {
        b.advance(&tree, &AHEAD, TICK);
    }
    assert_eq!(a.ticks, b.ticks);
    assert_eq!(a.player, b.player);
}
