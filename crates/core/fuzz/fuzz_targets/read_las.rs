//! Fuzz target: arbitrary bytes through the LAS/LAZ reader, all classes and ground only. Any panic, hang or out-of-memory is a bug: keep the crashing
//! input as a named regression test beside the reader.
#![no_main]

use libfuzzer_sys::fuzz_target;
use quarry_core::read::{Classes, Format, ReadOptions, read};

fuzz_target!(|data: &[u8]| {
    let mut opts = ReadOptions::default();
    opts.format = Some(Format::Las);
    opts.classes = if data.first().is_some_and(|b| b & 1 == 1) { Classes::Ground } else { Classes::All };
    if let Ok(survey) = read("fuzz.las", data, &opts) {
        // What a reader returns is well formed.
        let n = survey.vertices.len();
        assert!(survey.triangles.iter().flatten().all(|&i| (i as usize) < n));
        assert!(survey.vertices.iter().all(|v| v.is_finite()));
    }
});
