//! Fuzz target `gltf`: see lumos_scene::fuzzing::gltf.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| lumos_scene::fuzzing::gltf(data));
