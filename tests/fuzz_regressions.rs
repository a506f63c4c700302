//! Replays every input the fuzzers found (tests/fuzz_regressions/TARGET/*) through
//! the harness the fuzz target runs (fuzz/src/lib.rs, included here), on stable Rust
//! and without a database. Each must now end cleanly: tetto returns a value or an
//! error, never panics, and round trips hold. `recon` inputs must also finish well
//! within the fuzzer's hang limit (the bound is loose: the machine may be busy).

#[allow(dead_code)]
#[path = "../fuzz/src/lib.rs"]
mod harness;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::Duration;

fn inputs(target: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fuzz_regressions")
        .join(target);
    let mut files: Vec<PathBuf> = match std::fs::read_dir(&dir) {
        Ok(rd) => rd
            .map(|e| e.expect("reading the regression directory").path())
            .filter(|p| p.is_file())
            .collect(),
        Err(_) => Vec::new(),
    };
    files.sort();
    files
}

/// Runs `f` on every stored input of `target`; fails listing every input that panics.
fn replay(target: &str, f: impl Fn(&[u8])) {
    let mut failed = Vec::new();
    for p in inputs(target) {
        let bytes = std::fs::read(&p).expect("reading a regression input");
        if catch_unwind(AssertUnwindSafe(|| f(&bytes))).is_err() {
            failed.push(p.display().to_string());
        }
    }
    assert!(failed.is_empty(), "{target}: panicked on {failed:#?}");
}

#[test]
fn las() {
    replay("las", harness::las);
}

#[test]
fn footprints() {
    replay("footprints", harness::footprints);
}

#[test]
fn geotiff() {
    replay("geotiff", harness::geotiff);
}

#[test]
fn wkb() {
    replay("wkb", harness::wkb);
}

#[test]
fn recon() {
    let limit = harness::RECON_HANG * 4;
    replay("recon", |b| {
        let took = harness::recon(b);
        assert!(took < limit.max(Duration::from_secs(20)), "took {took:?}");
    });
}
