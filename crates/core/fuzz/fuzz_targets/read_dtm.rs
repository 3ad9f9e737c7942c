//! Fuzz target: arbitrary bytes as a Surpac DTM and its string file (split at the position the
//! first two bytes give), through `read_set`. Any panic, hang or out-of-memory is a bug: keep the crashing
//! input as a named regression test beside the reader.
#![no_main]

use libfuzzer_sys::fuzz_target;
use quarry_core::read::{ReadOptions, read_set};

fuzz_target!(|data: &[u8]| {
    let Some((head, rest)) = data.split_at_checked(2) else {
        return;
    };
    let at = usize::from(u16::from_le_bytes([head[0], head[1]])).min(rest.len());
    let (dtm, strings) = rest.split_at(at);
    if let Ok(set) = read_set(&[("fuzz.dtm", dtm), ("fuzz.str", strings)], &ReadOptions::default()) {
        for (_, survey) in set {
            // What a reader returns is well formed.
            let n = survey.vertices.len();
            assert!(survey.triangles.iter().flatten().all(|&i| (i as usize) < n));
            assert!(survey.vertices.iter().all(|v| v.is_finite()));
        }
    }
});
