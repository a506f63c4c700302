#![no_main]
//! Fuzz target `geotiff`: see `tetto_fuzz::geotiff`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| tetto_fuzz::geotiff(data));
