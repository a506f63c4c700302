//! What a test needs from outside the repository, and the one policy for when it is
//! missing, shared by the unit tests and the integration tests (which cannot see the
//! library's `cfg(test)` items, hence a public module).
//!
//! A test asks for a command-line tool ([`require_tool`]), a file of the shared test data
//! ([`require_data`]) or anything else it probed itself ([`require`]). When it is there
//! the test gets it. When it is missing the test **fails**, naming what is missing and
//! how to get it, so that a green run means every test ran. Only with
//! `TETTO_ALLOW_SKIP=1` does the test skip instead (the caller returns on `None`), and
//! then the skip is appended as one line (`binary test: what is missing`) to the file
//! `TETTO_SKIP_LOG` (default `target/tetto-skipped.txt`), which `make test` clears before
//! and prints after `cargo test`. Any non-empty `CI` makes everything required again.
//!
//! The PostGIS server is not optional: `make test` starts one (`scripts/pg.sh`), and the
//! integration harness fails when there is none.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Where the tools were looked for and how to get them.
const GET_TOOLS: &str = "not on PATH nor in ~/.cargo/bin; scripts/deps.sh --test installs it";

/// How to get the shared test data.
const GET_DATA: &str =
    "the shared test data is expected at ../shared/data next to the repository, or set TETTO_DATA";

/// `tool` from `PATH`, else from `${CARGO_HOME:-$HOME/.cargo}/bin` (where `cargo
/// install` puts cjval, as scripts/deps.sh knows); see the module for what happens when
/// it is missing.
pub fn require_tool(tool: &str) -> Option<PathBuf> {
    let cargo_bin = std::env::var_os("CARGO_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cargo")))
        .map(|d| d.join("bin"));
    let path = std::env::var_os("PATH").unwrap_or_default();
    let found = std::env::split_paths(&path)
        .chain(cargo_bin)
        .map(|dir| dir.join(tool))
        .find(|p| is_executable(p));
    require(found, tool, GET_TOOLS)
}

/// A path inside the shared test data directory ([`data_dir`]); see the module for what
/// happens when it is missing.
pub fn require_data(rel: &str) -> Option<PathBuf> {
    let path = data_dir().join(rel);
    let found = path.exists().then(|| path.clone());
    require(
        found,
        &format!("shared test data {}", path.display()),
        GET_DATA,
    )
}

/// The shared test data directory: `TETTO_DATA`, else `../shared/data` beside the
/// repository.
pub fn data_dir() -> PathBuf {
    std::env::var_os("TETTO_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data"))
}

/// `found`, or the policy for a missing requirement: panics with `what` is missing and
/// `how_to_get` it, unless skipping is allowed, when the skip is recorded and `None`
/// returned.
pub fn require<T>(found: Option<T>, what: &str, how_to_get: &str) -> Option<T> {
    if found.is_some() {
        return found;
    }
    let test = test_name();
    let log = skip_log();
    if !skip_allowed() {
        panic!(
            "{test}: {what} is missing ({how_to_get}). Set TETTO_ALLOW_SKIP=1 to skip \
             such tests instead (listed in {}); under CI nothing is skipped.",
            log.display()
        );
    }
    let line = format!("{test}: {what} is missing\n");
    eprint!("skipped: {line}");
    let appended = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&log)
        .and_then(|mut f| f.write_all(line.as_bytes()));
    if let Err(e) = appended {
        panic!(
            "{test}: {what} is missing, and the skip cannot be recorded in {}: {e}",
            log.display()
        );
    }
    None
}

/// Whether a missing requirement skips the test: `TETTO_ALLOW_SKIP=1` and no `CI`.
pub fn skip_allowed() -> bool {
    let ci = std::env::var_os("CI").is_some_and(|v| !v.is_empty());
    !ci && std::env::var_os("TETTO_ALLOW_SKIP").is_some_and(|v| v == "1")
}

/// The file skips are appended to: `TETTO_SKIP_LOG`, else `target/tetto-skipped.txt`.
pub fn skip_log() -> PathBuf {
    std::env::var_os("TETTO_SKIP_LOG")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("target/tetto-skipped.txt"))
}

/// `binary test::path`: the test binary without cargo's hash, and the test, which the
/// libtest harness runs on a thread named after it.
fn test_name() -> String {
    let binary = std::env::current_exe()
        .ok()
        .and_then(|p| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
        .map(|stem| match stem.rsplit_once('-') {
            Some((name, _hash)) => name.to_string(),
            None => stem,
        })
        .unwrap_or_default();
    let thread = std::thread::current();
    format!("{binary} {}", thread.name().unwrap_or("(unnamed thread)"))
}

#[cfg(unix)]
fn is_executable(p: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    p.metadata()
        .is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
}

#[cfg(not(unix))]
fn is_executable(p: &Path) -> bool {
    p.is_file()
}
