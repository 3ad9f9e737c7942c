//! Fuzz target `read_aas`: arbitrary bytes through the .aas reader and the bots' reach.
//! The body lives in `../bodies.rs`, which the stable smoke run
//! (`crates/core/tests/fuzz_smoke.rs`) runs on every `cargo test`. Any panic, hang or
//! out-of-memory is a bug: keep the crashing input as a named regression test.
#![no_main]

#[allow(dead_code)] // each binary uses one body
#[path = "../bodies.rs"]
mod bodies;

libfuzzer_sys::fuzz_target!(|data: &[u8]| bodies::read_aas(data));
