//! Statements only the benches (`tetto bench ...`) run: synthetic footprints, queue
//! resets between runs, progress counts and the chaos bench's verdict.

use tokio_postgres::Client;

use super::DbError;

const BENCH_FOOTPRINT_BOXES: &str = include_str!("../../sql/bench_footprint_boxes.sql");
const BENCH_RESULTS_CLEAR: &str = include_str!("../../sql/bench_results_clear.sql");
const BENCH_JOB_RESET: &str = include_str!("../../sql/bench_job_reset.sql");
const BENCH_JOB_KEEP_DONE: &str = include_str!("../../sql/bench_job_keep_done.sql");
const BENCH_JOB_VACUUM: &str = include_str!("../../sql/bench_job_vacuum.sql");
const BENCH_CHAOS_VERDICT: &str = include_str!("../../sql/bench_chaos_verdict.sql");
const BENCH_SESSIONS_TERMINATE: &str = include_str!("../../sql/bench_sessions_terminate.sql");
const BENCH_DONE_RECON_SECONDS: &str = include_str!("../../sql/bench_done_recon_seconds.sql");
const JOB_COUNT_DONE: &str = include_str!("../../sql/job_count_done.sql");
const BENCH_BUILDING_COUNT: &str = include_str!("../../sql/bench_building_count.sql");
const BENCH_TABLE_SIZES: &str = include_str!("../../sql/bench_table_sizes.sql");
const BENCH_JOB_VACUUM_STATS: &str = include_str!("../../sql/bench_job_vacuum_stats.sql");
const BENCH_REPROCESS_ALL: &str = include_str!("../../sql/bench_reprocess_all.sql");

/// Adds synthetic 10 x 8 m footprints number `from .. from + n` (their jobs are queued
/// by the trigger).
pub async fn footprints_add_boxes(client: &Client, from: usize, n: usize) -> Result<(), DbError> {
    let (a, b) = (from as i64, (from + n) as i64 - 1);
    client
        .execute(BENCH_FOOTPRINT_BOXES, &[&a, &b])
        .await
        .map_err(DbError::query("adding footprints"))?;
    Ok(())
}

/// How the queue is set up before a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct QueueReset {
    /// Jobs made pending, the lowest footprint ids; all others are done.
    pub pending: usize,
    /// Done jobs kept, those of the highest footprint ids (the rest deleted); `None`
    /// keeps all.
    pub keep_done: Option<usize>,
    /// Remove the stored buildings and surfaces too.
    pub clear_results: bool,
}

/// Resets the queue as `reset` says, in one transaction, then vacuums `tetto.job` so
/// the planner sees the new table.
pub async fn queue_reset(client: &mut Client, reset: QueueReset) -> Result<(), DbError> {
    let q = |what: &'static str| DbError::query(format!("resetting the jobs: {what}"));
    let tx = client.transaction().await.map_err(q("begin"))?;
    if reset.clear_results {
        tx.execute(BENCH_RESULTS_CLEAR, &[])
            .await
            .map_err(q("clearing results"))?;
    }
    tx.execute(BENCH_JOB_RESET, &[&(reset.pending as i64)])
        .await
        .map_err(q("pending and done"))?;
    if let Some(keep) = reset.keep_done {
        tx.execute(BENCH_JOB_KEEP_DONE, &[&(keep as i64)])
            .await
            .map_err(q("deleting done jobs"))?;
    }
    tx.commit().await.map_err(q("commit"))?;
    client
        .batch_execute(BENCH_JOB_VACUUM)
        .await
        .map_err(DbError::query("vacuuming tetto.job"))
}

/// Jobs done.
pub async fn jobs_done(client: &Client) -> Result<i64, DbError> {
    Ok(client
        .query_one(JOB_COUNT_DONE, &[])
        .await
        .map_err(DbError::query("counting done jobs"))?
        .get(0))
}

/// Jobs done and the reconstruction time summed over the stored buildings, s.
pub async fn done_and_recon_seconds(client: &Client) -> Result<(i64, f64), DbError> {
    let r = client
        .query_one(BENCH_DONE_RECON_SECONDS, &[])
        .await
        .map_err(DbError::query("reading the results"))?;
    Ok((r.get(0), r.get(1)))
}

/// What a chaos run left behind (`bench_chaos_verdict.sql`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChaosCounts {
    pub footprints: i64,
    /// Footprints without a building or whose job is not done.
    pub lost: i64,
    /// Finishes beyond the first.
    pub duplicated: i64,
    /// Surfaces that do not match their building.
    pub bad_surfaces: i64,
    pub failed: i64,
}

/// Counts what a chaos run lost, duplicated or left inconsistent.
pub async fn chaos_counts(client: &Client) -> Result<ChaosCounts, DbError> {
    let r = client
        .query_one(BENCH_CHAOS_VERDICT, &[])
        .await
        .map_err(DbError::query("reading the verdict"))?;
    Ok(ChaosCounts {
        footprints: r.get(0),
        lost: r.get(1),
        duplicated: r.get(2),
        bad_surfaces: r.get(3),
        failed: r.get(4),
    })
}

/// Terminates every session of the current database but this one; returns how many.
pub async fn sessions_terminate(client: &Client) -> Result<i64, DbError> {
    Ok(client
        .query_one(BENCH_SESSIONS_TERMINATE, &[])
        .await
        .map_err(DbError::query("terminating the other sessions"))?
        .get(0))
}

/// Buildings stored (since a [`queue_reset`] that cleared the results).
pub async fn buildings_stored(client: &Client) -> Result<i64, DbError> {
    let r = client
        .query_one(BENCH_BUILDING_COUNT, &[])
        .await
        .map_err(DbError::query("counting stored buildings"))?;
    Ok(r.get(0))
}

/// Every footprint queued again by `tetto.reprocess_all()`, one transaction; returns
/// the jobs queued.
pub async fn reprocess_all_one_transaction(client: &Client) -> Result<i64, DbError> {
    let r = client
        .query_one(BENCH_REPROCESS_ALL, &[])
        .await
        .map_err(DbError::query("tetto.reprocess_all()"))?;
    Ok(i64::from(r.get::<_, i32>(0)))
}

/// One table or index of the tetto schema and its size on disk.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RelationSize {
    pub name: String,
    /// `table` or `index`.
    pub kind: String,
    pub bytes: i64,
}

/// The tables and indexes of the tetto schema, largest first.
pub async fn table_sizes(client: &Client) -> Result<Vec<RelationSize>, DbError> {
    let rows = client
        .query(BENCH_TABLE_SIZES, &[])
        .await
        .map_err(DbError::query("measuring table sizes"))?;
    Ok(rows
        .iter()
        .map(|r| RelationSize {
            name: r.get(0),
            kind: r.get(1),
            bytes: r.get(2),
        })
        .collect())
}

/// What (auto)vacuum has seen of `tetto.job`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct JobVacuumStats {
    pub live: i64,
    pub dead: i64,
    pub autovacuums: i64,
    pub autoanalyzes: i64,
}

/// The statistics collector's view of `tetto.job`.
pub async fn job_vacuum_stats(client: &Client) -> Result<JobVacuumStats, DbError> {
    let r = client
        .query_one(BENCH_JOB_VACUUM_STATS, &[])
        .await
        .map_err(DbError::query("reading tetto.job's vacuum statistics"))?;
    Ok(JobVacuumStats {
        live: r.get(0),
        dead: r.get(1),
        autovacuums: r.get(2),
        autoanalyzes: r.get(3),
    })
}
