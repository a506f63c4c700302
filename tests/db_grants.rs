//! `tetto db grant-worker` / `grant-reader`: the roles can do their job and are refused
//! everything else.

mod common;

use common::{output_text, tetto_cmd, TestDb};

/// The test database's URL with another user.
fn as_user(url: &str, user: &str) -> String {
    let rest = url.split_once("://").map_or(url, |(_, r)| r);
    let host_part = rest.split_once('@').map_or(rest, |(_, h)| h);
    format!("postgres://{user}@{host_part}")
}

async fn refused(client: &tokio_postgres::Client, sql: &str) -> bool {
    match client.batch_execute(sql).await {
        Ok(()) => false,
        Err(e) => e.code().map(|c| c.code()) == Some("42501"), // insufficient_privilege
    }
}

#[tokio::test]
async fn a_worker_role_works_and_a_reader_only_reads() {
    let db = TestDb::migrated(28992).await;
    let _town = common::import_town(&db, 5, 6);
    let suffix = std::process::id();
    let (worker, reader) = (format!("tetto_w_{suffix}"), format!("tetto_r_{suffix}"));
    for (cmd, role) in [("grant-worker", &worker), ("grant-reader", &reader)] {
        let out = db.tetto(&["db", cmd, role]);
        assert!(out.status.success(), "{}", output_text(&out));
        // Idempotent.
        assert!(db.tetto(&["db", cmd, role]).status.success());
    }
    let bad = db.tetto(&["db", "grant-worker", "x\"; DROP TABLE tetto.job; --"]);
    assert!(!bad.status.success());

    // The worker role runs the whole queue.
    let out = tetto_cmd()
        .env("DATABASE_URL", as_user(&db.url, &worker))
        .args(["work", "--until-empty"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", output_text(&out));
    let admin = db.connect().await;
    let stored: i64 = admin
        .query_one("SELECT count(*) FROM tetto.building", &[])
        .await
        .unwrap()
        .get(0);
    assert_eq!(stored, 6);

    let w = tetto::db::DbTarget::parse(&as_user(&db.url, &worker))
        .unwrap()
        .connect()
        .await
        .unwrap();
    for sql in [
        "DROP TABLE tetto.job",
        "ALTER TABLE tetto.building ADD COLUMN x int",
        "DELETE FROM tetto.footprint",
        "UPDATE tetto.footprint SET attrs = '{}'",
        "TRUNCATE tetto.surface",
        "CREATE TABLE tetto.evil (x int)",
    ] {
        assert!(refused(&w, sql).await, "worker may not: {sql}");
    }
    let r = tetto::db::DbTarget::parse(&as_user(&db.url, &reader))
        .unwrap()
        .connect()
        .await
        .unwrap();
    let seen: i64 = r
        .query_one("SELECT count(*) FROM tetto.roof_solar", &[])
        .await
        .unwrap()
        .get(0);
    assert!(seen > 0, "the reader reads the views");
    for sql in [
        "UPDATE tetto.job SET state = 'pending'",
        "INSERT INTO tetto.footprint (ref, geom) VALUES ('x', 'SRID=28992;MULTIPOLYGON(((0 0,1 0,1 1,0 0)))')",
        "DELETE FROM tetto.building",
        "SELECT tetto.reprocess_all()",
    ] {
        assert!(refused(&r, sql).await, "reader may not: {sql}");
    }
    drop((w, r, admin));
    let name = db.name.clone();
    drop(db);
    let admin = tetto::db::DbTarget::parse(&common::admin_url())
        .unwrap()
        .connect()
        .await
        .unwrap();
    for role in [&worker, &reader] {
        let _ = admin
            .batch_execute(&format!("DROP ROLE IF EXISTS \"{role}\""))
            .await;
    }
    let _ = name;
}
