//! Fuzz target `obj_mtl`: see lumos_scene::fuzzing::obj_mtl.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| lumos_scene::fuzzing::obj_mtl(data));
