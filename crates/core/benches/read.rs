//! The readers' throughput (MB/s) on generated files of our own, growing by x4: the
//! demo pit as text points, as LAS and LAZ, and its Delaunay surface as a 3DFACE DXF.
//! Peak memory and the peers (ezdxf, laspy, PDAL) are measured by
//! `scripts/compare/read_large.sh` on 200 MB / 10-million-point files.
//!
//! `cargo bench -p quarry-core --bench read`

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use quarry_core::demo::{self, PitOptions};
use quarry_core::read::{self, ReadOptions};
use quarry_core::reconstruct::{self, TerrainOptions};
use std::fmt::Write;
use std::hint::black_box;
use std::time::Duration;

/// The demo pit of `grid` x `grid` points as (name, bytes) in every benched format.
fn files(grid: usize) -> Vec<(String, Vec<u8>)> {
    let o = PitOptions { grid, ..PitOptions::default() };
    let pts = demo::pit_points(&o);
    let (mesh, _) = reconstruct::terrain(&pts, &TerrainOptions::default()).expect("the pit triangulates");
    let mut dxf = String::from("0\nSECTION\n2\nENTITIES\n");
    for t in &mesh.triangles {
        dxf.push_str("0\n3DFACE\n8\npit\n");
        for (k, &i) in [t[0], t[1], t[2], t[2]].iter().enumerate() {
            let p = mesh.vertices[i as usize];
            let _ = write!(dxf, "1{k}\n{:.4}\n2{k}\n{:.4}\n3{k}\n{:.4}\n", p.x, p.y, p.z);
        }
    }
    dxf.push_str("0\nENDSEC\n0\nEOF\n");
    vec![
        (format!("pit-{grid}.xyz"), demo::pit(&o)),
        (format!("pit-{grid}.las"), demo::las(&pts, &[], false).expect("las")),
        (format!("pit-{grid}.laz"), demo::las(&pts, &[], true).expect("laz")),
        (format!("pit-{grid}.dxf"), dxf.into_bytes()),
    ]
}

fn readers(c: &mut Criterion) {
    let mut group = c.benchmark_group("read");
    group.sample_size(10).measurement_time(Duration::from_secs(4));
    for grid in [100, 200, 400] {
        for (name, bytes) in files(grid) {
            let format = name.rsplit('.').next().unwrap_or("").to_string();
            group.throughput(Throughput::Bytes(bytes.len() as u64));
            group.bench_with_input(BenchmarkId::new(format, grid * grid), &bytes, |b, bytes| {
                b.iter(|| black_box(read::read(&name, bytes, &ReadOptions::default()).expect("reads")))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, readers);
criterion_main!(benches);
