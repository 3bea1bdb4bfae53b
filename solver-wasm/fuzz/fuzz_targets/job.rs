//! Fuzz target: `fuzz_job` of fuzz/bodies.rs (what it exercises is described there).
#![no_main]

include!("../bodies.rs");

libfuzzer_sys::fuzz_target!(|data: &[u8]| fuzz_job(data));
