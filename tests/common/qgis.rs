//! Running the PyQGIS clients of tests/clients headless. Included by the QGIS tests with
//! `#[path = "common/qgis.rs"] mod qgis;` next to `mod common;`.
#![allow(dead_code)]

use std::path::Path;
use std::process::Command;

use crate::common::{output_text, PYTHON};

/// Runs tests/clients/`script` on the SPEC at `spec` with Qt offscreen (HOME and
/// XDG_RUNTIME_DIR in `dir`), asserts it succeeded, and returns the JSON summary it
/// prints on its last line.
pub fn run_client(script: &str, spec: &Path, dir: &Path) -> serde_json::Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/clients")
        .join(script);
    let out = Command::new(PYTHON)
        .arg(&path)
        .arg(spec)
        .env("QT_QPA_PLATFORM", "offscreen")
        .env("XDG_RUNTIME_DIR", dir)
        .env("HOME", dir)
        .output()
        .unwrap_or_else(|e| panic!("running {script}: {e}"));
    assert!(out.status.success(), "{script}: {}", output_text(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let last = stdout.lines().last().unwrap_or("");
    serde_json::from_str(last).unwrap_or_else(|e| panic!("{script} output {last:?}: {e}"))
}
