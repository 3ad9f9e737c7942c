//! Fuzz target: arbitrary bytes through the obj reader (via `read::read` with the
//! format forced). Any panic, hang or out-of-memory is a bug: keep the crashing input
//! as a named regression test beside the reader.
#![no_main]

use libfuzzer_sys::fuzz_target;
use quarry_core::read::{Format, ReadOptions, read};

fuzz_target!(|data: &[u8]| {
    let mut opts = ReadOptions::default();
    opts.format = Some(Format::Obj);
    if let Ok(survey) = read("fuzz.obj", data, &opts) {
        // What a reader returns is well formed.
        let n = survey.vertices.len();
        assert!(survey.triangles.iter().flatten().all(|&i| (i as usize) < n));
        assert!(survey.vertices.iter().all(|v| v.is_finite()));
    }
});
