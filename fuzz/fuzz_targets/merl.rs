//! Fuzz target `merl`: see lumos_scene::fuzzing::merl.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| lumos_scene::fuzzing::merl(data));
