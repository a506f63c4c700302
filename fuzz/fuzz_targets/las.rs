#![no_main]
//! Fuzz target `las`: see `tetto_fuzz::las`.

libfuzzer_sys::fuzz_target!(
    init: tetto_fuzz::tolerate_caught_decoder_panics(),
    |data: &[u8]| tetto_fuzz::las(data)
);
