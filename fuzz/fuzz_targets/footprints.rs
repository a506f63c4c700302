#![no_main]
//! Fuzz target `footprints`: see `tetto_fuzz::footprints`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| tetto_fuzz::footprints(data));
