//! Replays every stored fuzz input (tests/fuzz_regressions/TARGET/NAME.bin) through
//! the harness the fuzz target runs (fuzz/src/lib.rs, included here), on stable Rust
//! and without a database, and checks that each ends as its fix says: never a panic
//! (a panic inside tetto or a broken round trip; an allocation abort kills this process,
//! which fails the run too), and the outcome NAME.expect names. `recon` inputs must also
//! finish well within the fuzzer's hang limit (the bound is loose: the machine may be
//! busy).
//!
//! NAME.expect holds one line: `ok` (tetto returned no error), or `error: TEXT` (tetto
//! returned at least one error, and every error, with its causes, contains TEXT). A
//! target without inputs, an input without an expectation or an expectation without
//! an input is a failure: a regression directory that replays nothing must not pass.
//! Most inputs are hand-made by tests/fuzz_regressions/handmade.py (the original
//! crashing files were not kept); see its doc for what each one claims.

#[allow(dead_code)]
#[path = "../fuzz/src/lib.rs"]
mod harness;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// What an input must give.
#[derive(Debug)]
enum Expect {
    Ok,
    Error(String),
}

impl Expect {
    fn parse(path: &Path) -> Expect {
        let text = std::fs::read_to_string(path)
            .unwrap_or_else(|e| panic!("{}: no expectation: {e}", path.display()));
        let line = text.lines().next().unwrap_or("").trim();
        if line == "ok" {
            Expect::Ok
        } else if let Some(t) = line.strip_prefix("error: ").filter(|t| !t.is_empty()) {
            Expect::Error(t.to_string())
        } else {
            panic!(
                "{}: want `ok` or `error: TEXT`, found {line:?}",
                path.display()
            )
        }
    }

    /// `None` when `errors` is what was expected, else why not.
    fn mismatch(&self, errors: &[String]) -> Option<String> {
        match self {
            Expect::Ok if errors.is_empty() => None,
            Expect::Ok => Some(format!("expected no error, got {errors:#?}")),
            Expect::Error(_) if errors.is_empty() => Some("expected an error, got none".into()),
            Expect::Error(t) => {
                let off: Vec<&String> = errors.iter().filter(|e| !e.contains(t)).collect();
                (!off.is_empty())
                    .then(|| format!("expected every error to contain {t:?}, got {off:#?}"))
            }
        }
    }
}

/// The inputs of `target` with their expectations, sorted; fails when there are none
/// or when a `.bin` and its `.expect` do not come in pairs.
fn inputs(target: &str) -> Vec<(PathBuf, Expect)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fuzz_regressions")
        .join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{target}: no regression directory {}: {e}", dir.display()))
        .map(|e| e.expect("reading the regression directory").path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    for p in &files {
        let ext = p.extension().and_then(|e| e.to_str());
        assert!(
            matches!(ext, Some("bin" | "expect")),
            "{}: a regression input is NAME.bin with NAME.expect beside it",
            p.display()
        );
        let other = p.with_extension(if ext == Some("bin") { "expect" } else { "bin" });
        assert!(
            other.is_file(),
            "{}: {} is missing",
            p.display(),
            other.display()
        );
    }
    let pairs: Vec<(PathBuf, Expect)> = files
        .into_iter()
        .filter(|p| p.extension().is_some_and(|e| e == "bin"))
        .map(|p| {
            let expect = Expect::parse(&p.with_extension("expect"));
            (p, expect)
        })
        .collect();
    assert!(
        !pairs.is_empty(),
        "{target}: {} holds no input",
        dir.display()
    );
    pairs
}

/// Runs `f` on every stored input of `target`; fails listing every input that panics
/// or does not end as expected.
fn replay(target: &str, f: impl Fn(&[u8]) -> Vec<String>) {
    let mut failed = Vec::new();
    for (p, expect) in inputs(target) {
        let bytes = std::fs::read(&p).expect("reading a regression input");
        match catch_unwind(AssertUnwindSafe(|| f(&bytes))) {
            Err(_) => failed.push(format!("{}: panicked", p.display())),
            Ok(errors) => {
                eprintln!("{}: {errors:?}", p.display());
                if let Some(why) = expect.mismatch(&errors) {
                    failed.push(format!("{}: {why}", p.display()));
                }
            }
        }
    }
    assert!(failed.is_empty(), "{target}: {failed:#?}");
}

#[test]
fn las() {
    replay("las", harness::las_errors);
}

#[test]
fn footprints() {
    replay("footprints", harness::footprints_errors);
}

#[test]
fn geotiff() {
    replay("geotiff", harness::geotiff_errors);
}

#[test]
fn wkb() {
    replay("wkb", harness::wkb_errors);
}

#[test]
fn recon() {
    let limit = (harness::RECON_HANG * 4).max(Duration::from_secs(20));
    replay("recon", |b| {
        let (took, errors) = harness::recon_errors(b);
        assert!(took < limit, "took {took:?}");
        errors
    });
}
