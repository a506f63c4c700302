//! Chaos, bounded for CI: `tetto bench chaos` works a generated town with three worker
//! processes on a private cluster while it SIGKILLs workers at random moments (starting
//! a new one each time) and restarts PostgreSQL once. The bench prints its own verdict;
//! this test checks the database it leaves behind independently: every building stored
//! exactly once, every job done, every surface row belonging to its building's best
//! LoD, and the server really restarted during the run.

mod common;

use std::time::{Duration, Instant};

use common::{output_text, tetto_cmd};
use tetto::db::cluster::PrivateCluster;
use tetto::db::DbTarget;

const BUILDINGS: i64 = 300;
const KILLS: usize = 8;

#[tokio::test(flavor = "multi_thread")]
async fn killed_workers_and_a_server_restart_lose_nothing_and_store_nothing_twice() {
    let dir = tempfile::tempdir().expect("tempdir");
    let started = Instant::now();
    let out = tetto_cmd()
        .args(["bench", "chaos", "--buildings", &BUILDINGS.to_string()])
        .args([
            "--workers",
            "3",
            "--kills",
            &KILLS.to_string(),
            "--seed",
            "7",
        ])
        .args(["--time-limit-secs", "300", "--keep", "--dir"])
        .arg(dir.path())
        .output()
        .expect("running tetto bench chaos");
    let text = output_text(&out);
    // Stop the kept cluster whatever happens next (start reuses the running one).
    let cluster = PrivateCluster::start(&dir.path().join("pg")).expect("the bench's cluster");
    struct Stop(PrivateCluster);
    impl Drop for Stop {
        fn drop(&mut self) {
            let _ = self.0.stop();
        }
    }
    let cluster = Stop(cluster);
    assert!(out.status.success(), "{text}");
    assert!(
        started.elapsed() < Duration::from_secs(400),
        "the chaos run took {:?}",
        started.elapsed()
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains(&format!("{KILLS} SIGKILLs, 1 PostgreSQL restart(s)")),
        "{text}"
    );
    assert!(
        stdout.contains("lost 0  duplicated 0  bad surfaces 0"),
        "{text}"
    );

    let target = DbTarget::parse(&cluster.0.url("tetto_bench")).expect("url");
    let c = target.connect().await.expect("connecting after the run");
    let row = c
        .query_one(
            "SELECT
               (SELECT count(*) FROM tetto.footprint),
               (SELECT count(*) FROM tetto.building),
               (SELECT count(*) FROM tetto.job WHERE state = 'done' AND finishes = 1),
               (SELECT count(*) FROM tetto.building b
                  WHERE (SELECT count(*) FROM tetto.surface s WHERE s.footprint_id = b.footprint_id)
                        <> ST_NumGeometries(b.geom)),
               (SELECT count(*) FROM tetto.surface s JOIN tetto.building b USING (footprint_id)
                  WHERE s.lod <> b.lod),
               (SELECT count(*) FROM tetto.job WHERE rescues > 0),
               pg_postmaster_start_time() > (SELECT min(updated_at) FROM tetto.building)",
            &[],
        )
        .await
        .expect("checking the results");
    let (footprints, buildings, done_once): (i64, i64, i64) = (row.get(0), row.get(1), row.get(2));
    let (surface_mismatch, wrong_lod, rescued): (i64, i64, i64) =
        (row.get(3), row.get(4), row.get(5));
    let restarted_mid_run: bool = row.get(6);
    assert_eq!(footprints, BUILDINGS, "{text}");
    assert_eq!(buildings, BUILDINGS, "every footprint stored: {text}");
    assert_eq!(
        done_once, BUILDINGS,
        "every job done with exactly one finish: {text}"
    );
    assert_eq!(
        surface_mismatch, 0,
        "surfaces orphaned, missing or duplicated"
    );
    assert_eq!(wrong_lod, 0, "surfaces of another LoD than the building's");
    assert!(
        rescued > 0,
        "no job was rescued from a killed worker: the kills did not bite"
    );
    assert!(
        restarted_mid_run,
        "the server did not restart after the first building"
    );
}
