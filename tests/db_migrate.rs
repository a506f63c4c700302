//! `tetto db migrate`: idempotent, safe from two processes at once, SRID kept.

mod common;

use common::{output_text, tetto_cmd, TestDb};

#[tokio::test]
async fn migrate_twice_is_a_no_op_and_keeps_the_srid() {
    let db = TestDb::new().await;
    let first = db.tetto(&["db", "migrate", "--srid", "28992"]);
    assert!(first.status.success(), "{}", output_text(&first));
    let again = db.tetto(&["db", "migrate"]);
    assert!(again.status.success(), "{}", output_text(&again));
    let client = db.connect().await;
    let srid: i32 = client
        .query_one("SELECT srid FROM tetto.settings", &[])
        .await
        .unwrap()
        .get(0);
    assert_eq!(srid, 28992);
    let typ: String = client
        .query_one(
            "SELECT type || ':' || srid FROM geometry_columns WHERE f_table_schema = 'tetto' AND f_table_name = 'building' AND f_geometry_column = 'geom'",
            &[],
        )
        .await
        .unwrap()
        .get(0);
    assert_eq!(typ, "MULTIPOLYGON:28992");
}

#[tokio::test]
async fn two_processes_migrating_at_once_both_succeed() {
    let db = TestDb::new().await;
    let spawn = || {
        tetto_cmd()
            .env("DATABASE_URL", &db.url)
            .args(["db", "migrate", "--srid", "28992"])
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (a, b) = (spawn(), spawn());
    let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
    assert!(a.status.success(), "{}", output_text(&a));
    assert!(b.status.success(), "{}", output_text(&b));
    let client = db.connect().await;
    let n: i64 = client
        .query_one("SELECT count(*) FROM tetto.schema_history", &[])
        .await
        .unwrap()
        .get(0);
    let files = std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/migrations"))
        .unwrap()
        .count() as i64;
    assert_eq!(n, files, "each migration applied exactly once");
}

#[tokio::test]
async fn a_different_srid_later_is_refused_with_both_numbers() {
    let db = TestDb::new().await;
    assert!(db
        .tetto(&["db", "migrate", "--srid", "28992"])
        .status
        .success());
    let out = db.tetto(&["db", "migrate", "--srid", "2154"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("28992") && err.contains("2154"), "{err}");
}

#[tokio::test]
async fn a_new_database_without_srid_names_the_flag() {
    let db = TestDb::new().await;
    let out = db.tetto(&["db", "migrate"]);
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("--srid"),
        "{}",
        output_text(&out)
    );
}

#[test]
fn an_unreachable_database_is_one_line_without_the_password() {
    let out = tetto_cmd()
        .args([
            "--db",
            "postgres://alice:hunter2@127.0.0.1:1/nowhere",
            "db",
            "migrate",
            "--srid",
            "28992",
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("hunter2"), "{err}");
    assert!(err.contains("127.0.0.1:1"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}
