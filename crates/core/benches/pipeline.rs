//! The pipeline, stage by stage, on the benchmark reference: the 78,690-point open-pit
//! scan `points/kirra_pit_cloud_semicolon.xyz` of the corpus beside the project (the
//! size of the thesis's Cove Pit case), or, when the corpus is absent, the demo pit at
//! grid 280 (78,400 points) - the first line on stderr says which. Then the whole
//! `convert` on seeded demo pits growing by x4 (grid 40, 80, 160).
//!
//! Goals (docs/benchmarks.md; never asserted): the whole path <= 0.5 s; extrusion and
//! writing of the ~157k-face surface >= 5x faster than ELF32bit's obj2map.py.
//!
//! `cargo bench -p quarry-core --bench pipeline`

mod common;

use criterion::{BatchSize, BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use quarry_core::NoProgress;
use quarry_core::bsp::{self, BrushTree, LeakOptions};
use quarry_core::cloud::{self, CombineOptions};
use quarry_core::demo::{self, PitOptions};
use quarry_core::mesh;
use quarry_core::pipeline::{self, ConvertOptions, Input};
use quarry_core::read::{self, ReadOptions};
use quarry_core::reconstruct::{self, TerrainOptions};
use quarry_core::solid::{self, OverlapHandler, OverlapOptions, SolidOptions};
use quarry_core::write::torque::{self, TorqueOptions};
use quarry_core::write::{MapOptions, quake3};
use std::hint::black_box;
use std::path::Path;

const SCAN: &str =
    concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data/points/kirra_pit_cloud_semicolon.xyz");

/// The reference input: the scan when the corpus is there, else the demo at grid 280.
fn reference() -> Input {
    match std::fs::read(SCAN) {
        Ok(bytes) => {
            eprintln!("pipeline bench: the 78,690-point Kirra scan ({})", Path::new(SCAN).display());
            Input::new("kirra_pit_cloud_semicolon.xyz", bytes)
        }
        Err(_) => {
            eprintln!("pipeline bench: corpus absent ({SCAN}); using demo::pit grid 280 (78,400 points)");
            Input::new("demo-280.xyz", demo_pit(280))
        }
    }
}

fn demo_pit(grid: usize) -> Vec<u8> {
    demo::pit(&PitOptions { grid, ..PitOptions::default() })
}

fn stages(c: &mut Criterion) {
    let input = reference();
    let survey = read::read(&input.name, &input.bytes, &ReadOptions::default()).expect("the reference reads");
    let surveys = std::slice::from_ref(&survey);
    let cloud = cloud::combine(surveys, &CombineOptions::default());
    let (raw, _) = reconstruct::terrain(&cloud.points, &TerrainOptions::default()).expect("it triangulates");
    let (surface, _, _) = mesh::repair(raw.clone(), &mesh::RepairOptions::default());
    // The scan's mesh folds over itself on a few steep faces (offset overlap): deform them.
    let mut solid_opts = SolidOptions::default();
    solid_opts.overlap.handler = Some(OverlapHandler::Deform);
    let built = solid::build_level(&surface, cloud.origin, &solid_opts).expect("a level");
    eprintln!(
        "pipeline bench: {} points, {} faces, {} brushes",
        cloud.points.len(),
        surface.triangles.len(),
        built.level.brushes.len()
    );

    let mut g = c.benchmark_group("scan");
    g.throughput(Throughput::Elements(cloud.points.len() as u64));
    g.bench_function("read", |b| {
        b.iter(|| read::read(&input.name, black_box(&input.bytes), &ReadOptions::default()))
    });
    g.bench_function("cloud", |b| b.iter(|| cloud::combine(black_box(surveys), &CombineOptions::default())));
    g.bench_function("reconstruct", |b| {
        b.iter(|| reconstruct::terrain(black_box(&cloud.points), &TerrainOptions::default()))
    });
    g.bench_function("repair", |b| {
        b.iter_batched(
            || raw.clone(),
            |m| mesh::repair(m, &mesh::RepairOptions::default()),
            BatchSize::LargeInput,
        )
    });
    g.bench_function("solid", |b| {
        b.iter(|| solid::build_level(black_box(&surface), cloud.origin, &solid_opts))
    });
    // Offset-overlap detection (thesis 3.3.4) on the scan's surface as extruded at the
    // level's offset (file units), and the brush tree and leak search (2.7) of its level.
    let adj = mesh::Adjacency::new(&surface);
    let ex = solid::extrude(
        &surface,
        &adj,
        built.offset,
        SolidOptions::DEFAULT_MIN_THICKNESS / built.level.units.scale,
    );
    let touch = OverlapOptions::DEFAULT_TOUCH / built.level.units.scale;
    let pairs = solid::overlap::detect(&surface, &ex, touch);
    let leak = bsp::search_level(&built, &LeakOptions::default()).expect("the leak search runs");
    eprintln!(
        "pipeline bench: {} overlap pairs; leak search {} cells, {} flooded, leaked {}",
        pairs.len(),
        leak.cells,
        leak.flooded,
        leak.leak.is_some()
    );
    g.bench_function("overlap_detect", |b| {
        b.iter(|| solid::overlap::detect(black_box(&surface), &ex, touch))
    });
    g.bench_function("bsp_tree", |b| b.iter(|| BrushTree::new(black_box(&built.level.brushes))));
    g.bench_function("leak_search", |b| {
        b.iter(|| bsp::search_level(black_box(&built), &LeakOptions::default()))
    });
    g.bench_function("write_quake3", |b| {
        b.iter(|| quake3::write_map(black_box(&built.level), &MapOptions::default()))
    });
    // The two writers side by side, in CPU time (the machine may be shared): the
    // Torque package's goal is within 1.5x of the .map (docs/benchmarks.md).
    let (map_cpu, torque_cpu) = common::cpu_side_by_side(
        5,
        || quake3::write_map(&built.level, &MapOptions::default()),
        || torque::write_package(&built.level, &TorqueOptions::default()),
    );
    eprintln!(
        "pipeline bench: CPU time, median of 5 interleaved runs: write_quake3 {map_cpu:.2} s, \
         write_torque {torque_cpu:.2} s: Torque / .map = {:.2}x",
        torque_cpu / map_cpu
    );
    g.bench_function("write_torque", |b| {
        b.iter(|| torque::write_package(black_box(&built.level), &TorqueOptions::default()))
    });
    // The same on one thread: what the parallel writer gains on two cores.
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("a pool");
    g.bench_function("write_torque_1_thread", |b| {
        b.iter(|| one.install(|| torque::write_package(black_box(&built.level), &TorqueOptions::default())))
    });
    // What tss2map does after reading: the peer comparison's counterpart of obj2map.py.
    g.bench_function("solid_and_write_quake3", |b| {
        b.iter(|| {
            let built = solid::build_level(black_box(&surface), cloud.origin, &solid_opts);
            built.map(|b| quake3::write_map(&b.level, &MapOptions::default()))
        })
    });
    let inputs = std::slice::from_ref(&input);
    let mut whole = ConvertOptions::default();
    whole.overlap = Some(OverlapHandler::Deform);
    g.bench_function("convert", |b| b.iter(|| pipeline::convert(black_box(inputs), &whole, &mut NoProgress)));
    let mut quake_only = whole.clone();
    quake_only.torque = false;
    g.bench_function("convert_quake3_only", |b| {
        b.iter(|| pipeline::convert(black_box(inputs), &quake_only, &mut NoProgress))
    });
    g.finish();
}

fn growth(c: &mut Criterion) {
    let mut g = c.benchmark_group("demo_convert");
    for grid in [40usize, 80, 160] {
        let inputs = [Input::new(format!("demo-{grid}.xyz"), demo_pit(grid))];
        g.throughput(Throughput::Elements((grid * grid) as u64));
        g.bench_with_input(BenchmarkId::from_parameter(grid), &inputs, |b, inputs| {
            b.iter(|| pipeline::convert(black_box(inputs), &ConvertOptions::default(), &mut NoProgress))
        });
    }
    g.finish();
}

criterion_group! { name = benches; config = common::config(); targets = stages, growth }
criterion_main!(benches);
