//! Fuzz target: arbitrary bytes through the Surpac string-file reader (text and binary). Any panic, hang or out-of-memory is a bug: keep the crashing
//! input as a named regression test beside the reader.
#![no_main]

use libfuzzer_sys::fuzz_target;
use quarry_core::read::{Format, ReadOptions, read};

fuzz_target!(|data: &[u8]| {
    let mut opts = ReadOptions::default();
    opts.format = Some(Format::Str);
    if let Ok(survey) = read("fuzz.str", data, &opts) {
        // What a reader returns is well formed.
        let n = survey.vertices.len();
        assert!(survey.triangles.iter().flatten().all(|&i| (i as usize) < n));
        assert!(survey.vertices.iter().all(|v| v.is_finite()));
    }
});
