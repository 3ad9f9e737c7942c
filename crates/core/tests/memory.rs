//! The memory ceiling (the page's wasm 4 GiB, the CLI's `--memory-limit`): inputs the
//! core estimates to need more are refused with the figures, before they are read in
//! full, and never by running out. Tested on the core's estimate: the files here are
//! small, their headers or their line counts say they are big.

#![allow(clippy::unwrap_used)] // tests may unwrap what they built

use quarry_core::demo::{self, PitOptions};
use quarry_core::pipeline::{ConvertError, ConvertOptions, Input, convert};
use quarry_core::progress::{Progress, Stage};
use quarry_core::read::Classes;
use quarry_core::{DVec3, NoProgress};

/// The wasm32 address space.
const WASM_CEILING: u64 = 4 << 30;

fn options(limit: u64) -> ConvertOptions {
    let mut o = ConvertOptions::default();
    o.torque = false;
    o.memory_limit = Some(limit);
    o
}

fn pit_points(grid: usize) -> Vec<DVec3> {
    demo::pit_points(&PitOptions { grid, ..Default::default() })
}

/// A LAS 1.2 file (point format 0) that holds `n` points, all at its offset: its header
/// from [`demo::las`], its records zeros. The zeroed pages are never touched when the
/// file is refused on its header, so a 10-million-point file costs no memory here.
fn las_of(n: u32) -> Vec<u8> {
    let head = demo::las(&pit_points(2)[..1], &[2], false).unwrap();
    let header = head.len() - 20;
    let mut b = vec![0u8; header + n as usize * 20];
    b[..header].copy_from_slice(&head[..header]);
    b[107..111].copy_from_slice(&n.to_le_bytes());
    b
}

/// Records the furthest the read stage got.
#[derive(Default)]
struct Furthest(f64);

impl Progress for Furthest {
    fn report(&mut self, stage: Stage, fraction: f64) {
        if stage == Stage::Read {
            self.0 = self.0.max(fraction);
        }
    }
}

#[test]
fn a_ten_million_point_las_is_refused_under_the_wasm_ceiling_before_it_is_read() {
    let mut read = Furthest::default();
    let Err(e) = convert(&[Input::new("scan.las", las_of(10_000_000))], &options(WASM_CEILING), &mut read)
    else {
        panic!("converted a 10-million-point LAS under 4 GiB");
    };
    let m = e.to_string();
    assert!(matches!(e, ConvertError::TooBig(_)), "{e:?}");
    // 10 M points x 2600 bytes = 26.0 GB against the 4.3 GB (4 GiB) ceiling.
    assert!(
        m.starts_with("scan.las: 10000000 points need about 26.0 GB to convert, more than the 4.3 GB"),
        "{m}"
    );
    assert!(m.contains("`thin` setting"), "{m}");
    assert_eq!(read.0, 0.0, "refused on the header, before a point was read");
}

#[test]
fn the_ceiling_counts_every_input() {
    // Two clouds of 1 M points each: 5.2 GB together, more than 4 GiB.
    let inputs = [Input::new("a.las", las_of(1_000_000)), Input::new("b.las", las_of(1_000_000))];
    let mut read = Furthest::default();
    let Err(e) = convert(&inputs, &options(WASM_CEILING), &mut read) else {
        panic!("converted 2 M points under 4 GiB");
    };
    assert!(e.to_string().starts_with("a.las, b.las: 2000000 points need about 5.2 GB"), "{e}");
    assert_eq!(read.0, 0.0);
    // Thinned 1 in 1000 they fit: 2,000 points are read (all at one place: they become
    // one point, too few for a surface, which is said after reading).
    let mut o = options(WASM_CEILING);
    o.read.thin = 1000;
    let mut read = Furthest::default();
    let e = convert(&inputs, &o, &mut read).err().map(|e| e.to_string()).unwrap_or_default();
    assert!(!e.contains("need about"), "{e}");
    assert_eq!(read.0, 1.0, "read in full");
}

#[test]
fn a_text_cloud_past_the_limit_stops_being_read_at_the_limit() {
    // 2,500 points of text against room for 1,000: the reader stops at point 1,001.
    let text = demo::pit(&PitOptions { grid: 50, ..Default::default() });
    let limit = text.len() as u64 + 1000 * ConvertOptions::BYTES_PER_POINT;
    let Err(e) = convert(&[Input::new("cloud.xyz", text.clone())], &options(limit), &mut NoProgress) else {
        panic!("converted past the limit");
    };
    let m = e.to_string();
    assert!(m.starts_with("cloud.xyz"), "{m}");
    assert!(m.contains("1001 points are more than the 1000 this conversion may hold"), "{m}");
    // With room for them all it converts.
    let limit = text.len() as u64 + 2500 * ConvertOptions::BYTES_PER_POINT;
    let p = convert(&[Input::new("cloud.xyz", text)], &options(limit), &mut NoProgress).unwrap();
    assert_eq!(p.stats.points_read, 2500);
}

#[test]
fn ground_only_is_counted_after_the_classes_are_read() {
    // 100 points, 34 of them ground (class 2): room for 50 refuses all classes on the
    // header's count, and reads the ground points.
    let pts = pit_points(10);
    let class: Vec<u8> = (0..pts.len()).map(|i| if i % 3 == 0 { 2 } else { 1 }).collect();
    let las = demo::las(&pts, &class, false).unwrap();
    let limit = las.len() as u64 + 50 * ConvertOptions::BYTES_PER_POINT;
    let Err(e) = convert(&[Input::new("scan.las", las.clone())], &options(limit), &mut NoProgress) else {
        panic!("converted 100 points in room for 50");
    };
    assert!(e.to_string().starts_with("scan.las: 100 points need about"), "{e}");
    let mut o = options(limit);
    o.read.classes = Classes::Ground;
    let p = convert(&[Input::new("scan.las", las.clone())], &o, &mut NoProgress).unwrap();
    assert_eq!(p.stats.points_read, 34);
    // Room for 30: the 34 ground points are refused once counted.
    let mut o = options(las.len() as u64 + 30 * ConvertOptions::BYTES_PER_POINT);
    o.read.classes = Classes::Ground;
    let Err(e) = convert(&[Input::new("scan.las", las)], &o, &mut NoProgress) else {
        panic!("converted 34 ground points in room for 30");
    };
    assert!(e.to_string().contains("34 points are more than the 30"), "{e}");
}
