//! Any bytes as a set's manifest.json: parsing and checking never panic (see
//! `skylut::fuzzing::manifest`).
#![no_main]
libfuzzer_sys::fuzz_target!(|bytes: &[u8]| skylut::fuzzing::manifest(bytes));
