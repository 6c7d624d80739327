//! Fuzz target `mitsuba_xml`: see lumos_scene::fuzzing::mitsuba_xml.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| lumos_scene::fuzzing::mitsuba_xml(data));
