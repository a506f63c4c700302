//! The worker's test hooks (src/worker/testhooks.rs) from the tests' side. They exist
//! only in a build with the cargo feature `test-hooks` (`make test` turns it on); a
//! binary without it ignores `TETTO_TEST_HOOKS`, and a test relying on a hook would
//! then pass or fail for the wrong reason. So it fails at once, saying why.
#![allow(dead_code)]

/// The variable the hooks read.
pub const ENV: &str = "TETTO_TEST_HOOKS";

/// `spec`, to pass as [`ENV`] to a `tetto work` child; fails the test in a build
/// without the hooks.
pub fn spec(spec: &str) -> &str {
    if !cfg!(feature = "test-hooks") {
        panic!(
            "this test needs the worker's test hooks ({ENV}={spec}): run it with \
             `cargo test --release --features test-hooks` (make test does)"
        );
    }
    spec
}
