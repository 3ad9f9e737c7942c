//! The whole path never panics or hangs on odd input: it converts or says why not.

#![allow(clippy::unwrap_used)] // test helpers: a failure should stop the test

use quarry_core::pipeline::{ConvertError, ConvertOptions, Input, convert};

fn run(name: &str, text: &str) -> Result<quarry_core::pipeline::Products, ConvertError> {
    let input = Input::new(name, text.as_bytes().to_vec());
    let caught = std::panic::catch_unwind(|| {
        convert(&[input], &ConvertOptions::default(), &mut quarry_core::NoProgress)
    });
    caught.unwrap_or_else(|_| panic!("{name}: convert panicked"))
}

#[test]
fn odd_point_sets_are_errors_with_reasons() {
    let same = "1 1 1\n".repeat(50);
    let e = run("same.xyz", &same).unwrap_err();
    assert!(e.to_string().contains("distinct points"), "{e}");
    let line: String = (0..20).map(|i| format!("{i} {i} 5\n")).collect();
    let e = run("line.xyz", &line).unwrap_err();
    assert!(e.to_string().contains("one line"), "{e}");
    let vertical: String = (0..20).map(|i| format!("3 4 {i}\n")).collect();
    assert!(run("vertical.xyz", &vertical).is_err());
    assert!(run("empty.xyz", "").is_err());
}

#[test]
fn extreme_coordinates_convert_or_fail_cleanly() {
    for (name, scale) in
        [("tiny", 1e-6), ("small", 1e-3), ("utm", 1.0), ("huge", 1e6), ("vast", 1e12), ("absurd", 1e200)]
    {
        let text: String = (0..9)
            .flat_map(|j| (0..9).map(move |i| (i, j)))
            .map(|(i, j)| {
                format!(
                    "{} {} {}\n",
                    5e5 * scale + i as f64 * scale,
                    7e6 * scale + j as f64 * scale,
                    ((i * j) % 4) as f64 * scale
                )
            })
            .collect();
        match run(&format!("{name}.xyz"), &text) {
            Ok(p) => {
                let problems = quarry_core::solid::sanity_check(&p.level);
                assert!(problems.is_empty(), "{name}: {:?}", &problems[..problems.len().min(3)]);
                assert!(p.stats.brushes > 0);
            }
            Err(e) => assert!(!e.to_string().is_empty(), "{name}"),
        }
    }
}

#[test]
fn a_lone_face_and_a_needle_convert() {
    let one = "0\nSECTION\n2\nENTITIES\n0\n3DFACE\n8\n0\n10\n0\n20\n0\n30\n0\n11\n10\n21\n0\n31\n0\n12\n0\n22\n10\n32\n0\n13\n0\n23\n10\n33\n0\n0\nENDSEC\n0\nEOF\n";
    let p = run("one.dxf", one).unwrap();
    assert_eq!(p.stats.prisms, 1);
    assert!(quarry_core::solid::sanity_check(&p.level).is_empty());
    // A sliver: one corner a hair off the line through the other two.
    let needle = "0 0 0\n100 0 0\n50 0.00001 0\n";
    match run("needle.xyz", needle) {
        Ok(p) => assert!(quarry_core::solid::sanity_check(&p.level).is_empty()),
        Err(e) => assert!(!e.to_string().is_empty()),
    }
}
