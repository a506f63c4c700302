#![no_main]
//! Fuzz target `wkb`: see `tetto_fuzz::wkb`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| tetto_fuzz::wkb(data));
