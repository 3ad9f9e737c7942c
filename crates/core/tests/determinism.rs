//! Same input and options give byte-identical output at any thread count.

#![allow(clippy::unwrap_used)] // test helpers: a failure should stop the test

use quarry_core::demo::{PitOptions, pit};
use quarry_core::pipeline::{ConvertOptions, Input, convert};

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
