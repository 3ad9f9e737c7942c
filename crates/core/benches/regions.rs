//! k-d regions (thesis 2.4) against one piece, on 1 and 2 threads: the 2.5D mesh
//! (`reconstruct::terrain`, Delaunay and peeling) of the 78,690-point Kirra scan
//! `points/kirra_pit_cloud_semicolon.xyz` of the corpus beside the project, or, when
//! the corpus is absent, the demo pit at grid 280 (78,400 points): the first line on
//! stderr says which. Every configuration gives the same faces (checked once here, and
//! in the tests); only the time differs.
//!
//! Figures: docs/benchmarks.md (never asserted).
//!
//! `cargo bench -p quarry-core --bench regions`
//! (the 1M-point demo pit: `cargo run --release -p quarry-core --example regions -- pit:1000`)

mod common;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use quarry_core::cloud::{self, CombineOptions};
use quarry_core::demo::{self, PitOptions};
use quarry_core::read::{self, ReadOptions};
use quarry_core::reconstruct::regions::{RegionOptions, terrain_in_regions};
use quarry_core::reconstruct::{TerrainOptions, terrain};
use quarry_core::{DVec3, Survey};
use std::hint::black_box;

const SCAN: &str =
    concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data/points/kirra_pit_cloud_semicolon.xyz");

/// The reference cloud: the scan when the corpus is there, else the demo at grid 280.
fn reference() -> Vec<DVec3> {
    let survey = match std::fs::read(SCAN) {
        Ok(bytes) => {
            eprintln!("regions bench: the 78,690-point Kirra scan ({SCAN})");
            read::read("kirra_pit_cloud_semicolon.xyz", &bytes, &ReadOptions::default())
                .expect("the scan reads")
        }
        Err(_) => {
            eprintln!("regions bench: corpus absent ({SCAN}); using demo::pit grid 280 (78,400 points)");
            let vertices = demo::pit_points(&PitOptions { grid: 280, ..PitOptions::default() });
            Survey { vertices, ..Survey::default() }
        }
    };
    cloud::combine(&[survey], &CombineOptions::default()).points
}

fn regions(c: &mut Criterion) {
    let points = reference();
    let opts = TerrainOptions::default();
    let (whole, _) = terrain(&points, &opts).expect("it triangulates");
    // 4 leaves (about two per core) and 16.
    let sizes = [20_000usize, 5_000];
    for &max in &sizes {
        let (split, stats, _) =
            terrain_in_regions(&points, &opts, &RegionOptions::with_max_points(max)).expect("regions");
        assert!(split == whole, "regions of {max} changed the faces");
        eprintln!(
            "regions bench: {} points, {} faces; regions of {max}: {} leaves, {} border points, {} widened",
            points.len(),
            whole.triangles.len(),
            stats.leaves,
            stats.border_points,
            stats.widened
        );
    }
    let mut g = c.benchmark_group("regions_scan");
    g.throughput(Throughput::Elements(points.len() as u64));
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a thread pool");
        g.bench_with_input(BenchmarkId::new("whole", threads), &points, |b, p| {
            b.iter(|| pool.install(|| terrain(black_box(p), &opts)))
        });
        for &max in &sizes {
            let r = RegionOptions::with_max_points(max);
            g.bench_with_input(BenchmarkId::new(format!("regions_{max}"), threads), &points, |b, p| {
                b.iter(|| pool.install(|| terrain_in_regions(black_box(p), &opts, &r)))
            });
        }
    }
    g.finish();
}

criterion_group! { name = benches; config = common::config(); targets = regions }
criterion_main!(benches);
