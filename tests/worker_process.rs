//! `tetto work` processes against a real PostGIS: several workers share the queue,
//! a killed or paused worker loses nothing and overwrites nothing, failures and panics
//! are recorded, NOTIFY and polling wake idle workers, edits rebuild buildings.

mod common;
#[path = "common/hooks.rs"]
mod hooks;
#[path = "common/queue.rs"]
mod q;

use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use common::{output_text, tetto_cmd, TestDb};

/// A `tetto work` child whose stderr goes to a temporary file.
struct Worker {
    child: Child,
    log: tempfile::NamedTempFile,
}

impl Worker {
    fn start(db: &TestDb, args: &[&str], hook_spec: Option<&str>) -> Worker {
        let log = tempfile::NamedTempFile::new().unwrap();
        let mut cmd = tetto_cmd();
        // A backtrace takes long to symbolize in a debug build; the timing tests don't
        // want it counted.
        cmd.env("DATABASE_URL", &db.url)
            .env("RUST_BACKTRACE", "0")
            .arg("work")
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::from(log.reopen().unwrap()));
        if let Some(h) = hook_spec {
            cmd.env(hooks::ENV, hooks::spec(h));
        }
        Worker {
            child: cmd.spawn().unwrap(),
            log,
        }
    }

    fn pid(&self) -> u32 {
        self.child.id()
    }

    fn signal(&self, sig: &str) {
        let ok = Command::new("kill")
            .args([sig, &self.pid().to_string()])
            .status()
            .unwrap();
        assert!(ok.success(), "kill {sig} failed");
    }

    fn log(&self) -> String {
        std::fs::read_to_string(self.log.path()).unwrap_or_default()
    }

    /// Waits for the process to exit, killing it after `timeout`.
    fn wait(&mut self, timeout: Duration) -> ExitStatus {
        let start = Instant::now();
        loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                return s;
            }
            if start.elapsed() > timeout {
                let _ = self.child.kill();
                panic!(
                    "worker {} still running after {timeout:?}:\n{}",
                    self.pid(),
                    self.log()
                );
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Fast leases so that rescue tests take seconds.
const FAST: [&str; 4] = ["--lease-secs", "1", "--heartbeat-secs", "0.3"];

async fn running_under(c: &tokio_postgres::Client, pid: u32) -> Vec<(i64, i64)> {
    c.query(
        "SELECT footprint_id, lease_token FROM tetto.job
         WHERE state = 'running' AND split_part(lease_owner, ':', 2) = $1 ORDER BY footprint_id",
        &[&pid.to_string()],
    )
    .await
    .unwrap()
    .iter()
    .map(|r| (r.get(0), r.get(1)))
    .collect()
}

#[tokio::test(flavor = "multi_thread")]
async fn three_workers_store_every_building_exactly_once() {
    let db = TestDb::migrated(28992).await;
    let c = db.connect().await;
    q::seed(&c, 2000, "{}", true).await;
    let args = ["--until-empty", "--batch", "25", "--threads", "2"];
    let mut workers: Vec<Worker> = (0..3).map(|_| Worker::start(&db, &args, None)).collect();
    for w in &mut workers {
        let s = w.wait(Duration::from_secs(180));
        assert!(s.success(), "{s:?}\n{}", w.log());
    }
    assert_eq!(q::counts(&c).await, (0, 0, 2000, 0));
    assert_eq!(q::finishes_and_buildings(&c).await, (2000, 2000));
    let r = c
        .query_one(
            "SELECT count(*), count(*) FILTER (WHERE kind = 'RoofSurface' AND abs(ST_ZMin(geom) - $1) < 1e-9),
                    (SELECT count(*) FROM tetto.building WHERE abs(ground_height - $2) < 1e-9 AND abs(h_70p - $1) < 1e-9
                       AND abs(volume - 80 * ($1 - $2)) < 1e-6)
             FROM tetto.surface",
            &[&q::ROOF_Z, &q::GROUND_Z],
        )
        .await
        .unwrap();
    assert_eq!(
        (r.get::<_, i64>(0), r.get::<_, i64>(1), r.get::<_, i64>(2)),
        (12000, 2000, 2000)
    );
    let tokens: i64 = c
        .query_one(
            "SELECT count(DISTINCT lease_token) FROM tetto.building",
            &[],
        )
        .await
        .unwrap()
        .get(0);
    assert_eq!(tokens, 2000, "every building written under its own lease");
}

#[tokio::test(flavor = "multi_thread")]
async fn a_killed_worker_s_jobs_come_back_after_their_lease_and_finish() {
    let db = TestDb::migrated(28992).await;
    let c = db.connect().await;
    q::seed(&c, 20, "{}", true).await;
    let mut a = {
        let mut args = vec!["--batch", "5", "--threads", "2"];
        args.extend(FAST);
        Worker::start(&db, &args, Some("sleep-ms=20000"))
    };
    let pid = a.pid();
    q::wait_until(Duration::from_secs(20), "worker A to hold jobs", || async {
        running_under(&c, pid).await.len() >= 5
    })
    .await;
    let held = running_under(&c, pid).await;
    a.signal("-KILL");
    a.wait(Duration::from_secs(5));

    let mut args = vec!["--until-empty", "--batch", "5"];
    args.extend(FAST);
    let mut b = Worker::start(&db, &args, None);
    let s = b.wait(Duration::from_secs(60));
    assert!(s.success(), "{s:?}\n{}", b.log());
    assert_eq!(q::counts(&c).await, (0, 0, 20, 0));
    assert_eq!(q::finishes_and_buildings(&c).await, (20, 20));
    for (id, token) in held {
        let r = c
            .query_one(
                "SELECT j.rescues, j.attempts, b.lease_token FROM tetto.job j JOIN tetto.building b USING (footprint_id)
                 WHERE footprint_id = $1",
                &[&id],
            )
            .await
            .unwrap();
        assert_eq!(
            (r.get::<_, i32>(0), r.get::<_, i32>(1)),
            (1, 2),
            "footprint {id}"
        );
        assert!(r.get::<_, i64>(2) > token);
    }
}

/// (building.lease_token, building.updated_at, job.finishes, job.state)
async fn building_row(c: &tokio_postgres::Client, id: i64) -> (i64, String, i32, String) {
    let r = c
        .query_one(
            "SELECT b.lease_token, b.updated_at::text, j.finishes, j.state::text
             FROM tetto.building b JOIN tetto.job j USING (footprint_id) WHERE footprint_id = $1",
            &[&id],
        )
        .await
        .unwrap();
    (r.get(0), r.get(1), r.get(2), r.get(3))
}

#[tokio::test(flavor = "multi_thread")]
async fn a_paused_worker_s_late_result_is_refused_and_the_newer_one_stands() {
    let db = TestDb::migrated(28992).await;
    let c = db.connect().await;
    let ids = q::seed(&c, 1, "{}", true).await;
    let mut a = {
        let mut args = vec!["--batch", "1"];
        args.extend(FAST);
        Worker::start(&db, &args, Some("sleep-ms=3000"))
    };
    let pid = a.pid();
    q::wait_until(Duration::from_secs(20), "worker A to claim", || async {
        !running_under(&c, pid).await.is_empty()
    })
    .await;
    let token_a = running_under(&c, pid).await[0].1;
    a.signal("-STOP");

    let mut args = vec!["--until-empty"];
    args.extend(FAST);
    let mut b = Worker::start(&db, &args, None);
    let s = b.wait(Duration::from_secs(30));
    assert!(s.success(), "{s:?}\n{}", b.log());
    let before = building_row(&c, ids[0]).await;
    assert!(before.0 > token_a);
    assert_eq!((before.2, before.3.as_str()), (1, "done"));

    a.signal("-CONT");
    let start = Instant::now();
    while !a.log().contains(&format!(
        "building {}: lease lost, result discarded",
        ids[0]
    )) {
        assert!(
            start.elapsed() < Duration::from_secs(15),
            "no lease-lost warning:\n{}",
            a.log()
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    a.signal("-TERM");
    let s = a.wait(Duration::from_secs(10));
    assert!(s.success(), "{s:?}\n{}", a.log());
    assert_eq!(
        building_row(&c, ids[0]).await,
        before,
        "the late write changed the building"
    );
}

#[tokio::test(flavor = "multi_thread")]
async fn a_panicking_building_fails_with_its_message_and_the_others_finish() {
    let db = TestDb::migrated(28992).await;
    let c = db.connect().await;
    q::seed(&c, 9, "{}", true).await;
    let bad = q::seed(&c, 1, r#"{"tetto_test_panic": true}"#, true).await[0];
    let slow = q::seed(&c, 1, r#"{"tetto_test_sleep_ms": 4000}"#, true).await[0];
    let mut w = Worker::start(
        &db,
        &[
            "--until-empty",
            "--threads",
            "2",
            "--building-timeout-secs",
            "1.5",
        ],
        Some("attrs"),
    );
    let s = w.wait(Duration::from_secs(30));
    assert!(s.success(), "{s:?}\n{}", w.log());
    assert_eq!(q::counts(&c).await, (0, 0, 9, 2));
    let err = |id: i64| {
        let c = &c;
        async move {
            c.query_one(
                "SELECT last_error FROM tetto.job WHERE footprint_id = $1",
                &[&id],
            )
            .await
            .unwrap()
            .get::<_, String>(0)
        }
    };
    assert_eq!(
        err(bad).await,
        format!("panic in reconstruct: tetto test panic in footprint {bad}")
    );
    assert_eq!(err(slow).await, "timed out after 1.5 s");
}

#[tokio::test(flavor = "multi_thread")]
async fn a_footprint_without_points_fails_at_once_and_status_reports_it() {
    let db = TestDb::migrated(28992).await;
    let c = db.connect().await;
    q::seed(&c, 3, "{}", true).await;
    let none = q::seed(&c, 1, "{}", false).await[0];
    let out = db.tetto(&["work", "--until-empty"]);
    assert!(out.status.success(), "{}", output_text(&out));
    let r = c
        .query_one(
            "SELECT state::text, attempts, last_error FROM tetto.job WHERE footprint_id = $1",
            &[&none],
        )
        .await
        .unwrap();
    assert_eq!(
        (
            r.get::<_, String>(0),
            r.get::<_, i32>(1),
            r.get::<_, String>(2)
        ),
        ("failed".into(), 1, format!("footprint {none}: no points"))
    );
    let out = db.tetto(&["status", "--json"]);
    assert!(out.status.success(), "{}", output_text(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        (
            v["done"].as_i64(),
            v["failed"].as_i64(),
            v["pending"].as_i64()
        ),
        (Some(3), Some(1), Some(0))
    );
    assert_eq!(v["top_errors"][0][0], "no points");
    assert_eq!(v["top_errors"][0][1], 1);
    let text = db.tetto(&["status"]);
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(
        text.contains("done 3") && text.contains("failed 1"),
        "{text}"
    );
    // `reprocess --failed` queues it again.
    let out = db.tetto(&["reprocess", "--failed"]);
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim(),
        "1",
        "{}",
        output_text(&out)
    );
    assert_eq!(q::counts(&c).await, (1, 0, 3, 0));
}

async fn listening(c: &tokio_postgres::Client) -> i64 {
    c.query_one(
        // sql/job_listen.sql goes out with its header comment.
        "SELECT count(*) FROM pg_stat_activity WHERE datname = current_database() AND query LIKE '%LISTEN tetto_jobs%' AND pid <> pg_backend_pid()",
        &[],
    )
    .await
    .unwrap()
    .get(0)
}

/// Inserts one footprint with its points in one transaction; returns its id and when
/// the transaction committed.
async fn insert_one(c: &tokio_postgres::Client) -> (i64, Instant) {
    c.batch_execute("BEGIN").await.unwrap();
    let id = q::seed(c, 1, "{}", true).await[0];
    c.batch_execute("COMMIT").await.unwrap();
    (id, Instant::now())
}

async fn claimed_after(
    c: &tokio_postgres::Client,
    id: i64,
    since: Instant,
    timeout: Duration,
) -> Duration {
    loop {
        let attempts: i32 = c
            .query_one(
                "SELECT attempts FROM tetto.job WHERE footprint_id = $1",
                &[&id],
            )
            .await
            .unwrap()
            .get(0);
        if attempts > 0 {
            return since.elapsed();
        }
        assert!(
            since.elapsed() < timeout,
            "footprint {id} not claimed within {timeout:?}"
        );
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
}

#[tokio::test(flavor = "multi_thread")]
async fn an_idle_worker_claims_a_new_footprint_within_a_second_by_notify() {
    let db = TestDb::migrated(28992).await;
    let c = db.connect().await;
    let mut w = Worker::start(&db, &["--poll-secs", "60"], None);
    q::wait_until(Duration::from_secs(20), "the worker to LISTEN", || async {
        listening(&c).await == 1
    })
    .await;
    // Let it reach its idle wait.
    tokio::time::sleep(Duration::from_millis(300)).await;
    for _ in 0..3 {
        let (id, t) = insert_one(&c).await;
        let took = claimed_after(&c, id, t, Duration::from_secs(5)).await;
        assert!(took < Duration::from_secs(1), "claimed after {took:?}");
    }
    q::wait_until(Duration::from_secs(10), "the three buildings", || async {
        q::counts(&c).await.2 == 3
    })
    .await;
    w.signal("-TERM");
    let s = w.wait(Duration::from_secs(20));
    assert!(s.success(), "{s:?}\n{}", w.log());
    assert_eq!(q::counts(&c).await, (0, 0, 3, 0));
}

#[tokio::test(flavor = "multi_thread")]
async fn with_poll_only_a_new_footprint_is_claimed_within_the_poll_interval() {
    let db = TestDb::migrated(28992).await;
    let c = db.connect().await;
    let mut w = Worker::start(&db, &["--poll-only", "--poll-secs", "0.5"], None);
    q::wait_until(Duration::from_secs(20), "the worker to connect", || async {
        let n: i64 = c
            .query_one(
                "SELECT count(*) FROM pg_stat_activity WHERE datname = current_database() AND application_name = 'tetto'",
                &[],
            )
            .await
            .unwrap()
            .get(0);
        n >= 2
    })
    .await;
    tokio::time::sleep(Duration::from_millis(300)).await;
    assert_eq!(listening(&c).await, 0, "--poll-only must not LISTEN");
    let (id, t) = insert_one(&c).await;
    let took = claimed_after(&c, id, t, Duration::from_secs(5)).await;
    assert!(took < Duration::from_millis(900), "claimed after {took:?}");
    w.signal("-TERM");
    assert!(w.wait(Duration::from_secs(20)).success(), "{}", w.log());
}

#[tokio::test(flavor = "multi_thread")]
async fn editing_a_footprint_or_reprocessing_rebuilds_its_building() {
    let db = TestDb::migrated(28992).await;
    let c = db.connect().await;
    let mut w = Worker::start(&db, &["--poll-secs", "60"], None);
    let ids = q::seed(&c, 3, "{}", true).await;
    let finishes = |id: i64| {
        let c = &c;
        async move {
            c.query_one(
                "SELECT finishes FROM tetto.job WHERE footprint_id = $1 AND state = 'done'",
                &[&id],
            )
            .await
            .map(|r| r.get::<_, i32>(0))
            .unwrap_or(0)
        }
    };
    q::wait_until(Duration::from_secs(20), "the first build", || async {
        q::counts(&c).await.2 == 3
    })
    .await;
    assert_eq!(finishes(ids[0]).await, 1);

    // A larger footprint: the rebuilt building takes its outline.
    c.execute(
        "UPDATE tetto.footprint SET geom = ST_Multi(ST_MakeEnvelope(85000, 447000, 85012, 447008, 28992)) WHERE id = $1",
        &[&ids[0]],
    )
    .await
    .unwrap();
    q::wait_until(
        Duration::from_secs(5),
        "the rebuild after the edit",
        || async { finishes(ids[0]).await == 2 },
    )
    .await;
    let xmax: f64 = c
        .query_one(
            "SELECT ST_XMax(geom) FROM tetto.building WHERE footprint_id = $1",
            &[&ids[0]],
        )
        .await
        .unwrap()
        .get(0);
    assert_eq!(xmax, 85012.0);

    c.execute("SELECT tetto.reprocess(ARRAY[$1::bigint])", &[&ids[1]])
        .await
        .unwrap();
    q::wait_until(
        Duration::from_secs(5),
        "the rebuild after reprocess",
        || async { finishes(ids[1]).await == 2 },
    )
    .await;

    let out = db.tetto(&[
        "reprocess",
        "--bbox",
        "85039,447000,85041,447008",
        "--params",
        r#"{"recon": {"smoothness": 0.07}}"#,
    ]);
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim(),
        "1",
        "{}",
        output_text(&out)
    );
    q::wait_until(
        Duration::from_secs(5),
        "the rebuild after reprocess --bbox",
        || async { finishes(ids[2]).await == 2 },
    )
    .await;
    let (hash_new, hash_old): (String, String) = {
        let r = c
            .query_one(
                "SELECT (SELECT params_hash FROM tetto.building WHERE footprint_id = $1),
                        (SELECT params_hash FROM tetto.building WHERE footprint_id = $2)",
                &[&ids[2], &ids[1]],
            )
            .await
            .unwrap();
        (r.get(0), r.get(1))
    };
    assert_ne!(hash_new, hash_old, "new parameters give a new params_hash");
    assert_eq!(q::finishes_and_buildings(&c).await, (6, 3));
    w.signal("-TERM");
    assert!(w.wait(Duration::from_secs(20)).success(), "{}", w.log());
}

#[tokio::test(flavor = "multi_thread")]
async fn sigterm_gives_back_unfinished_jobs_after_the_grace_period_and_exits_0() {
    let db = TestDb::migrated(28992).await;
    let c = db.connect().await;
    q::seed(&c, 4, "{}", true).await;
    let mut w = Worker::start(
        &db,
        &["--batch", "4", "--threads", "1", "--grace-secs", "0.5"],
        Some("sleep-ms=20000"),
    );
    let pid = w.pid();
    q::wait_until(Duration::from_secs(20), "the worker to claim", || async {
        running_under(&c, pid).await.len() == 4
    })
    .await;
    let t = Instant::now();
    w.signal("-TERM");
    let s = w.wait(Duration::from_secs(10));
    assert!(s.success(), "{s:?}\n{}", w.log());
    assert!(
        t.elapsed() < Duration::from_secs(5),
        "took {:?}",
        t.elapsed()
    );
    let r = c
        .query_one(
            "SELECT count(*) FILTER (WHERE state = 'pending' AND lease_owner IS NULL AND attempts = 0) FROM tetto.job",
            &[],
        )
        .await
        .unwrap();
    assert_eq!(r.get::<_, i64>(0), 4);
}
