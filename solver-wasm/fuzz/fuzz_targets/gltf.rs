//! Fuzz target: `fuzz_gltf` of fuzz/bodies.rs (what it exercises is described there).
#![no_main]

include!("../bodies.rs");

libfuzzer_sys::fuzz_target!(|data: &[u8]| fuzz_gltf(data));
