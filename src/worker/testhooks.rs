//! TEST-ONLY fault injection for the integration tests of `tetto work`. Compiled only
//! with the cargo feature `test-hooks`, which `make test` turns on and every other
//! build leaves off (`cargo build --release`, `make demo`, the Dockerfile): a
//! production binary neither reads the variable nor contains its name
//! (`tests/test_hooks_off.rs` checks a plain build). In a `test-hooks` build, the
//! environment variable `TETTO_TEST_HOOKS` enables them, a comma list of:
//!
//! - `attrs`: honour footprint attributes `{"tetto_test_panic": true}` (the
//!   reconstruction panics) and `{"tetto_test_sleep_ms": N}` (it first sleeps N ms);
//! - `sleep-ms=N`: every reconstruction first sleeps N ms.
//!
//! Without the variable `tetto work` uses its reconstructor unwrapped.

use std::time::Duration;

use super::{JobError, Reconstruct};
use crate::db::inputs::BuildingInputs;
use crate::db::store::BuildingModel;
use crate::params::JobParams;

/// The environment variable that enables the hooks.
pub const ENV: &str = "TETTO_TEST_HOOKS";

/// A reconstructor wrapped with the test hooks.
#[derive(Debug, Clone)]
pub struct TestHooks<R> {
    inner: R,
    attrs: bool,
    sleep: Duration,
}

impl<R> TestHooks<R> {
    /// Parses a `TETTO_TEST_HOOKS` value; unknown words are an error.
    pub fn parse(inner: R, spec: &str) -> Result<TestHooks<R>, String> {
        let mut h = TestHooks {
            inner,
            attrs: false,
            sleep: Duration::ZERO,
        };
        for word in spec.split(',').map(str::trim).filter(|w| !w.is_empty()) {
            if word == "attrs" {
                h.attrs = true;
            } else if let Some(ms) = word.strip_prefix("sleep-ms=") {
                let ms: u64 = ms
                    .parse()
                    .map_err(|_| format!("{ENV}: bad sleep-ms value '{ms}'"))?;
                h.sleep = Duration::from_millis(ms);
            } else {
                return Err(format!("{ENV}: unknown hook '{word}'"));
            }
        }
        Ok(h)
    }
}

impl<R: Reconstruct> Reconstruct for TestHooks<R> {
    fn reconstruct(
        &self,
        input: &BuildingInputs,
        params: &JobParams,
    ) -> Result<BuildingModel, JobError> {
        std::thread::sleep(self.sleep);
        if self.attrs {
            if let Some(ms) = input
                .attrs
                .get("tetto_test_sleep_ms")
                .and_then(|v| v.as_u64())
            {
                std::thread::sleep(Duration::from_millis(ms));
            }
            if input
                .attrs
                .get("tetto_test_panic")
                .and_then(|v| v.as_bool())
                == Some(true)
            {
                panic!("tetto test panic in footprint {}", input.footprint_id);
            }
        }
        self.inner.reconstruct(input, params)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hooks_parse_and_unknown_words_are_refused() {
        let h = TestHooks::parse((), "attrs, sleep-ms=250").unwrap();
        assert!(h.attrs);
        assert_eq!(h.sleep, Duration::from_millis(250));
        assert!(TestHooks::parse((), "panic")
            .unwrap_err()
            .contains("unknown hook 'panic'"));
        assert!(TestHooks::parse((), "sleep-ms=x").is_err());
    }
}
