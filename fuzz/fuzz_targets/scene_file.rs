//! Any bytes as a scene file: parsing never panics, and a scene that parses is valid and
//! survives its own TOML round trip (see `skylut::fuzzing::scene_file`).
#![no_main]
libfuzzer_sys::fuzz_target!(|bytes: &[u8]| skylut::fuzzing::scene_file(bytes));
