//! Fuzz target `ply`: see lumos_scene::fuzzing::ply.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| lumos_scene::fuzzing::ply(data));
