//! Case folders under `tests/cases/<name>/`: `case.toml` (input file, optional
//! generator that must reproduce it, conversion options) and `expected.toml`
//! (figures and fingerprints of the output). One runner walks them all.
//! `QUARRY_BLESS=1 cargo test --test cases` rewrites the expected files.

#![allow(clippy::unwrap_used)] // test helpers: a failure should stop the test

use quarry_core::digest::fnv1a64_hex;
use quarry_core::pipeline::{ConvertOptions, Input, Products, convert};
use quarry_core::solid::sanity_check;
use std::path::{Path, PathBuf};

#[derive(serde::Deserialize)]
struct Case {
    input: String,
    generator: Option<Generator>,
    #[serde(default)]
    options: toml::Table,
}

#[derive(serde::Deserialize)]
struct Generator {
    demo_pit_grid: usize,
}

fn cases_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/cases")
}

fn expected_text(products: &Products) -> String {
    let s = &products.stats;
    let zip = products.torque_zip.as_deref().unwrap_or_default();
    format!(
        "# Written by QUARRY_BLESS=1 cargo test --test cases; checked by native and wasm tests.\n\
         points = {}\nfaces = {}\nbrushes = {}\nprisms = {}\nconverged = {}\ntorque_pieces = {}\n\
         area = {:.3}\nmap_bytes = {}\nmap_fnv1a64 = \"{}\"\nzip_bytes = {}\nzip_fnv1a64 = \"{}\"\n",
        s.points,
        s.faces,
        s.brushes,
        s.prisms,
        s.converged,
        s.torque_pieces,
        s.area,
        products.map.len(),
        fnv1a64_hex(&products.map),
        zip.len(),
        fnv1a64_hex(zip),
    )
}

/// What q3map2 reads is the text, with its rounded coordinates: parse the written
/// map back and check every brush as it will be compiled. With a bots' floor
/// (`solid::botclip`) worldspawn holds the hull and the floor's boxes (every side
/// `common/botclip`), and the prisms are in the `func_pendulum` after it.
fn written_brushes_are_sane(dir: &Path, out: &Products) {
    use quarry_core::solid::{Brush, BrushSource, Side, Surface, check_brush};
    let text = std::str::from_utf8(&out.map).unwrap();
    let parsed = quarry_core::write::quake3::parse_map(text).unwrap();
    assert_eq!(parsed.entities[0].classname(), Some("worldspawn"));
    let is_floor =
        |b: &quarry_core::write::quake3::ParsedBrush| b.sides.iter().all(|s| s.texture == "common/botclip");
    let floor = parsed.entities[0].brushes.iter().filter(|b| is_floor(b)).count();
    assert_eq!(parsed.brush_count(), out.stats.brushes + floor, "{}", dir.display());
    let mut detail = 0;
    let brushes = parsed.entities.iter().flat_map(|e| e.brushes.iter()).filter(|b| !is_floor(b));
    for (i, b) in brushes.enumerate() {
        let brush = Brush {
            sides: b.sides.iter().map(|s| Side { points: s.points, surface: Surface::Hidden }).collect(),
            detail: false,
            source: BrushSource::Hull,
        };
        let problems = check_brush(&brush);
        assert!(problems.is_empty(), "{}: written brush {i}: {problems:?}", dir.display());
        if b.sides.iter().all(|s| s.numbers.get(5) == Some(&134217728.0)) {
            detail += 1;
        }
    }
    assert_eq!(detail, out.stats.prisms, "every prism is detail, the hull structural");
}

#[test]
fn every_case_folder_gives_its_expected_output() {
    let mut names: Vec<PathBuf> = std::fs::read_dir(cases_dir())
        .expect("tests/cases exists")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("case.toml").is_file())
        .collect();
    names.sort();
    assert!(!names.is_empty(), "no case folders found");
    let bless = std::env::var_os("QUARRY_BLESS").is_some();
    for dir in names {
        let case: Case = toml::from_str(&std::fs::read_to_string(dir.join("case.toml")).unwrap())
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        let made = case.generator.as_ref().map(|g| {
            quarry_core::demo::pit(&quarry_core::demo::PitOptions {
                grid: g.demo_pit_grid,
                ..Default::default()
            })
        });
        if let (true, Some(made)) = (bless, &made) {
            std::fs::write(dir.join(&case.input), made).unwrap();
        }
        let bytes = std::fs::read(dir.join(&case.input)).unwrap();
        if let Some(made) = &made {
            assert!(*made == bytes, "{}: the committed input differs from its generator", dir.display());
        }
        let opts: ConvertOptions = case.options.clone().try_into().unwrap();
        let input = Input::new(case.input.clone(), bytes);
        let out = convert(&[input], &opts, &mut quarry_core::NoProgress).unwrap();
        let problems = sanity_check(&out.level);
        assert!(problems.is_empty(), "{}: {:?}", dir.display(), &problems[..problems.len().min(5)]);
        written_brushes_are_sane(&dir, &out);
        let got = expected_text(&out);
        let path = dir.join("expected.toml");
        if bless {
            std::fs::write(&path, &got).unwrap();
            continue;
        }
        let want = std::fs::read_to_string(&path).unwrap_or_else(|_| {
            panic!("{} is missing: run QUARRY_BLESS=1 cargo test --test cases", path.display())
        });
        assert_eq!(got, want, "{}", dir.display());
    }
}
