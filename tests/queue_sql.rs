//! The queue statements against a real PostGIS: claim order and disjointness, fenced
//! completion, failures with retry and backoff, heartbeats, rescue, release.

mod common;
#[path = "common/queue.rs"]
mod q;

use std::time::Duration;

use common::TestDb;
use tetto::db::queue::{self, FailOutcome, Failure, Lease};
use tetto::db::store::{self, BuildingAttrs, BuildingModel, Finished, Lod};

const LEASE: Duration = Duration::from_secs(30);

fn model(z: f64) -> BuildingModel {
    BuildingModel::new(
        Lod::Lod12,
        q::box_solid(85000.0, 447000.0, 0.0, 85010.0, 447008.0, z),
        BuildingAttrs {
            h_70p: Some(z),
            valid: true,
            ..BuildingAttrs::default()
        },
    )
}

fn finished(lease: Lease, z: f64) -> Finished {
    Finished {
        lease,
        model: model(z),
        params_hash: "test".into(),
        elapsed_ms: 1.0,
    }
}

#[tokio::test]
async fn concurrent_claims_take_disjoint_batches_in_claim_order() {
    let db = TestDb::migrated(28992).await;
    let c = db.connect().await;
    let ids = q::seed(&c, 30, "{}", false).await;
    c.execute(
        "UPDATE tetto.job SET priority = 5 WHERE footprint_id = $1",
        &[&ids[29]],
    )
    .await
    .unwrap();
    let (c1, c2) = (db.connect().await, db.connect().await);
    let (a, b) = tokio::join!(
        queue::claim(&c1, "w1", 10, LEASE, None),
        queue::claim(&c2, "w2", 10, LEASE, None)
    );
    let (a, b) = (a.unwrap(), b.unwrap());
    assert_eq!((a.len(), b.len()), (10, 10));
    let mut all: Vec<i64> = a.iter().chain(&b).map(|c| c.lease.footprint_id).collect();
    all.sort_unstable();
    all.dedup();
    assert_eq!(all.len(), 20, "no job claimed twice");
    // The high-priority job goes first, then the oldest by id.
    let mut expected = vec![ids[29]];
    expected.extend(&ids[..19]);
    expected.sort_unstable();
    assert_eq!(all, expected);
    let r = c
        .query_one(
            "SELECT count(*) FILTER (WHERE state = 'running' AND attempts = 1 AND lease_owner IN ('w1','w2')
                                     AND lease_until > now() + interval '25 s'),
                    count(DISTINCT lease_token)
             FROM tetto.job WHERE state = 'running'",
            &[],
        )
        .await
        .unwrap();
    assert_eq!((r.get::<_, i64>(0), r.get::<_, i64>(1)), (20, 20));
}

#[tokio::test]
async fn a_finish_with_a_stale_token_writes_nothing_and_a_rebuild_replaces_rows() {
    let db = TestDb::migrated(28992).await;
    let c = db.connect().await;
    q::seed(&c, 1, "{}", false).await;
    let first = queue::claim(&c, "w1", 5, LEASE, None).await.unwrap();
    let lease = first[0].lease;
    // Requeued meanwhile (a user edited the footprint) and claimed by another worker.
    c.execute(
        "SELECT tetto.reprocess(ARRAY[$1::bigint])",
        &[&lease.footprint_id],
    )
    .await
    .unwrap();
    let second = queue::claim(&c, "w2", 5, LEASE, None).await.unwrap();
    assert!(second[0].lease.token > lease.token);

    let stale = store::finish(&c, 28992, &[finished(lease, 9.0)], &[])
        .await
        .unwrap();
    assert_eq!(
        (stale.stored.len(), stale.lost.clone()),
        (0, vec![lease.footprint_id])
    );
    let n: i64 = c
        .query_one("SELECT count(*) FROM tetto.building", &[])
        .await
        .unwrap()
        .get(0);
    assert_eq!(n, 0, "a stale finish wrote a building");

    let ok = store::finish(&c, 28992, &[finished(second[0].lease, 12.0)], &[])
        .await
        .unwrap();
    assert_eq!(ok.stored, vec![lease.footprint_id]);
    // Rebuild with another height: still one building row, six surfaces, new values.
    c.execute(
        "SELECT tetto.reprocess(ARRAY[$1::bigint])",
        &[&lease.footprint_id],
    )
    .await
    .unwrap();
    let third = queue::claim(&c, "w3", 5, LEASE, None).await.unwrap();
    store::finish(&c, 28992, &[finished(third[0].lease, 15.0)], &[])
        .await
        .unwrap();
    let r = c
        .query_one(
            "SELECT (SELECT count(*) FROM tetto.building), (SELECT count(*) FROM tetto.surface),
                    b.h_70p, ST_ZMax(b.geom), b.lease_token, b.lod, ST_NumGeometries(b.geom),
                    j.state::text, j.finishes, j.lease_token IS NULL, b.ref
             FROM tetto.building b JOIN tetto.job j USING (footprint_id)",
            &[],
        )
        .await
        .unwrap();
    assert_eq!(r.get::<_, i64>(0), 1);
    assert_eq!(r.get::<_, i64>(1), 6);
    assert_eq!(r.get::<_, f64>(2), 15.0);
    assert_eq!(r.get::<_, f64>(3), 15.0);
    assert_eq!(r.get::<_, i64>(4), third[0].lease.token);
    assert_eq!(r.get::<_, &str>(5), "1.2");
    assert_eq!(r.get::<_, i32>(6), 6);
    assert_eq!(r.get::<_, &str>(7), "done");
    assert_eq!(r.get::<_, i32>(8), 2);
    assert!(r.get::<_, bool>(9));
    assert_eq!(r.get::<_, &str>(10), "B0");
    let roof: (f64, f64) = {
        let r = c
            .query_one(
                "SELECT area, slope FROM tetto.surface WHERE kind = 'RoofSurface'",
                &[],
            )
            .await
            .unwrap();
        (r.get(0), r.get(1))
    };
    assert_eq!(roof, (80.0, 0.0));
}

#[tokio::test]
async fn a_retryable_failure_backs_off_then_fails_on_the_last_attempt() {
    let db = TestDb::migrated(28992).await;
    let c = db.connect().await;
    let ids = q::seed(&c, 1, "{}", false).await;
    let fail = |lease: Lease, permanent: bool| Failure {
        lease,
        error: "database timeout".into(),
        permanent,
        backoff: Duration::from_millis(300),
    };
    let a = queue::claim(&c, "w", 1, LEASE, Some(2)).await.unwrap();
    assert_eq!(a[0].max_attempts, 2);
    assert_eq!(
        queue::fail(&c, &[fail(a[0].lease, false)]).await.unwrap(),
        vec![FailOutcome::Retried]
    );
    // Not claimable during the backoff, claimable after it.
    assert!(queue::claim(&c, "w", 1, LEASE, None)
        .await
        .unwrap()
        .is_empty());
    tokio::time::sleep(Duration::from_millis(350)).await;
    let b = queue::claim(&c, "w", 1, LEASE, None).await.unwrap();
    assert_eq!(b[0].attempt, 2);
    // The old lease cannot record anything any more.
    assert_eq!(
        queue::fail(&c, &[fail(a[0].lease, false)]).await.unwrap(),
        vec![FailOutcome::LeaseLost]
    );
    assert_eq!(
        queue::fail(&c, &[fail(b[0].lease, false)]).await.unwrap(),
        vec![FailOutcome::Failed]
    );
    let r = c
        .query_one(
            "SELECT state::text, last_error, attempts FROM tetto.job WHERE footprint_id = $1",
            &[&ids[0]],
        )
        .await
        .unwrap();
    assert_eq!(
        (r.get::<_, &str>(0), r.get::<_, &str>(1), r.get::<_, i32>(2)),
        ("failed", "database timeout", 2)
    );
}

#[tokio::test]
async fn a_permanent_failure_ends_failed_at_once() {
    let db = TestDb::migrated(28992).await;
    let c = db.connect().await;
    q::seed(&c, 1, "{}", false).await;
    let a = queue::claim(&c, "w", 1, LEASE, None).await.unwrap();
    let f = Failure {
        lease: a[0].lease,
        error: "footprint 1: no points".into(),
        permanent: true,
        backoff: Duration::from_secs(10),
    };
    assert_eq!(
        queue::fail(&c, &[f]).await.unwrap(),
        vec![FailOutcome::Failed]
    );
    let s = queue::status(&c, 5).await.unwrap();
    assert_eq!((s.failed, s.pending, s.running), (1, 0, 0));
    assert_eq!(
        s.top_errors,
        vec![("no points".to_string(), 1)],
        "the footprint id is taken out"
    );
}

#[tokio::test]
async fn heartbeats_keep_leases_and_expired_ones_are_rescued_or_failed() {
    let db = TestDb::migrated(28992).await;
    let c = db.connect().await;
    q::seed(&c, 3, "{}", false).await;
    let short = Duration::from_millis(300);
    let claims = queue::claim(&c, "w", 3, short, None).await.unwrap();
    let leases: Vec<Lease> = claims.iter().map(|c| c.lease).collect();
    // Job 3 has no attempts left: its expiry fails it.
    c.execute(
        "UPDATE tetto.job SET max_attempts = 1 WHERE footprint_id = $1",
        &[&leases[2].footprint_id],
    )
    .await
    .unwrap();
    // Keep only the first lease alive.
    for _ in 0..4 {
        tokio::time::sleep(Duration::from_millis(150)).await;
        let held = queue::heartbeat(&c, &leases[..1], short).await.unwrap();
        assert_eq!(held, vec![leases[0].footprint_id]);
    }
    let r = queue::rescue_stuck(&c, 100).await.unwrap();
    assert_eq!(r.requeued, vec![leases[1].footprint_id]);
    assert_eq!(r.failed, vec![leases[2].footprint_id]);
    let err: String = c
        .query_one(
            "SELECT last_error FROM tetto.job WHERE footprint_id = $1",
            &[&leases[2].footprint_id],
        )
        .await
        .unwrap()
        .get(0);
    assert_eq!(err, "lease expired 1 times");
    // The rescued lease is gone: its heartbeat no longer extends anything.
    assert!(queue::heartbeat(&c, &leases[1..2], short)
        .await
        .unwrap()
        .is_empty());
    let again = queue::claim(&c, "w2", 5, LEASE, None).await.unwrap();
    assert_eq!(again.len(), 1);
    assert_eq!(
        (again[0].lease.footprint_id, again[0].attempt),
        (leases[1].footprint_id, 2)
    );
}

#[tokio::test]
async fn released_jobs_are_pending_again_without_an_attempt_counted() {
    let db = TestDb::migrated(28992).await;
    let c = db.connect().await;
    q::seed(&c, 2, "{}", false).await;
    let claims = queue::claim(&c, "w", 2, LEASE, None).await.unwrap();
    let leases: Vec<Lease> = claims.iter().map(|c| c.lease).collect();
    let stale = Lease {
        token: leases[1].token + 1000,
        ..leases[1]
    };
    let released = queue::release(&c, &[leases[0], stale]).await.unwrap();
    assert_eq!(released, vec![leases[0].footprint_id]);
    let r = c
        .query_one(
            "SELECT state::text, attempts FROM tetto.job WHERE footprint_id = $1",
            &[&leases[0].footprint_id],
        )
        .await
        .unwrap();
    assert_eq!((r.get::<_, &str>(0), r.get::<_, i32>(1)), ("pending", 0));
    assert!(queue::remaining(&c).await.unwrap());
}

#[tokio::test]
async fn a_group_with_a_stale_and_a_current_result_keeps_the_current_and_old_faces_go() {
    let db = TestDb::migrated(28992).await;
    let c = db.connect().await;
    q::seed(&c, 1, "{}", false).await;
    let a = queue::claim(&c, "w", 1, LEASE, None).await.unwrap()[0].lease;
    store::finish(&c, 28992, &[finished(a, 9.0)], &[])
        .await
        .unwrap();
    c.execute(
        "SELECT tetto.reprocess(ARRAY[$1::bigint])",
        &[&a.footprint_id],
    )
    .await
    .unwrap();
    let b = queue::claim(&c, "w", 1, LEASE, None).await.unwrap()[0].lease;
    // The new model has three faces fewer (a different solid): the old extra faces go.
    let mut small = finished(b, 20.0);
    small.model = BuildingModel::new(
        Lod::Lod12,
        tetto::geom::Solid {
            faces: small.model.solid.faces[..3].to_vec(),
        },
        BuildingAttrs {
            valid: true,
            ..BuildingAttrs::default()
        },
    );
    let stale = finished(
        Lease {
            token: a.token,
            ..b
        },
        30.0,
    );
    let r = store::finish(&c, 28992, &[stale, small], &[])
        .await
        .unwrap();
    assert_eq!(r.stored, vec![b.footprint_id]);
    assert_eq!(r.lost, vec![b.footprint_id]);
    let row = c
        .query_one(
            "SELECT (SELECT count(*) FROM tetto.surface), (SELECT max(face) FROM tetto.surface),
                    (SELECT lease_token FROM tetto.building), (SELECT finishes FROM tetto.job)",
            &[],
        )
        .await
        .unwrap();
    assert_eq!(row.get::<_, i64>(0), 3);
    assert_eq!(row.get::<_, i32>(1), 2);
    assert_eq!(row.get::<_, i64>(2), b.token);
    assert_eq!(row.get::<_, i32>(3), 2);
}

#[tokio::test]
async fn reprocess_refuses_unknown_ids_and_reports_a_database_error_as_one() {
    let db = TestDb::migrated(28992).await;
    let c = db.connect().await;
    let ids = q::seed(&c, 2, "{}", false).await;
    let unknown = ids[1] + 1000;
    match queue::reprocess(&c, &queue::Selection::Ids(vec![ids[0], unknown]), None).await {
        Err(queue::ReprocessError::Refused(why)) => {
            assert!(why.contains(&unknown.to_string()), "{why}")
        }
        other => panic!("unknown id {unknown}: {other:?}"),
    }
    assert_eq!(
        queue::reprocess(&c, &queue::Selection::Ids(vec![ids[0]]), None)
            .await
            .unwrap(),
        1
    );
    // A read-only session (a standby, a read-only role) fails in the database: that
    // is no refusal of the request, and the CLI must not word it as one.
    c.batch_execute("SET default_transaction_read_only = on")
        .await
        .unwrap();
    match queue::reprocess(&c, &queue::Selection::All, None).await {
        Err(queue::ReprocessError::Db(_)) => {}
        other => panic!("read-only session: {other:?}"),
    }
}

#[tokio::test]
async fn storing_notifies_the_qgis_channel() {
    use futures_util::StreamExt;
    let db = TestDb::migrated(28992).await;
    // The notifications arrive through the connection's messages, which the usual
    // spawned `connection.await` drops; this one is polled here.
    let (listener, mut connection) = db
        .target
        .config()
        .connect(tokio_postgres::NoTls)
        .await
        .unwrap();
    let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel();
    tokio::spawn(async move {
        let mut messages = futures_util::stream::poll_fn(move |cx| connection.poll_message(cx));
        while let Some(Ok(m)) = messages.next().await {
            if let tokio_postgres::AsyncMessage::Notification(n) = m {
                let _ = tx.send(n.channel().to_string());
            }
        }
    });
    listener.batch_execute("LISTEN qgis").await.unwrap();
    let c = db.connect().await;
    queue::notify_stored(&c).await.unwrap();
    let channel = tokio::time::timeout(Duration::from_secs(10), rx.recv())
        .await
        .expect("a notification within 10 s");
    assert_eq!(channel.as_deref(), Some("qgis"));
}

/// Worker logs and `last_error` print a database error's Display alone, so it must
/// carry the server's reason, not only the driver's "db error".
#[tokio::test]
async fn a_database_error_names_the_server_reason() {
    let db = TestDb::migrated(28992).await;
    let c = db.connect().await;
    let e = c
        .query("SELECT 1 / 0", &[])
        .await
        .map_err(tetto::db::DbError::query("storing 3 buildings"))
        .unwrap_err();
    let text = e.to_string();
    assert!(
        text.starts_with("storing 3 buildings: ") && text.contains("division by zero"),
        "{text}"
    );
    assert!(!e.is_transient(), "a query error is not retried");
}
