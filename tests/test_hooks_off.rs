//! A build without the cargo feature `test-hooks` carries no fault injection: the
//! binary does not contain the name `TETTO_TEST_HOOKS`, and a worker started with
//! `TETTO_TEST_HOOKS=attrs` stores a footprint whose attributes ask for a panic like
//! any other. The plain binary comes from `make test`, which builds
//! `cargo build --release --bin tetto` before the test build and passes the copy it
//! keeps as `TETTO_PLAIN_BIN`; without that variable this test fails.

mod common;
#[path = "common/hooks.rs"]
mod hooks;
#[path = "common/queue.rs"]
mod q;

use std::path::PathBuf;
use std::process::{Command, Stdio};

use common::{output_text, TestDb};

/// The plain release binary `make test` built.
fn plain_bin() -> PathBuf {
    let path = std::env::var_os("TETTO_PLAIN_BIN")
        .map(PathBuf::from)
        .expect(
            "TETTO_PLAIN_BIN is not set: run `make test`, or `cargo build --release --bin tetto`, \
         copy target/release/tetto elsewhere and point TETTO_PLAIN_BIN at the copy",
        );
    assert!(
        path.is_file(),
        "TETTO_PLAIN_BIN={}: no such file",
        path.display()
    );
    path
}

fn contains(haystack: &[u8], needle: &[u8]) -> bool {
    haystack.windows(needle.len()).any(|w| w == needle)
}

#[test]
fn the_plain_binary_does_not_contain_the_hooks_variable() {
    let plain = std::fs::read(plain_bin()).expect("reading the plain binary");
    assert!(
        !contains(&plain, hooks::ENV.as_bytes()),
        "the plain build contains {}",
        hooks::ENV
    );
    // The search finds the name where it is: in the build under test when it has the
    // hooks (as under `make test`).
    if cfg!(feature = "test-hooks") {
        let hooked = std::fs::read(env!("CARGO_BIN_EXE_tetto")).expect("reading the test build");
        assert!(
            contains(&hooked, hooks::ENV.as_bytes()),
            "the test-hooks build does not contain {}",
            hooks::ENV
        );
    }
}

#[tokio::test(flavor = "multi_thread")]
async fn the_plain_worker_ignores_the_hooks_variable() {
    let db = TestDb::migrated(28992).await;
    let c = db.connect().await;
    q::seed(&c, 2, "{}", true).await;
    let asks_to_panic = q::seed(&c, 1, r#"{"tetto_test_panic": true}"#, true).await[0];
    let mut cmd = Command::new(plain_bin());
    for v in ["PGHOST", "PGPORT", "PGUSER", "PGPASSWORD", "PGDATABASE"] {
        cmd.env_remove(v);
    }
    let out = cmd
        .env("DATABASE_URL", &db.url)
        .env("RUST_LOG", "warn")
        .env(hooks::ENV, "attrs")
        .args(["work", "--until-empty", "--threads", "2"])
        .stdin(Stdio::null())
        .output()
        .expect("running the plain binary");
    assert!(out.status.success(), "{}", output_text(&out));
    assert!(
        !output_text(&out).contains("test hooks"),
        "{}",
        output_text(&out)
    );
    assert_eq!(
        q::counts(&c).await,
        (0, 0, 3, 0),
        "pending, running, done, failed"
    );
    let r = c
        .query_one(
            "SELECT j.state::text, j.last_error, b.lod, b.valid FROM tetto.job j
             JOIN tetto.building b ON b.footprint_id = j.footprint_id
             WHERE j.footprint_id = $1",
            &[&asks_to_panic],
        )
        .await
        .expect("a building for the footprint that asked for a panic");
    let (state, last_error): (String, Option<String>) = (r.get(0), r.get(1));
    assert_eq!(state, "done");
    assert_eq!(last_error, None);
    assert!(r.get::<_, bool>(3), "the stored building is valid");
    eprintln!(
        "plain worker: footprint {asks_to_panic} stored as LoD {}",
        r.get::<_, String>(2)
    );
}
