//! The fuzz targets' smoke run, on stable and in seconds (CI needs no nightly): each
//! target's body (`crates/core/fuzz/bodies.rs`, the very code the cargo-fuzz binaries
//! run) over seeds made by our own generators (good files of every format and the broken
//! corpus) and a few hundred seeded mutations of each, per target: a few thousand inputs
//! in all. Every input must return (`Ok` or `Err`) without a panic, within a time limit,
//! and what it returns must be well formed.
//!
//! `QUARRY_FUZZ_CORPUS=1` also runs the bodies over the libFuzzer corpora grown by hand
//! runs (`crates/core/fuzz/corpus/NAME/`, not committed), and `QUARRY_MUTANTS=N` sets the
//! mutants per seed.

#![allow(clippy::unwrap_used)] // tests may unwrap what they built

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use quarry_core::DVec3;
use quarry_core::demo::{self, PitOptions};

mod common;

#[allow(dead_code)] // the test runs every body through TARGETS
#[path = "../fuzz/bodies.rs"]
mod bodies;

use common::mutate::{Rng, mutate};
use common::{ENTITIES_DXF, dxf, surpac_binary, surpac_text, wall};

/// A DXF of every curve kind and the entities around them (for `read_dxf_curves`).
const CURVES: &str = "0\nSECTION\n2\nENTITIES\n\
    0\nCIRCLE\n10\n1\n20\n2\n30\n3\n40\n5\n210\n0\n220\n0.6\n230\n0.8\n\
    0\nARC\n10\n0\n20\n0\n40\n2\n50\n10\n51\n300\n\
    0\nELLIPSE\n10\n0\n20\n0\n30\n0\n11\n4\n21\n1\n31\n0\n40\n0.5\n41\n0\n42\n3.1\n\
    0\nLWPOLYLINE\n90\n3\n70\n1\n10\n0\n20\n0\n42\n1\n10\n4\n20\n0\n42\n-0.5\n10\n4\n20\n3\n\
    0\nSPLINE\n70\n8\n71\n3\n72\n8\n73\n4\n40\n0\n40\n0\n40\n0\n40\n0\n40\n1\n40\n1\n40\n1\n40\n1\n\
    10\n0\n20\n0\n30\n0\n10\n1\n20\n2\n30\n0\n10\n3\n20\n2\n30\n1\n10\n4\n20\n0\n30\n0\n\
    0\nPOLYLINE\n66\n1\n70\n8\n0\nVERTEX\n10\n0\n20\n0\n42\n0.4\n0\nVERTEX\n10\n2\n20\n1\n0\nSEQEND\n\
    0\nENDSEC\n0\nEOF\n";

/// Seeds per target, from our own generators: good files first, then the broken corpus's
/// files of that format.
fn seeds(target: &str) -> Vec<Vec<u8>> {
    let (v, t) = wall(3);
    let pit = PitOptions { grid: 12, ..Default::default() };
    let pts = demo::pit_points(&pit);
    let class: Vec<u8> = (0..pts.len()).map(|i| if i % 3 == 0 { 2 } else { 1 }).collect();
    let (str_text, dtm_text) = surpac_text(&v, &t);
    let (str_bin, dtm_bin) = surpac_binary(&v, &t);
    let tri: [DVec3; 3] = [DVec3::ZERO, DVec3::X, DVec3::Y];
    let mut bin_stl = vec![b' '; 80];
    bin_stl.extend_from_slice(&1u32.to_le_bytes());
    bin_stl.extend_from_slice(&[0; 12]);
    for p in tri {
        for c in p.to_array() {
            bin_stl.extend_from_slice(&(c as f32).to_le_bytes());
        }
    }
    bin_stl.extend_from_slice(&[0, 0]);
    let (mut out, exts): (Vec<Vec<u8>>, &[&str]) = match target {
        "read_dxf" => (vec![dxf(&v, &t), ENTITIES_DXF.into()], &["dxf"]),
        "read_dxf_curves" => (vec![CURVES.into(), ENTITIES_DXF.into()], &["dxf"]),
        "read_points" => (
            vec![
                demo::pit(&pit),
                b"id,x,y,z,r,g,b\n1,478000.5,6771700.25,300,255,0,0\n2,478001.5,6771701.25,301,0,255,0\n".to_vec(),
                b"//X;Y;Z\n1;2;3\n4;5;6\n7,8,9\n1 2 3 4\n".to_vec(),
            ],
            &["xyz"],
        ),
        "read_ply" => (
            vec![
                quarry_core::write::ply::write_mesh(&v, &t, "quarry origin 1 2 3"),
                quarry_core::write::ply::write_points(&pts, ""),
                b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                  element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"
                    .to_vec(),
            ],
            &["ply", "tss", "points"],
        ),
        "read_obj" => (
            vec![
                b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 1\nf 1/1 2/2 3/3\nf -3//1 -1//1 -2//1\nf 1 2 3 4\n".to_vec(),
                b"# wall\nmtllib a.mtl\no wall\ng g1\nv 478000.5 6771700.25 300 1 0 0\nv 478001 6771700 301\n\
                  v 478001 6771701 302\nv 478000 6771701 300.5\nvt 0 0\nvn 0 0 1\nusemtl m\ns off\nf 1/1/1 2/1/1 3/1/1 4/1/1\n\
                  l 1 3\np 2\n"
                    .to_vec(),
            ],
            &["obj"],
        ),
        "read_stl" => (
            vec![
                b"solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\n\
                  endfacet\nendsolid s\n"
                    .to_vec(),
                bin_stl,
                b"solid two\n  facet normal 0 0 1\n    outer loop\n      vertex 1e3 2e3 3\n      vertex 1001 2000 3\n\
                  vertex 1000 2001 3.5\n    endloop\n  endfacet\n  facet normal 0 0 0\n    outer loop\n\
                  vertex 1001 2000 3\n      vertex 1001 2001 4\n      vertex 1000 2001 3.5\n    endloop\n  endfacet\n\
                  endsolid two\n"
                    .to_vec(),
            ],
            &["stl"],
        ),
        "read_las" => (
            vec![demo::las(&pts, &class, false).unwrap(), demo::las(&pts[..40], &class, true).unwrap()],
            &["las", "laz"],
        ),
        "read_str" => (vec![str_text.clone(), str_bin.clone()], &["str"]),
        "read_dtm" => (
            vec![bodies::dtm_input(&dtm_text, &str_text), bodies::dtm_input(&dtm_bin, &str_bin)],
            &["dtm"],
        ),
        // bspc's .aas of a small level (the reader's own fixture, bsp/aas/tests.rs)
        "read_aas" => {
            let aas = include_bytes!("aas/ezdxf_minimal_r10_3dface.aas").to_vec();
            // the same as version 4 (its header not XORed), and cut short by a byte
            let mut v4 = aas.clone();
            v4[4] = 4;
            for (i, b) in v4[8..124].iter_mut().enumerate() {
                *b ^= (i as u8).wrapping_mul(119);
            }
            let short = aas[..aas.len() - 1].to_vec();
            (vec![aas, v4, short], &["aas"])
        }
        other => panic!("no seeds for {other}"),
    };
    for c in common::broken::cases() {
        let ext = c.name.rsplit('.').next().unwrap_or("");
        if exts.contains(&ext) {
            out.push(match c.with.first() {
                Some((_, strings)) if target == "read_dtm" => bodies::dtm_input(&c.bytes, strings),
                _ => c.bytes.clone(),
            });
        }
    }
    out
}

/// The hand runs' corpus of `target`, when asked for and present.
fn grown(target: &str) -> Vec<Vec<u8>> {
    if std::env::var_os("QUARRY_FUZZ_CORPUS").is_none() {
        return Vec::new();
    }
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus").join(target);
    let Ok(entries) = std::fs::read_dir(&dir) else {
        eprintln!("{target}: no corpus at {}", dir.display());
        return Vec::new();
    };
    let mut files: Vec<_> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    files.sort();
    files.iter().filter_map(|f| std::fs::read(f).ok()).collect()
}

#[test]
fn every_fuzz_target_survives_its_seeds_and_their_mutants() {
    let mutants: usize = std::env::var("QUARRY_MUTANTS").ok().and_then(|v| v.parse().ok()).unwrap_or(60);
    let start = Instant::now();
    let mut failures = Vec::new();
    let mut total = 0usize;
    for (k, &(name, body)) in bodies::TARGETS.iter().enumerate() {
        let inputs = seeds(name);
        assert!(inputs.len() >= 3, "{name}: {} seeds", inputs.len());
        let extra = grown(name);
        let (tx, rx) = mpsc::channel();
        let seed = 0x4655_5A5A ^ (k as u64).wrapping_mul(0x9E37_79B9);
        std::thread::spawn(move || {
            let mut rng = Rng(seed);
            let mut found = Vec::new();
            let mut n = 0usize;
            let mut run = |what: String, bytes: &[u8]| {
                n += 1;
                if catch_unwind(AssertUnwindSafe(|| body(bytes))).is_err() {
                    found.push(format!("{name}: {what} panicked"));
                }
            };
            for (s, base) in inputs.iter().enumerate() {
                run(format!("seed {s}"), base);
                for m in 0..mutants {
                    let bytes = mutate(base, &mut rng);
                    run(format!("seed {s} mutant {m} (rng {seed:#x})"), &bytes);
                }
            }
            for (s, bytes) in extra.iter().enumerate() {
                run(format!("corpus file {s}"), bytes);
            }
            let _ = tx.send((found, n));
        });
        match rx.recv_timeout(Duration::from_secs(120)) {
            Ok((found, n)) => {
                failures.extend(found);
                total += n;
            }
            Err(_) => failures.push(format!("{name}: did not finish within 120 s (a hang?)")),
        }
    }
    eprintln!(
        "fuzz smoke: {total} inputs through {} targets in {:?}",
        bodies::TARGETS.len(),
        start.elapsed()
    );
    assert!(total >= 2000, "only {total} inputs");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
