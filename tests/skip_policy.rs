//! The skip policy of `tetto::testing`, seen from outside: a test whose tool is missing
//! fails naming the tool and how to get it; with `TETTO_ALLOW_SKIP=1` it passes and its
//! skip is recorded in `TETTO_SKIP_LOG`; any non-empty `CI` makes the tool required
//! again. Each case runs the ignored test below in a child process of this test binary,
//! so that the environment of the case is its own.

use std::path::Path;
use std::process::{Command, Output};

/// A tool no machine has.
const MISSING_TOOL: &str = "tetto-no-such-tool";

/// The child: needs [`MISSING_TOOL`]; reaching the end means the tool was found.
#[test]
#[ignore = "run by the other tests of this file, in a child process with its own environment"]
fn child_needs_a_missing_tool() {
    let Some(tool) = tetto::testing::require_tool(MISSING_TOOL) else {
        return;
    };
    panic!("{MISSING_TOOL} found at {}", tool.display());
}

/// Runs the child with `env` on top of an environment without the policy's variables.
fn run_child(log: &Path, env: &[(&str, &str)]) -> Output {
    let exe = std::env::current_exe().expect("the test binary");
    let mut cmd = Command::new(exe);
    cmd.args([
        "--exact",
        "child_needs_a_missing_tool",
        "--ignored",
        "--nocapture",
    ])
    .env_remove("CI")
    .env_remove("TETTO_ALLOW_SKIP")
    .env("TETTO_SKIP_LOG", log);
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.output().expect("running the child test")
}

fn text(out: &Output) -> String {
    format!(
        "status {:?}\nstdout:\n{}\nstderr:\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

#[test]
fn a_missing_tool_fails_the_test_naming_the_tool_and_how_to_get_it() {
    let dir = tempfile::tempdir().expect("tempdir");
    let log = dir.path().join("skipped.txt");
    let out = run_child(&log, &[]);
    let text = text(&out);
    assert!(!out.status.success(), "{text}");
    assert!(text.contains("1 failed"), "{text}");
    assert!(
        text.contains(&format!("{MISSING_TOOL} is missing (not on PATH")),
        "{text}"
    );
    assert!(text.contains("scripts/deps.sh --test"), "{text}");
    assert!(text.contains("TETTO_ALLOW_SKIP=1"), "{text}");
    assert!(!log.exists(), "a failure is not a skip");
}

#[test]
fn with_allow_skip_the_test_passes_and_its_skip_is_recorded() {
    let dir = tempfile::tempdir().expect("tempdir");
    let log = dir.path().join("skipped.txt");
    // Two runs: the log collects every skip of a `make test`, it is not rewritten.
    for _ in 0..2 {
        let out = run_child(&log, &[("TETTO_ALLOW_SKIP", "1")]);
        assert!(out.status.success(), "{}", text(&out));
        assert!(text(&out).contains("1 passed"), "{}", text(&out));
    }
    let recorded = std::fs::read_to_string(&log).expect("the skip log");
    let line = format!("skip_policy child_needs_a_missing_tool: {MISSING_TOOL} is missing");
    assert_eq!(recorded, format!("{line}\n{line}\n"));
}

#[test]
fn any_ci_value_makes_the_tool_required_even_with_allow_skip() {
    let dir = tempfile::tempdir().expect("tempdir");
    let log = dir.path().join("skipped.txt");
    for ci in ["true", "1", "yes"] {
        let out = run_child(&log, &[("TETTO_ALLOW_SKIP", "1"), ("CI", ci)]);
        assert!(!out.status.success(), "CI={ci}: {}", text(&out));
        assert!(text(&out).contains(MISSING_TOOL), "{}", text(&out));
    }
    // An empty CI is no CI.
    let out = run_child(&log, &[("TETTO_ALLOW_SKIP", "1"), ("CI", "")]);
    assert!(out.status.success(), "CI='': {}", text(&out));
}

#[test]
fn only_the_value_1_allows_skips() {
    let dir = tempfile::tempdir().expect("tempdir");
    let log = dir.path().join("skipped.txt");
    for value in ["0", "", "true"] {
        let out = run_child(&log, &[("TETTO_ALLOW_SKIP", value)]);
        assert!(
            !out.status.success(),
            "TETTO_ALLOW_SKIP={value:?}: {}",
            text(&out)
        );
    }
    assert!(!log.exists());
}
