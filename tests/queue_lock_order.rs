//! Job rows are locked in footprint_id order by every statement that waits for them
//! (schema V11), against a real PostGIS. A session stands in for a second writer: it
//! takes one job row, lets the statement under test start and wait for it, then takes
//! a second row. Had the statement taken that second row first, the two would deadlock
//! and PostgreSQL would abort one of them after deadlock_timeout.

mod common;
#[path = "common/queue.rs"]
mod q;

use std::time::Duration;

use common::TestDb;
use tetto::db::queue::{self, Lease};
use tetto::db::store::{self, BuildingAttrs, BuildingModel, Finished, Lod};
use tokio_postgres::Client;

const LEASE: Duration = Duration::from_secs(30);
/// Far longer than any of these statements takes once its lock is free.
const PATIENCE: Duration = Duration::from_secs(10);

fn finished(lease: Lease) -> Finished {
    Finished {
        lease,
        model: BuildingModel::new(
            Lod::Lod12,
            q::box_solid(85000.0, 447000.0, 0.0, 85010.0, 447008.0, 9.0),
            BuildingAttrs {
                h_70p: Some(9.0),
                valid: true,
                ..BuildingAttrs::default()
            },
        ),
        params_hash: "test".into(),
        elapsed_ms: 1.0,
    }
}

/// Claims `n` jobs; then rewrites the first one's row so that it lies after the others
/// in the table, where a sequential scan (the plan for a table this small) meets it last.
async fn claimed_first_last(c: &Client, n: usize) -> Vec<Lease> {
    q::seed(c, n, "{}", false).await;
    let claims = queue::claim(c, "w", n, LEASE, None).await.unwrap();
    let leases: Vec<Lease> = claims.iter().map(|c| c.lease).collect();
    c.execute(
        "UPDATE tetto.job SET updated_at = now() WHERE footprint_id = $1",
        &[&leases[0].footprint_id],
    )
    .await
    .unwrap();
    leases
}

/// Takes job `id`'s row in the open transaction of `c`.
async fn lock(c: &Client, id: i64) {
    tokio::time::timeout(
        PATIENCE,
        c.execute(
            "UPDATE tetto.job SET updated_at = now() WHERE footprint_id = $1",
            &[&id],
        ),
    )
    .await
    .expect("the second writer was kept waiting")
    .expect("the second writer's update failed (a deadlock?)");
}

/// Waits until some session of this database waits for a row lock.
async fn someone_waits(c: &Client) {
    q::wait_until(PATIENCE, "a session waiting for a row lock", || async {
        c.query_one(
            "SELECT count(*) FROM pg_stat_activity
             WHERE datname = current_database() AND wait_event_type = 'Lock'",
            &[],
        )
        .await
        .unwrap()
        .get::<_, i64>(0)
            == 1
    })
    .await;
}

#[tokio::test]
async fn storing_takes_its_jobs_in_footprint_order() {
    let db = TestDb::migrated(28992).await;
    let c = db.connect().await;
    let leases = claimed_first_last(&c, 2).await;
    let (first, second) = (leases[0], leases[1]);
    let writer = db.connect().await;
    writer.batch_execute("BEGIN").await.unwrap();
    lock(&writer, first.footprint_id).await;
    let storer = db.connect().await;
    // Given in the opposite order: the store must sort them itself.
    let done = vec![finished(second), finished(first)];
    let store = tokio::spawn(async move { store::finish(&storer, 28992, &done, &[]).await });
    someone_waits(&c).await;
    lock(&writer, second.footprint_id).await;
    writer.batch_execute("COMMIT").await.unwrap();
    let report = tokio::time::timeout(PATIENCE, store)
        .await
        .expect("the store never finished")
        .unwrap()
        .expect("the store failed");
    let mut stored = report.stored;
    stored.sort_unstable();
    assert_eq!(stored, vec![first.footprint_id, second.footprint_id]);
}

#[tokio::test]
async fn reprocessing_takes_its_jobs_in_footprint_order() {
    let db = TestDb::migrated(28992).await;
    let c = db.connect().await;
    let leases = claimed_first_last(&c, 3).await;
    let (first, last) = (leases[0].footprint_id, leases[2].footprint_id);
    let writer = db.connect().await;
    writer.batch_execute("BEGIN").await.unwrap();
    lock(&writer, first).await;
    let requeuer = db.connect().await;
    // At scale the planner reads a range of jobs with a bitmap heap scan, in physical
    // order; on three rows it would use the primary key, in id order by luck. Forbid
    // both index paths so that the table order is the one a plan would give.
    requeuer
        .batch_execute("SET enable_indexscan = off; SET enable_bitmapscan = off")
        .await
        .unwrap();
    let requeue = tokio::spawn(async move {
        requeuer
            .query_one("SELECT tetto.queue_range($1, $2)", &[&first, &last])
            .await
            .map(|r| r.get::<_, i64>(0))
    });
    someone_waits(&c).await;
    lock(&writer, last).await;
    writer.batch_execute("COMMIT").await.unwrap();
    let queued = tokio::time::timeout(PATIENCE, requeue)
        .await
        .expect("the requeue never finished")
        .unwrap()
        .expect("the requeue failed");
    assert_eq!(queued, 3);
    assert_eq!(q::counts(&c).await, (3, 0, 0, 0), "every job pending again");
}

#[tokio::test]
async fn a_heartbeat_does_not_wait_for_a_job_being_stored() {
    let db = TestDb::migrated(28992).await;
    let c = db.connect().await;
    let leases = claimed_first_last(&c, 2).await;
    let writer = db.connect().await;
    writer.batch_execute("BEGIN").await.unwrap();
    lock(&writer, leases[0].footprint_id).await;
    let held = tokio::time::timeout(PATIENCE, queue::heartbeat(&c, &leases, LEASE))
        .await
        .expect("the heartbeat waited for the locked job")
        .unwrap();
    assert_eq!(
        held,
        vec![leases[1].footprint_id],
        "the free lease is extended"
    );
    writer.batch_execute("COMMIT").await.unwrap();
    let held = queue::heartbeat(&c, &leases, LEASE).await.unwrap();
    assert_eq!(
        held,
        vec![leases[0].footprint_id, leases[1].footprint_id],
        "once free, both are extended"
    );
}

#[tokio::test]
async fn a_reprocess_batch_that_loses_a_deadlock_runs_again() {
    let db = TestDb::migrated(28992).await;
    let c = db.connect().await;
    let leases = claimed_first_last(&c, 3).await;
    let (first, last) = (leases[0].footprint_id, leases[2].footprint_id);
    // A writer that takes its rows against the order: the last job, then the first.
    let writer = db.connect().await;
    writer.batch_execute("BEGIN").await.unwrap();
    lock(&writer, last).await;
    let requeuer = db.connect().await;
    let requeue =
        tokio::spawn(
            async move { queue::reprocess_all_in_batches(&requeuer, None, 10, |_| {}).await },
        );
    someone_waits(&c).await;
    // The cycle closes here. The requeue has waited longer, so its deadlock check runs
    // first and it is the one aborted; this update then gets its row.
    lock(&writer, first).await;
    writer.batch_execute("COMMIT").await.unwrap();
    let queued = tokio::time::timeout(PATIENCE, requeue)
        .await
        .expect("the requeue never finished")
        .unwrap()
        .expect("the batch was not run again");
    assert_eq!(queued, 3);
    assert_eq!(q::counts(&c).await, (3, 0, 0, 0), "every job pending again");
}
