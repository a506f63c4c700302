#![no_main]
//! Fuzz target `recon`: see `tetto_fuzz::recon`. An input slower than
//! `RECON_HANG` is reported as a crash, to be investigated as a hang.

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let took = tetto_fuzz::recon(data);
    assert!(took < tetto_fuzz::RECON_HANG, "reconstruct took {took:?}");
});
