//! Same input and options give byte-identical output at any thread count.

#![allow(clippy::unwrap_used)] // test helpers: a failure should stop the test

use quarry_core::demo::{PitOptions, pit};
use quarry_core::pipeline::{ConvertOptions, Input, convert};
use quarry_core::reconstruct::regions::Regions;

fn run(threads: usize, input: &Input) -> (Vec<u8>, Vec<u8>) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let out = pool
        .install(|| {
            convert(std::slice::from_ref(input), &ConvertOptions::default(), &mut quarry_core::NoProgress)
        })
        .unwrap();
    (out.map, out.torque_zip.unwrap())
}

#[test]
fn output_does_not_depend_on_the_thread_count() {
    // Large enough that every parallel stage splits its work into several chunks.
    let input = Input::new("demo.xyz", pit(&PitOptions { grid: 110, ..Default::default() }));
    let one = run(1, &input);
    for threads in [2, 3, 8] {
        let other = run(threads, &input);
        assert!(one.0 == other.0, "map differs at {threads} threads");
        assert!(one.1 == other.1, "torque zip differs at {threads} threads");
    }
}

#[test]
fn the_closed_path_does_not_depend_on_the_thread_count() {
    // Past the 3D Delaunay's parallel threshold, so its threads insert side by side.
    use quarry_core::demo::{TunnelOptions, tunnel_points};
    let n = quarry_core::reconstruct::delaunay3::Delaunay3Options::DEFAULT_PARALLEL_MIN_POINTS + 5_000;
    let t = tunnel_points(&TunnelOptions::with_points(n));
    let input = Input::new("tunnels.xyz", t.to_xyz());
    let one = run(1, &input);
    let three = run(3, &input);
    assert!(one.0 == three.0, "closed map differs at 3 threads");
    assert!(one.1 == three.1, "closed torque zip differs at 3 threads");
}

#[test]
fn output_in_k_d_regions_does_not_depend_on_the_thread_count() {
    // Regions of 1,000 points: 16 leaves meshed in parallel, merged in leaf order.
    let input = Input::new("demo.xyz", pit(&PitOptions { grid: 125, ..Default::default() }));
    let mut opts = ConvertOptions::default();
    (opts.regions, opts.torque) = (Regions::MaxPoints(1000), false);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| convert(std::slice::from_ref(&input), &opts, &mut quarry_core::NoProgress)).unwrap()
    };
    let one = run(1);
    assert!(one.stats.regions >= 15, "{} regions", one.stats.regions);
    // The same level as in one piece.
    let mut whole = opts.clone();
    whole.regions = Regions::Off;
    let serial = convert(std::slice::from_ref(&input), &whole, &mut quarry_core::NoProgress).unwrap();
    assert_eq!(serial.stats.regions, 0);
    assert!(one.map == serial.map, "regions changed the map");
    for threads in [2, 3, 8] {
        let other = run(threads);
        assert_eq!(other.stats.regions, one.stats.regions);
        assert!(one.map == other.map, "map in regions differs at {threads} threads");
    }
}
