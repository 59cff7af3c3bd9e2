//! Any bytes as an EXR table file: decoding never panics nor allocates past the size limit
//! (see `skylut::fuzzing::table_file`).
#![no_main]
libfuzzer_sys::fuzz_target!(|bytes: &[u8]| skylut::fuzzing::table_file(bytes));
