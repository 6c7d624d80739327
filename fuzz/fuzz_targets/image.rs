//! Fuzz target `image`: see lumos_scene::fuzzing::image.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| lumos_scene::fuzzing::image(data));
