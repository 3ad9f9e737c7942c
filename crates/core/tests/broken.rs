//! A corpus of broken files, generated here from good ones of our own: truncated at
//! several points, wrong group codes, NaN and huge coordinates, binary files cut in the
//! middle of a record, empty files, text in number fields, files that are not what
//! their names say. Every one must be refused, and the message (the reader's, and the
//! pipeline's: what the page shows) must name the file, give the line or byte offset,
//! say what was expected, and show the input only as printable text.

#![allow(clippy::unwrap_used)] // tests may unwrap what they built

use quarry_core::NoProgress;
use quarry_core::pipeline::{ConvertOptions, Input, convert};
use quarry_core::read::{self, ReadOptions};

mod common;

use common::broken::{cases, placed};

#[test]
fn every_broken_file_is_refused_with_a_clear_message() {
    let mut failures = Vec::new();
    let all = cases();
    assert!(all.len() >= 40, "{} cases", all.len());
    for c in &all {
        let files: Vec<(&str, &[u8])> = std::iter::once((c.name.as_str(), c.bytes.as_slice()))
            .chain(c.with.iter().map(|(n, b)| (n.as_str(), b.as_slice())))
            .collect();
        let reader = match read::read_set(&files, &ReadOptions::default()) {
            Ok(s) => {
                failures.push(format!("{}: read without error ({} surveys)", c.name, s.len()));
                continue;
            }
            Err(e) => e,
        };
        let inputs: Vec<Input> = files.iter().map(|(n, b)| Input::new(*n, b.to_vec())).collect();
        let page = match convert(&inputs, &ConvertOptions::default(), &mut NoProgress) {
            Ok(_) => {
                failures.push(format!("{}: converted without error", c.name));
                continue;
            }
            Err(e) => e.to_string(),
        };
        for (what, m) in [("reader", reader.to_string()), ("page", page)] {
            if !m.starts_with(&c.name) {
                failures
                    .push(format!("{} ({what}): the message does not start with the file name: {m}", c.name));
            }
            if !c.bytes.is_empty() && !placed(&m) {
                failures.push(format!("{} ({what}): no line or byte offset in: {m}", c.name));
            }
            for want in &c.expect {
                if !m.contains(want) {
                    failures.push(format!("{} ({what}): no '{want}' in: {m}", c.name));
                }
            }
            if m.chars().any(char::is_control) {
                failures.push(format!("{} ({what}): control characters in: {m:?}", c.name));
            }
        }
    }
    assert!(failures.is_empty(), "{} problems:\n{}", failures.len(), failures.join("\n"));
}

/// The broken files, written to `target/broken-corpus/` for the CLI test and for fuzzing
/// seeds (`cargo test -p quarry-core --test broken -- --ignored`).
#[test]
#[ignore = "writes files, for fuzzing seeds"]
fn write_the_broken_corpus() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("broken-corpus");
    std::fs::create_dir_all(&dir).unwrap();
    for c in cases() {
        std::fs::write(dir.join(&c.name), &c.bytes).unwrap();
    }
    eprintln!("wrote {}", dir.display());
}
