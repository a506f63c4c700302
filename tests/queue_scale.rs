//! The queue's bookkeeping for large tables (schema V10), against a real PostGIS: the
//! job counts `tetto status` reads from `tetto.job_count` equal count(*) after every
//! kind of change (claims, finishes, failures, rescues, releases, requeues, deletes,
//! concurrent workers, folding, TRUNCATE), and `tetto reprocess --all` in batches
//! queues everything once, fences running leases and refuses bad parameters up front.

mod common;
#[path = "common/queue.rs"]
mod q;

use std::time::Duration;

use common::TestDb;
use serde::Deserialize;
use tetto::db::queue::{self, Failure, Lease, ReprocessError, Selection};
use tetto::db::store::{self, BuildingAttrs, BuildingModel, Finished, Lod};
use tokio_postgres::Client;

const LEASE: Duration = Duration::from_secs(30);

fn finished(lease: Lease) -> Finished {
    Finished {
        lease,
        model: BuildingModel::new(
            Lod::Lod12,
            q::box_solid(85000.0, 447000.0, 0.0, 85010.0, 447008.0, 6.0),
            BuildingAttrs {
                valid: true,
                ..BuildingAttrs::default()
            },
        ),
        params_hash: "test".into(),
        elapsed_ms: 1.0,
    }
}

/// The query KEDA's PostgreSQL scaler runs (`deploy/k8s/keda-scaledobject.yaml`).
fn keda_query() -> String {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/deploy/k8s/keda-scaledobject.yaml"
    );
    let text = std::fs::read_to_string(path).expect("the KEDA manifest");
    let docs: Vec<serde_yaml::Value> = serde_yaml::Deserializer::from_str(&text)
        .map(|d| serde_yaml::Value::deserialize(d).expect("YAML"))
        .collect();
    docs.iter()
        .find(|d| d["kind"] == "ScaledObject")
        .and_then(|d| d["spec"]["triggers"][0]["metadata"]["query"].as_str())
        .expect("a ScaledObject with a query")
        .to_string()
}

/// Every job's state, by footprint id.
async fn job_states(c: &Client) -> Vec<(i64, String)> {
    c.query(
        "SELECT footprint_id, state::text FROM tetto.job ORDER BY 1",
        &[],
    )
    .await
    .unwrap()
    .iter()
    .map(|r| (r.get(0), r.get(1)))
    .collect()
}

/// `tetto status`'s counts against count(*) over tetto.job, with `step` in the message.
async fn assert_counts_kept(c: &Client, step: &str) -> queue::QueueStatus {
    let s = queue::status(c, 0).await.unwrap();
    let (pending, running, done, failed) = q::counts(c).await;
    let ready: i64 = c
        .query_one(
            "SELECT count(*) FROM tetto.job WHERE state = 'pending' AND run_after <= now()",
            &[],
        )
        .await
        .unwrap()
        .get(0);
    assert_eq!(
        (s.pending, s.running, s.done, s.failed, s.ready),
        (pending, running, done, failed, ready),
        "after {step}: kept counts (pending, running, done, failed, ready) against count(*)"
    );
    s
}

#[tokio::test]
async fn kept_job_counts_equal_counting_the_jobs_after_every_kind_of_change() {
    let db = TestDb::migrated(28992).await;
    let c = db.connect().await;
    let ids = q::seed(&c, 40, "{}", false).await;
    assert_eq!(assert_counts_kept(&c, "seeding").await.pending, 40);

    let claims = queue::claim(&c, "w1", 15, LEASE, None).await.unwrap();
    assert_counts_kept(&c, "a claim of 15").await;
    let leases: Vec<Lease> = claims.iter().map(|c| c.lease).collect();

    let done: Vec<Finished> = leases[..5].iter().map(|l| finished(*l)).collect();
    store::finish(&c, 28992, &done, &[]).await.unwrap();
    let s = assert_counts_kept(&c, "5 finishes").await;
    assert_eq!((s.done, s.done_last_minute), (5, 5));

    let failure = |l: Lease, permanent: bool| Failure {
        lease: l,
        error: format!("footprint {}: test", l.footprint_id),
        permanent,
        backoff: Duration::from_secs(3600),
    };
    let failures: Vec<Failure> = leases[5..8]
        .iter()
        .map(|l| failure(*l, true))
        .chain(leases[8..10].iter().map(|l| failure(*l, false)))
        .collect();
    queue::fail(&c, &failures).await.unwrap();
    let s = assert_counts_kept(&c, "3 permanent and 2 retried failures").await;
    assert_eq!(s.failed, 3);
    assert_eq!(
        s.ready,
        s.pending - 2,
        "the 2 retries wait out their backoff"
    );
    // What KEDA scales the workers on is the same number.
    let keda: i64 = c.query_one(&keda_query(), &[]).await.unwrap().get(0);
    assert_eq!(keda, s.ready, "the KEDA query gives the claimable jobs");

    c.execute(
        "UPDATE tetto.job SET lease_until = now() - interval '1 s' WHERE footprint_id = ANY($1)",
        &[&leases[10..12]
            .iter()
            .map(|l| l.footprint_id)
            .collect::<Vec<_>>()],
    )
    .await
    .unwrap();
    queue::rescue_stuck(&c, 10).await.unwrap();
    assert_counts_kept(&c, "2 rescues").await;
    queue::release(&c, &leases[12..13]).await.unwrap();
    assert_counts_kept(&c, "a release").await;

    queue::reprocess(&c, &Selection::Failed, None)
        .await
        .unwrap();
    assert_counts_kept(&c, "reprocess failed").await;
    queue::reprocess(
        &c,
        &Selection::Bbox([85000.0, 447000.0, 85100.0, 447010.0]),
        None,
    )
    .await
    .unwrap();
    assert_counts_kept(&c, "reprocess by box").await;
    c.execute(
        "DELETE FROM tetto.footprint WHERE id = ANY($1)",
        &[&ids[30..32].to_vec()],
    )
    .await
    .unwrap();
    assert_counts_kept(&c, "2 footprints deleted (their jobs by cascade)").await;
    c.execute(
        "UPDATE tetto.footprint SET geom = ST_Multi(ST_Buffer(geom, 0.5, 'join=mitre')) WHERE id = $1",
        &[&ids[0]],
    )
    .await
    .unwrap();
    assert_counts_kept(&c, "a footprint edited").await;

    // Four workers at once: the counts are appended, so none waits for another's.
    let workers = futures_util::future::join_all((0..4).map(|w| {
        let db = &db;
        async move {
            let c = db.connect().await;
            loop {
                let claims = queue::claim(&c, &format!("w{w}"), 2, LEASE, None)
                    .await
                    .unwrap();
                if claims.is_empty() {
                    break;
                }
                let done: Vec<Finished> = claims.iter().map(|c| finished(c.lease)).collect();
                store::finish(&c, 28992, &done, &[]).await.unwrap();
            }
        }
    }));
    tokio::time::timeout(Duration::from_secs(60), workers)
        .await
        .expect("four workers empty the queue");
    let s = assert_counts_kept(&c, "four concurrent workers").await;
    assert_eq!(s.pending, 2, "only the 2 retries in backoff are left");

    // Rows older than a minute fold into one per state; nothing is lost.
    c.batch_execute("UPDATE tetto.job_count SET at = at - interval '1 hour'")
        .await
        .unwrap();
    c.batch_execute("SELECT tetto.job_count_fold()")
        .await
        .unwrap();
    let s = assert_counts_kept(&c, "folding").await;
    assert_eq!(
        s.done_last_minute, 0,
        "the finishes are over an hour old now"
    );
    let rows: i64 = c
        .query_one("SELECT count(*) FROM tetto.job_count", &[])
        .await
        .unwrap()
        .get(0);
    assert!(
        rows <= 4,
        "{rows} rows after folding: one per state at most"
    );

    c.batch_execute("TRUNCATE tetto.footprint CASCADE")
        .await
        .unwrap();
    let s = assert_counts_kept(&c, "TRUNCATE").await;
    assert_eq!(s.pending + s.running + s.done + s.failed, 0);
}

#[tokio::test]
async fn reprocess_all_in_batches_queues_every_footprint_once_and_fences_running_leases() {
    let db = TestDb::migrated(28992).await;
    let c = db.connect().await;

    // Bad parameters are refused before anything, even with nothing to queue.
    let bad = serde_json::json!({"recon": {"knn": 0}});
    match queue::reprocess_all_in_batches(&c, Some(&bad), 3, |_| {}).await {
        Err(ReprocessError::Refused(why)) => assert!(why.contains("recon.knn"), "{why}"),
        other => panic!("bad parameters on an empty table: {other:?}"),
    }

    let ids = q::seed(&c, 10, "{}", false).await;
    let claims = queue::claim(&c, "w1", 4, LEASE, None).await.unwrap();
    let leases: Vec<Lease> = claims.iter().map(|c| c.lease).collect();
    store::finish(&c, 28992, &[finished(leases[0]), finished(leases[1])], &[])
        .await
        .unwrap();
    queue::fail(
        &c,
        &[Failure {
            lease: leases[2],
            error: "test".into(),
            permanent: true,
            backoff: Duration::ZERO,
        }],
    )
    .await
    .unwrap();
    // leases[3] is still running: its result must be refused after the requeue.
    let before = job_states(&c).await;
    match queue::reprocess_all_in_batches(&c, Some(&bad), 3, |_| {}).await {
        Err(ReprocessError::Refused(_)) => {}
        other => panic!("bad parameters: {other:?}"),
    }
    let unchanged = job_states(&c).await;
    assert_eq!(before, unchanged, "a refusal queues nothing");

    let mut totals = Vec::new();
    let n = queue::reprocess_all_in_batches(&c, None, 3, |t| totals.push(t))
        .await
        .unwrap();
    assert_eq!(n, 10);
    assert_eq!(totals, vec![3, 6, 9, 10], "one commit per batch of 3");
    let s = assert_counts_kept(&c, "reprocess --all").await;
    assert_eq!((s.pending, s.ready), (10, 10));
    let late = store::finish(&c, 28992, &[finished(leases[3])], &[])
        .await
        .unwrap();
    assert_eq!(
        late.lost,
        vec![leases[3].footprint_id],
        "the old lease is fenced off"
    );

    // Again: jobs already pending and claimable are left as they are.
    let stamp = "SELECT max(updated_at)::text FROM tetto.job";
    let first: String = c.query_one(stamp, &[]).await.unwrap().get(0);
    tokio::time::sleep(Duration::from_millis(20)).await;
    assert_eq!(
        queue::reprocess_all_in_batches(&c, None, 4, |_| {})
            .await
            .unwrap(),
        10
    );
    let second: String = c.query_one(stamp, &[]).await.unwrap().get(0);
    assert_eq!(first, second, "nothing rewritten the second time");

    // From SQL: the procedure commits per batch and says how many it queued.
    c.batch_execute(&format!(
        "UPDATE tetto.job SET state = 'done', finished_at = now() WHERE footprint_id <> {}",
        ids[0]
    ))
    .await
    .unwrap();
    let rows = c
        .simple_query("CALL tetto.reprocess_all_batched(NULL, 4)")
        .await
        .unwrap();
    let queued = rows.iter().find_map(|m| match m {
        tokio_postgres::SimpleQueryMessage::Row(r) => r.get("queued").map(str::to_string),
        _ => None,
    });
    assert_eq!(queued.as_deref(), Some("10"));
    assert_eq!(assert_counts_kept(&c, "the procedure").await.pending, 10);
    let err = c
        .simple_query("CALL tetto.reprocess_all_batched(NULL, 0)")
        .await
        .expect_err("batch 0");
    let why = err.as_db_error().map(|d| d.message().to_string());
    assert!(
        why.as_deref().is_some_and(|w| w.contains("batch must be")),
        "{why:?}"
    );
}
