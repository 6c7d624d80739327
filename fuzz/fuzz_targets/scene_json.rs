//! Fuzz target `scene_json`: see lumos_scene::fuzzing::scene_json.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| lumos_scene::fuzzing::scene_json(data));
