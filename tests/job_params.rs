//! Job parameters checked where they enter, against a real PostGIS: `tetto reprocess
//! --params` and the SQL functions `tetto.reprocess*` refuse unknown keys and bad values
//! with one line and change no job; `tetto.job_param_key` (migration V6) lists exactly
//! the keys the Rust types define; missing `--ids` are named; `tetto status` groups
//! errors that differ only by footprint id; logs to a pipe carry no colour codes.

mod common;
#[path = "common/queue.rs"]
mod q;

use common::{output_text, TestDb};
use serde_json::{json, Value};
use tetto::params::{self, KeyType, ParamKey};
use tokio_postgres::Client;

/// Every job as text, to compare before and after a refused request.
async fn jobs(c: &Client) -> Vec<String> {
    c.query(
        "SELECT format('%s %s %s %s %s %s', footprint_id, state, attempts, params, lease_token, updated_at)
         FROM tetto.job ORDER BY footprint_id",
        &[],
    )
    .await
    .unwrap()
    .iter()
    .map(|r| r.get(0))
    .collect()
}

/// 160 footprints with jobs in every state but running.
async fn town(db: &TestDb) -> (Client, Vec<i64>) {
    let c = db.connect().await;
    let ids = q::seed(&c, 160, "{}", false).await;
    c.batch_execute(
        "UPDATE tetto.job SET state = 'done' WHERE footprint_id % 3 = 0;
         UPDATE tetto.job SET state = 'failed', last_error = 'footprint ' || footprint_id || ': no points'
         WHERE footprint_id % 3 = 1;",
    )
    .await
    .unwrap();
    (c, ids)
}

/// The database's message for a refused statement.
async fn sql_refusal(c: &Client, sql: &str, params: &str) -> String {
    match c.query_one(sql, &[&params]).await {
        Ok(r) => panic!("{sql} with {params} queued {:?}", r.get::<_, i32>(0)),
        Err(e) => {
            let d = e.as_db_error().expect("a database error");
            assert_eq!(d.code().code(), "22023", "{sql}: {}", d.message());
            d.message().to_string()
        }
    }
}

fn rust_refusal(params: &str) -> String {
    let v: Value = serde_json::from_str(params).unwrap();
    params::check(&v).unwrap_err().to_string()
}

#[tokio::test]
async fn the_issues_bad_params_are_refused_with_one_line_and_no_job_changes() {
    let db = TestDb::migrated(28992).await;
    let (c, _) = town(&db).await;
    let before = jobs(&c).await;
    let cases = [
        (
            r#"{"recon":{"plane_epsilon_m":"abc"}}"#,
            r#"job parameters: recon.plane_epsilon_m must be a number > 0, got "abc""#,
        ),
        (
            r#"{"base_mod":"flat-min"}"#,
            r#"job parameters: unknown key "base_mod" (allowed: base_mode, recon)"#,
        ),
    ];
    for (bad, line) in cases {
        let out = db.tetto(&["reprocess", "--all", "--params", bad]);
        assert!(!out.status.success(), "{bad}: {}", output_text(&out));
        assert_eq!(
            String::from_utf8_lossy(&out.stdout),
            "",
            "{bad}: nothing queued"
        );
        assert_eq!(
            String::from_utf8_lossy(&out.stderr),
            format!("tetto: error: {line}\n"),
            "{bad}"
        );
        for sql in [
            "SELECT tetto.reprocess_all($1::text::jsonb)",
            "SELECT tetto.reprocess_failed($1::text::jsonb)",
            "SELECT tetto.reprocess(ARRAY[1, 2]::bigint[], $1::text::jsonb)",
            "SELECT tetto.reprocess(ST_MakeEnvelope(0, 0, 1e6, 1e6, 28992), $1::text::jsonb)",
            "SELECT tetto.queue_footprints(ARRAY[1]::bigint[], $1::text::jsonb)",
        ] {
            assert_eq!(sql_refusal(&c, sql, bad).await, line, "{sql}");
        }
    }
    assert_eq!(jobs(&c).await, before, "no job changed state");
}

#[tokio::test]
async fn rust_and_sql_refuse_the_same_values_with_the_same_line() {
    let db = TestDb::migrated(28992).await;
    let c = db.connect().await;
    let bad = [
        r#"[1]"#,
        r#""terrain""#,
        r#"{"recon": 3}"#,
        r#"{"recon": null}"#,
        r#"{"base_mode": "flat"}"#,
        r#"{"base_mode": 1}"#,
        r#"{"recon": {"knn": 0}}"#,
        r#"{"recon": {"knn": -3}}"#,
        r#"{"recon": {"knn": 2.5}}"#,
        r#"{"recon": {"knn": 3000000000}}"#,
        r#"{"recon": {"knn": "10"}}"#,
        r#"{"recon": {"plane_epsilon_m": 0}}"#,
        r#"{"recon": {"plane_epsilon_m": null}}"#,
        r#"{"recon": {"smoothness": -1}}"#,
        r#"{"recon": {"flat_roof_quantile": 2}}"#,
        r#"{"recon": {"knn": 8, "zzz": 1}}"#,
        r#"{"recon": {"aaa": 1, "knn": "x"}}"#,
        r#"{"base_mode": "terrain", "extra": true}"#,
    ];
    for p in bad {
        let sql = sql_refusal(&c, "SELECT tetto.reprocess_all($1::text::jsonb)", p).await;
        assert_eq!(sql, rust_refusal(p), "{p}");
        assert!(!sql.contains('\n'), "{sql}");
    }
    // What one accepts, the other accepts.
    for p in [
        r#"{}"#,
        r#"{"base_mode": "flat-percentile"}"#,
        r#"{"recon": {}}"#,
        r#"{"recon": {"knn": 12, "smoothness": 0, "flat_roof_quantile": 1, "plane_epsilon_m": 0.15}}"#,
    ] {
        let v: Value = serde_json::from_str(p).unwrap();
        params::JobParams::from_overrides(Some(&v)).unwrap();
        c.query_one("SELECT tetto.reprocess_all($1::text::jsonb)", &[&p])
            .await
            .unwrap_or_else(|e| panic!("{p}: {e}"));
    }
}

/// The `INSERT` row a migration adds for a key (printed when the table lags behind).
fn sql_row(k: &ParamKey) -> String {
    let num = |x: Option<f64>| x.map_or("NULL".to_string(), |x| x.to_string());
    let allowed = if k.allowed.is_empty() {
        "'{}'".to_string()
    } else {
        let quoted: Vec<String> = k.allowed.iter().map(|a| format!("'{a}'")).collect();
        format!("ARRAY[{}]", quoted.join(","))
    };
    format!(
        "('{}', '{}', {allowed}, {}, {}, {}, '{}')",
        k.path,
        k.kind.as_str(),
        num(k.minimum),
        k.exclusive_minimum,
        num(k.maximum),
        k.expected()
    )
}

#[tokio::test]
async fn the_sql_key_table_lists_exactly_the_rust_keys() {
    let db = TestDb::migrated(28992).await;
    let c = db.connect().await;
    let rows = c
        .query(
            "SELECT path, type, allowed, minimum::float8, exclusive_minimum, maximum::float8, expected
             FROM tetto.job_param_key ORDER BY path COLLATE \"C\"",
            &[],
        )
        .await
        .unwrap();
    let kind = |t: &str| match t {
        "object" => KeyType::Object,
        "string" => KeyType::String,
        "number" => KeyType::Number,
        "integer" => KeyType::Integer,
        other => panic!("type {other}"),
    };
    let in_sql: Vec<(ParamKey, String)> = rows
        .iter()
        .map(|r| {
            (
                ParamKey {
                    path: r.get(0),
                    kind: kind(r.get(1)),
                    allowed: r.get(2),
                    minimum: r.get(3),
                    exclusive_minimum: r.get(4),
                    maximum: r.get(5),
                },
                r.get(6),
            )
        })
        .collect();
    let in_rust = params::keys();
    for k in &in_rust {
        let found = in_sql.iter().find(|(s, _)| s.path == k.path);
        assert!(
            found.is_some_and(|(s, expected)| s == k && *expected == k.expected()),
            "tetto.job_param_key does not know {} as Rust defines it: add a migration with\n  \
             DELETE FROM tetto.job_param_key WHERE path = '{}';\n  \
             INSERT INTO tetto.job_param_key (path, type, allowed, minimum, exclusive_minimum, maximum, expected) VALUES {};\n\
             (now: {found:?})",
            k.path,
            k.path,
            sql_row(k)
        );
    }
    for (s, _) in &in_sql {
        assert!(
            in_rust.iter().any(|k| k.path == s.path),
            "tetto.job_param_key has {}, which JobParams no longer has: a migration must delete it",
            s.path
        );
    }
    // The parameters name the base modes the way buildings store them.
    let modes: Vec<&str> = tetto::terrain::BaseMode::ALL
        .iter()
        .map(|m| m.as_str())
        .collect();
    assert_eq!(in_sql[0].0.allowed, modes);
}

#[tokio::test]
async fn valid_params_queue_and_missing_ids_are_named_and_queue_nothing() {
    let db = TestDb::migrated(28992).await;
    let (c, ids) = town(&db).await;
    let before = jobs(&c).await;
    let missing = format!("{},{}", ids[159] + 1, ids[159] + 7);
    let asked = format!("{},{missing}", ids[0]);
    let out = db.tetto(&["reprocess", "--ids", &asked]);
    assert!(!out.status.success(), "{}", output_text(&out));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr),
        format!(
            "tetto: error: no footprint with id {}, {}; nothing queued\n",
            ids[159] + 1,
            ids[159] + 7
        )
    );
    assert_eq!(jobs(&c).await, before, "no job changed state");

    let out = common::tetto_cmd()
        .env("DATABASE_URL", &db.url)
        .env("RUST_LOG", "info")
        .args([
            "reprocess",
            "--all",
            "--params",
            r#"{"base_mode":"flat-min","recon":{"plane_epsilon_m":0.15}}"#,
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", output_text(&out));
    assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), "160");
    // Logs to a pipe are plain text.
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("footprints queued"), "{stderr}");
    assert!(
        !stderr.contains('\x1b'),
        "colour codes in a piped log: {stderr:?}"
    );
    let r = c
        .query_one(
            "SELECT count(*) FILTER (WHERE state = 'pending'),
                    count(*) FILTER (WHERE params = $1::jsonb)
             FROM tetto.job",
            &[&json!({"base_mode": "flat-min", "recon": {"plane_epsilon_m": 0.15}})],
        )
        .await
        .unwrap();
    assert_eq!((r.get::<_, i64>(0), r.get::<_, i64>(1)), (160, 160));
}

#[tokio::test]
async fn status_groups_errors_that_differ_only_by_footprint_id() {
    let db = TestDb::migrated(28992).await;
    let c = db.connect().await;
    q::seed(&c, 170, "{}", false).await;
    c.batch_execute(
        "UPDATE tetto.job SET state = 'failed',
             last_error = 'footprint ' || footprint_id || ': job parameters: unknown key \"base_mod\" (allowed: base_mode, recon)'
         WHERE footprint_id <= (SELECT min(footprint_id) + 159 FROM tetto.job);
         UPDATE tetto.job SET state = 'failed', last_error = 'timed out after 300 s'
         WHERE state = 'pending' AND footprint_id % 2 = 0;",
    )
    .await
    .unwrap();
    let out = db.tetto(&["status"]);
    assert!(out.status.success(), "{}", output_text(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    let errors: Vec<&str> = text.lines().skip(2).collect();
    assert_eq!(
        errors,
        [
            r#"     160  job parameters: unknown key "base_mod" (allowed: base_mode, recon)"#,
            "       5  timed out after 300 s",
        ],
        "{text}"
    );
}

#[tokio::test]
async fn a_job_whose_stored_params_do_not_fit_fails_with_the_same_line() {
    let db = TestDb::migrated(28992).await;
    let c = db.connect().await;
    let ids = q::seed(&c, 2, "{}", true).await;
    // Around the checks: a plain UPDATE of the job row.
    c.execute(
        "UPDATE tetto.job SET params = '{\"recon\": {\"knn\": \"ten\"}}' WHERE footprint_id = $1",
        &[&ids[0]],
    )
    .await
    .unwrap();
    let out = db.tetto(&["work", "--until-empty"]);
    assert!(out.status.success(), "{}", output_text(&out));
    let rows = c
        .query(
            "SELECT state::text, coalesce(last_error, '') FROM tetto.job ORDER BY footprint_id",
            &[],
        )
        .await
        .unwrap();
    let got: Vec<(String, String)> = rows.iter().map(|r| (r.get(0), r.get(1))).collect();
    assert_eq!(
        got,
        [
            (
                "failed".to_string(),
                format!(
                    r#"footprint {}: job parameters: recon.knn must be a whole number from 1 to 2147483647, got "ten""#,
                    ids[0]
                )
            ),
            ("done".to_string(), String::new()),
        ]
    );
}
