use super::*;
use crate::solid::{Surface, box_brush};

fn block(lo: [f64; 3], hi: [f64; 3]) -> Brush {
    box_brush(DVec3::from_array(lo), DVec3::from_array(hi), [Surface::Hidden; 6], false)
}

#[test]
fn points_boxes_and_traces_on_two_blocks() {
    let tree = BrushTree::new(&[block([0.0; 3], [10.0; 3]), block([10.0, 0.0, 0.0], [20.0, 10.0, 10.0])]);
    assert_eq!(tree.len(), 2);
    assert_eq!(tree.solid_at(DVec3::splat(5.0)), Some(0));
    assert_eq!(tree.solid_at(DVec3::new(15.0, 5.0, 5.0)), Some(1));
    // On the shared face: the lower-numbered brush.
    assert_eq!(tree.solid_at(DVec3::new(10.0, 5.0, 5.0)), Some(0));
    assert_eq!(tree.solid_at(DVec3::new(5.0, 5.0, 10.5)), None);
    // A box resting on the top is clear; one sunk into it is not.
    assert!(tree.box_is_clear(&Aabb { min: DVec3::new(1.0, 1.0, 10.0), max: DVec3::new(3.0, 3.0, 12.0) }));
    let sunk = Aabb { min: DVec3::new(8.0, 1.0, 9.0), max: DVec3::new(12.0, 3.0, 12.0) };
    let mut hit = Vec::new();
    let _ = tree.boxes_touching(&sunk, |i| {
        hit.push(i);
        ControlFlow::Continue(())
    });
    assert_eq!(hit, vec![0, 1]);
    // A ray down onto brush 1 and a ray that misses.
    let h = tree.ray(DVec3::new(15.0, 5.0, 30.0), -DVec3::Z, 100.0).unwrap();
    assert_eq!((h.brush, h.normal), (1, DVec3::Z));
    assert!((h.fraction * 100.0 - 20.0).abs() < 1e-9);
    assert!(tree.ray(DVec3::new(25.0, 5.0, 30.0), -DVec3::Z, 100.0).is_none());
    // A box of half size 2 sliding along x at z = 11 clears the top (resting on it is free)...
    assert!(
        tree.trace(DVec3::new(-5.0, 5.0, 12.0), DVec3::new(25.0, 5.0, 12.0), DVec3::splat(2.0)).is_none()
    );
    // ...and at z = 11 it meets the first block's side at x = -2.
    let h = tree.trace(DVec3::new(-5.0, 5.0, 11.0), DVec3::new(25.0, 5.0, 11.0), DVec3::splat(2.0)).unwrap();
    assert_eq!((h.brush, h.normal), (0, -DVec3::X));
    assert!((h.fraction * 30.0 - 3.0).abs() < 1e-9);
    // Starting inside: fraction 0.
    let h = tree.trace(DVec3::splat(5.0), DVec3::splat(50.0), DVec3::ZERO).unwrap();
    assert_eq!((h.brush, h.fraction), (0, 0.0));
}

/// A closed box room of 16-unit walls, 512 across, optionally with a hole in its floor.
fn room(hole: bool) -> Vec<Brush> {
    let mut v = vec![
        block([0.0, 0.0, 496.0], [512.0, 512.0, 512.0]),
        block([0.0, 0.0, 0.0], [16.0, 512.0, 512.0]),
        block([496.0, 0.0, 0.0], [512.0, 512.0, 512.0]),
        block([0.0, 0.0, 0.0], [512.0, 16.0, 512.0]),
        block([0.0, 496.0, 0.0], [512.0, 512.0, 512.0]),
    ];
    if hole {
        // The floor in four pieces round a 10 x 10 hole at (300..310, 100..110).
        v.push(block([0.0, 0.0, 0.0], [300.0, 512.0, 16.0]));
        v.push(block([310.0, 0.0, 0.0], [512.0, 512.0, 16.0]));
        v.push(block([300.0, 0.0, 0.0], [310.0, 100.0, 16.0]));
        v.push(block([300.0, 110.0, 0.0], [310.0, 512.0, 16.0]));
    } else {
        v.push(block([0.0, 0.0, 0.0], [512.0, 512.0, 16.0]));
    }
    v
}

#[test]
fn a_sealed_room_does_not_leak_and_a_holed_one_does() {
    let domain = Aabb { min: DVec3::splat(-64.0), max: DVec3::splat(576.0) };
    let start = DVec3::new(256.0, 256.0, 100.0);
    let q = |refine: &'static [Refine]| LeakQuery {
        start,
        domain,
        outside: Outside::Boundary,
        refine,
        blockers: None,
        within: &[],
    };
    let sealed = BrushTree::new(&room(false));
    let s = find_leak(&sealed, &q(&[]), &LeakOptions::default()).unwrap();
    assert!(s.leak.is_none());
    assert!(s.flooded > 0 && s.cells > s.flooded);
    // A 10-unit hole is narrower than the 32-unit cells: found only where refined.
    let holed = BrushTree::new(&room(true));
    assert!(find_leak(&holed, &q(&[]), &LeakOptions::default()).unwrap().leak.is_none());
    static HOLE: [Refine; 1] = [Refine {
        bounds: Aabb { min: DVec3::new(290.0, 90.0, -10.0), max: DVec3::new(320.0, 120.0, 26.0) },
        cell: 2.5,
    }];
    let s = find_leak(&holed, &q(&HOLE), &LeakOptions::default()).unwrap();
    let path = s.leak.unwrap().path;
    assert_eq!(*path.last().unwrap(), start);
    // The path goes down through the hole: it crosses z = 8 (mid-floor) inside it.
    let crossing = path.windows(2).find(|w| (w[0].z - 8.0) * (w[1].z - 8.0) <= 0.0).unwrap();
    for p in crossing {
        assert!(p.x > 300.0 && p.x < 310.0 && p.y > 100.0 && p.y < 110.0, "{crossing:?}");
    }
    // Every point of the path is in empty space, and every step is free.
    for w in path.windows(2) {
        assert!(tree_free(&holed, w[0], w[1]), "{w:?}");
    }
}

fn tree_free(t: &BrushTree, a: DVec3, b: DVec3) -> bool {
    t.solid_at(a).is_none() && t.trace(a, b, DVec3::ZERO).is_none()
}

#[test]
fn the_start_must_be_in_empty_space_inside_the_domain() {
    let tree = BrushTree::new(&room(false));
    let domain = Aabb { min: DVec3::splat(-64.0), max: DVec3::splat(576.0) };
    let q = |start| LeakQuery {
        start,
        domain,
        outside: Outside::Boundary,
        refine: &[],
        blockers: None,
        within: &[],
    };
    assert_eq!(
        find_leak(&tree, &q(DVec3::new(100.0, 100.0, 8.0)), &LeakOptions::default()),
        Err(LeakError::StartInSolid { start: DVec3::new(100.0, 100.0, 8.0), brush: 5 })
    );
    assert!(matches!(
        find_leak(&tree, &q(DVec3::splat(1000.0)), &LeakOptions::default()),
        Err(LeakError::StartOutside(_))
    ));
}
