//! The job queue: claim, heartbeat, fail, release, rescue and status, one SQL statement
//! each (`sql/job_*.sql`).
//!
//! Statements go out with `query_typed` (parameter types given, unnamed statement):
//! one round trip each instead of prepare + execute, and no named prepared statements,
//! so they also work through a transaction-pooling PgBouncer.
//!
//! Every statement that changes a running job presents the lease token it was claimed
//! with and touches the row only while that token is current, so a worker whose lease
//! was rescued or requeued can never overwrite newer work (fencing). Completion lives in
//! [`super::store::finish`], where it shares a transaction with the model write.
//!
//! Callers: `worker` (the claim loop, the heartbeat/rescue tick, the listener, shutdown)
//! and the `status` and `reprocess` commands.

use std::time::Duration;

use tokio_postgres::error::SqlState;
use tokio_postgres::types::{ToSql, Type};
use tokio_postgres::Client;

use super::DbError;

const JOB_CLAIM: &str = include_str!("../../sql/job_claim.sql");
const JOB_HEARTBEAT: &str = include_str!("../../sql/job_heartbeat.sql");
pub(crate) const JOB_FAIL: &str = include_str!("../../sql/job_fail.sql");
const JOB_RELEASE: &str = include_str!("../../sql/job_release.sql");
const JOB_RESCUE_STUCK: &str = include_str!("../../sql/job_rescue_stuck.sql");
const JOB_REMAINING: &str = include_str!("../../sql/job_remaining.sql");
const JOB_STATUS: &str = include_str!("../../sql/job_status.sql");
const JOB_STATUS_ERRORS: &str = include_str!("../../sql/job_status_errors.sql");
const JOB_REPROCESS_IDS: &str = include_str!("../../sql/job_reprocess_ids.sql");
const JOB_REPROCESS_BBOX: &str = include_str!("../../sql/job_reprocess_bbox.sql");
const JOB_REPROCESS_FAILED: &str = include_str!("../../sql/job_reprocess_failed.sql");
const JOB_REPROCESS_RANGE: &str = include_str!("../../sql/job_reprocess_range.sql");
const JOB_LISTEN: &str = include_str!("../../sql/job_listen.sql");
const BUILDING_NOTIFY_STORED: &str = include_str!("../../sql/building_notify_stored.sql");

/// The channel `tetto.queue_footprints` notifies when jobs become pending.
pub const CHANNEL: &str = "tetto_jobs";

/// A job held under a lease: the footprint and the fencing token of this lease.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Lease {
    pub footprint_id: i64,
    pub token: i64,
}

/// A job as claimed.
#[derive(Debug, Clone, PartialEq)]
pub struct Claim {
    pub lease: Lease,
    /// This attempt's number, from 1.
    pub attempt: i32,
    pub max_attempts: i32,
    /// Reconstruction parameters set by `tetto.reprocess(..., params)`, if any.
    pub params: Option<serde_json::Value>,
}

/// A failed attempt to record.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    pub lease: Lease,
    pub error: String,
    /// Retrying cannot help (no points, invalid footprint): fail at once.
    pub permanent: bool,
    /// Wait before the next attempt when the job is retried.
    pub backoff: Duration,
}

/// Where a failed job went.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FailOutcome {
    /// Back to pending, to be retried after the backoff.
    Retried,
    /// Failed for good.
    Failed,
    /// The lease was no longer ours; nothing was written.
    LeaseLost,
}

/// What one rescue tick did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Rescued {
    /// Jobs made pending again.
    pub requeued: Vec<i64>,
    /// Jobs that had used all their attempts and are now failed.
    pub failed: Vec<i64>,
}

/// Job counts and throughput, for `tetto status`.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct QueueStatus {
    pub pending: i64,
    /// Pending jobs claimable now (the others wait out a retry backoff).
    pub ready: i64,
    pub running: i64,
    pub done: i64,
    pub failed: i64,
    /// Jobs completed in the last minute.
    pub done_last_minute: i64,
    /// The commonest reasons of failed jobs (footprint ids taken out), with how many
    /// jobs have each.
    pub top_errors: Vec<(String, i64)>,
}

impl QueueStatus {
    /// Completions per second over the last minute.
    pub fn rate_per_s(&self) -> f64 {
        self.done_last_minute as f64 / 60.0
    }

    /// Time to finish the pending and running jobs at the current rate; `None` when
    /// nothing completed in the last minute.
    pub fn eta(&self) -> Option<Duration> {
        let rate = self.rate_per_s();
        let left = (self.pending + self.running) as f64;
        (rate > 0.0).then(|| Duration::from_secs_f64(left / rate))
    }
}

/// A worker id unique across hosts and restarts: `host:pid:uuid`.
pub fn worker_id() -> String {
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .map(|h| h.trim().to_string())
        .filter(|h| !h.is_empty())
        .unwrap_or_else(|| "localhost".to_string());
    format!(
        "{host}:{}:{}",
        std::process::id(),
        uuid::Uuid::new_v4().simple()
    )
}

/// Leases up to `limit` claimable jobs to `owner` for `lease`, in claim order
/// (priority, then run_after, then footprint id). Commits before returning: nothing
/// stays open while the buildings are reconstructed.
///
/// `max_attempts`, when given, replaces the limit stored on each claimed job.
pub async fn claim(
    client: &Client,
    owner: &str,
    limit: usize,
    lease: Duration,
    max_attempts: Option<i32>,
) -> Result<Vec<Claim>, DbError> {
    let rows = client
        .query_typed(
            JOB_CLAIM,
            &[
                (&owner, Type::TEXT),
                (&(limit as i64), Type::INT8),
                (&lease.as_secs_f64(), Type::FLOAT8),
                (&max_attempts, Type::INT4),
            ],
        )
        .await
        .map_err(DbError::query("claiming jobs"))?;
    let mut claims: Vec<Claim> = rows
        .iter()
        .map(|r| Claim {
            lease: Lease {
                footprint_id: r.get(0),
                token: r.get(1),
            },
            attempt: r.get(2),
            max_attempts: r.get(3),
            params: r.get(4),
        })
        .collect();
    // UPDATE ... RETURNING gives no order; keep claim order for logs and tests.
    claims.sort_by_key(|c| c.lease.footprint_id);
    Ok(claims)
}

fn split(leases: &[Lease]) -> (Vec<i64>, Vec<i64>) {
    leases.iter().map(|l| (l.footprint_id, l.token)).unzip()
}

/// Extends the leases in hand by `lease` from now; returns the footprint ids whose lease
/// was extended. The others were rescued or requeued meanwhile, or are held by another
/// transaction this moment (being stored or requeued), which the heartbeat does not
/// wait for.
pub async fn heartbeat(
    client: &Client,
    leases: &[Lease],
    lease: Duration,
) -> Result<Vec<i64>, DbError> {
    if leases.is_empty() {
        return Ok(Vec::new());
    }
    let (ids, tokens) = split(leases);
    let rows = client
        .query_typed(
            JOB_HEARTBEAT,
            &[
                (&ids, Type::INT8_ARRAY),
                (&tokens, Type::INT8_ARRAY),
                (&lease.as_secs_f64(), Type::FLOAT8),
            ],
        )
        .await
        .map_err(DbError::query("extending leases"))?;
    let mut held: Vec<i64> = rows.iter().map(|r| r.get(0)).collect();
    held.sort_unstable();
    Ok(held)
}

/// Records failed attempts; returns where each went, in the order given.
pub async fn fail(client: &Client, failures: &[Failure]) -> Result<Vec<FailOutcome>, DbError> {
    if failures.is_empty() {
        return Ok(Vec::new());
    }
    let rows = client
        .query_typed(JOB_FAIL, &fail_params(failures).typed())
        .await
        .map_err(DbError::query("recording failed jobs"))?;
    Ok(fail_outcomes(failures, &rows))
}

/// The arrays `job_fail.sql` takes.
pub(crate) struct FailParams {
    ids: Vec<i64>,
    tokens: Vec<i64>,
    errors: Vec<String>,
    permanent: Vec<bool>,
    backoff: Vec<f64>,
}

impl FailParams {
    pub(crate) fn typed(&self) -> [(&(dyn ToSql + Sync), Type); 5] {
        [
            (&self.ids, Type::INT8_ARRAY),
            (&self.tokens, Type::INT8_ARRAY),
            (&self.errors, Type::TEXT_ARRAY),
            (&self.permanent, Type::BOOL_ARRAY),
            (&self.backoff, Type::FLOAT8_ARRAY),
        ]
    }
}

pub(crate) fn fail_params(failures: &[Failure]) -> FailParams {
    FailParams {
        ids: failures.iter().map(|f| f.lease.footprint_id).collect(),
        tokens: failures.iter().map(|f| f.lease.token).collect(),
        errors: failures.iter().map(|f| f.error.clone()).collect(),
        permanent: failures.iter().map(|f| f.permanent).collect(),
        backoff: failures.iter().map(|f| f.backoff.as_secs_f64()).collect(),
    }
}

pub(crate) fn fail_outcomes(
    failures: &[Failure],
    rows: &[tokio_postgres::Row],
) -> Vec<FailOutcome> {
    let states: std::collections::BTreeMap<i64, String> = rows
        .iter()
        .map(|r| (r.get::<_, i64>(0), r.get::<_, String>(1)))
        .collect();
    failures
        .iter()
        .map(
            |f| match states.get(&f.lease.footprint_id).map(String::as_str) {
                Some("failed") => FailOutcome::Failed,
                Some(_) => FailOutcome::Retried,
                None => FailOutcome::LeaseLost,
            },
        )
        .collect()
}

/// Gives back leases not worked on (shutdown); returns the ids released.
pub async fn release(client: &Client, leases: &[Lease]) -> Result<Vec<i64>, DbError> {
    if leases.is_empty() {
        return Ok(Vec::new());
    }
    let (ids, tokens) = split(leases);
    let rows = client
        .query_typed(
            JOB_RELEASE,
            &[(&ids, Type::INT8_ARRAY), (&tokens, Type::INT8_ARRAY)],
        )
        .await
        .map_err(DbError::query("releasing jobs"))?;
    Ok(rows.iter().map(|r| r.get(0)).collect())
}

/// One rescue tick: running jobs whose lease expired become pending again, or failed
/// ("lease expired N times") when they have used all their attempts. At most `limit`.
pub async fn rescue_stuck(client: &Client, limit: usize) -> Result<Rescued, DbError> {
    let rows = client
        .query_typed(JOB_RESCUE_STUCK, &[(&(limit as i64), Type::INT8)])
        .await
        .map_err(DbError::query("rescuing expired leases"))?;
    let mut out = Rescued::default();
    for r in &rows {
        let id: i64 = r.get(0);
        if r.get::<_, &str>(1) == "failed" {
            out.failed.push(id);
        } else {
            out.requeued.push(id);
        }
    }
    out.requeued.sort_unstable();
    out.failed.sort_unstable();
    Ok(out)
}

/// Whether any job is pending (now or after a backoff) or running.
pub async fn remaining(client: &Client) -> Result<bool, DbError> {
    Ok(client
        .query_typed_one(JOB_REMAINING, &[])
        .await
        .map_err(DbError::query("counting remaining jobs"))?
        .get(0))
}

/// Counts per state, the completion rate and the `top` commonest errors.
pub async fn status(client: &Client, top: usize) -> Result<QueueStatus, DbError> {
    let top = top as i64;
    let p: [(&(dyn ToSql + Sync), Type); 1] = [(&top, Type::INT8)];
    let (counts, errors) = tokio::try_join!(
        client.query_typed_one(JOB_STATUS, &[]),
        client.query_typed(JOB_STATUS_ERRORS, &p),
    )
    .map_err(DbError::query("reading the queue status"))?;
    Ok(QueueStatus {
        pending: counts.get("pending"),
        ready: counts.get("ready"),
        running: counts.get("running"),
        done: counts.get("done"),
        failed: counts.get("failed"),
        done_last_minute: counts.get("done_last_minute"),
        top_errors: errors.iter().map(|r| (r.get(0), r.get(1))).collect(),
    })
}

/// Which footprints `tetto reprocess` queues again.
#[derive(Debug, Clone, PartialEq)]
pub enum Selection {
    Ids(Vec<i64>),
    /// min x, min y, max x, max y in the database's SRID.
    Bbox([f64; 4]),
    Failed,
    /// Every footprint, in batches of [`REPROCESS_BATCH`] that commit one by one.
    All,
}

/// Footprints per transaction when everything is queued again. A batch is the longest
/// a finishing worker waits for its job's row: with 8 busy workers on 2 cores, 20,000
/// took 1.2 s at 10 M jobs (`bench scale`), so half that.
pub const REPROCESS_BATCH: i32 = 10_000;

/// Why `tetto.reprocess*` queued nothing.
#[derive(Debug, thiserror::Error)]
pub enum ReprocessError {
    /// The database refused the request (bad parameters, footprints that do not
    /// exist): its one-line reason.
    #[error("{0}")]
    Refused(String),
    #[error(transparent)]
    Db(#[from] DbError),
}

/// Queues footprints again through `tetto.reprocess*`, optionally with new parameters
/// (overrides, checked by the database against `tetto.job_param_key`); returns how many
/// jobs were made pending. Ids that do not exist refuse the whole request.
/// [`Selection::All`] goes through [`reprocess_all_in_batches`].
pub async fn reprocess(
    client: &Client,
    what: &Selection,
    params: Option<&serde_json::Value>,
) -> Result<i64, ReprocessError> {
    let p = (&params as &(dyn ToSql + Sync), Type::JSONB);
    let row = match what {
        Selection::Ids(ids) => {
            client
                .query_typed_one(JOB_REPROCESS_IDS, &[(ids, Type::INT8_ARRAY), p])
                .await
        }
        Selection::Bbox([x0, y0, x1, y1]) => {
            let f = Type::FLOAT8;
            client
                .query_typed_one(
                    JOB_REPROCESS_BBOX,
                    &[
                        (x0, f.clone()),
                        (y0, f.clone()),
                        (x1, f.clone()),
                        (y1, f),
                        p,
                    ],
                )
                .await
        }
        Selection::Failed => client.query_typed_one(JOB_REPROCESS_FAILED, &[p]).await,
        Selection::All => {
            return reprocess_all_in_batches(client, params, REPROCESS_BATCH, |_| {}).await
        }
    }
    .map_err(reprocess_error)?;
    Ok(i64::from(row.get::<_, i32>(0)))
}

/// How often one batch of [`reprocess_all_in_batches`] is tried before its error is
/// returned.
const BATCH_TRIES: u64 = 5;

/// Queues every footprint again, `batch` footprints (by id) per transaction, calling
/// `progress` with the running total after each; returns the footprints queued. The
/// parameters are checked before the first batch, so a refusal queues nothing. If the
/// connection fails midway the batches before stay queued; running it again finishes
/// the rest (jobs still pending and claimable are left alone).
pub async fn reprocess_all_in_batches(
    client: &Client,
    params: Option<&serde_json::Value>,
    batch: i32,
    mut progress: impl FnMut(i64),
) -> Result<i64, ReprocessError> {
    let batch = batch.max(1);
    let mut from = i64::MIN;
    let mut queued = 0;
    loop {
        let mut tries = 1;
        let row = loop {
            let result = client
                .query_typed_one(
                    JOB_REPROCESS_RANGE,
                    &[
                        (&from, Type::INT8),
                        (&batch, Type::INT4),
                        (&params, Type::JSONB),
                    ],
                )
                .await;
            match result {
                // A batch is one transaction and queueing is idempotent: one that lost a
                // deadlock or a serialization conflict (class 40, transaction rollback) (with an editor's SQL, say) is
                // simply run again; an hour-long sweep should not end on it.
                Err(e)
                    if tries < BATCH_TRIES
                        && e.code().is_some_and(|c| c.code().starts_with("40")) =>
                {
                    tokio::time::sleep(Duration::from_millis(100 * tries)).await;
                    tries += 1;
                }
                other => break other.map_err(reprocess_error)?,
            }
        };
        let Some(last) = row.get::<_, Option<i64>>("last_id") else {
            return Ok(queued);
        };
        queued += row.get::<_, i64>("queued");
        progress(queued);
        match last.checked_add(1) {
            Some(next) => from = next,
            None => return Ok(queued),
        }
    }
}

fn reprocess_error(e: tokio_postgres::Error) -> ReprocessError {
    match e.as_db_error() {
        Some(d) if *d.code() == SqlState::INVALID_PARAMETER_VALUE => {
            ReprocessError::Refused(d.message().to_string())
        }
        _ => DbError::query("queueing footprints again")(e).into(),
    }
}

/// Subscribes this session to [`CHANNEL`]; notifications arrive through the
/// connection's `poll_message`.
pub async fn listen(client: &Client) -> Result<(), DbError> {
    client
        .batch_execute(JOB_LISTEN)
        .await
        .map_err(DbError::query(format!("listening on {CHANNEL}")))
}

/// Tells QGIS layers that refresh on notification that buildings were stored.
pub async fn notify_stored(client: &Client) -> Result<(), DbError> {
    client
        .batch_execute(BUILDING_NOTIFY_STORED)
        .await
        .map_err(DbError::query("notifying qgis"))
}

/// The backoff before retry number `attempt + 1`: `base * 2^(attempt-1)`, capped, then
/// scaled by `0.5 + jitter/2` so that workers failing together (database restart) do not
/// retry together. `jitter` is in `[0, 1)`.
pub fn backoff(attempt: i32, base: Duration, cap: Duration, jitter: f64) -> Duration {
    let exp = attempt.saturating_sub(1).clamp(0, 30) as u32;
    let raw = base.saturating_mul(1u32 << exp).min(cap);
    raw.mul_f64(0.5 + jitter.clamp(0.0, 1.0) / 2.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn backoff_doubles_up_to_the_cap_and_jitter_halves_at_most() {
        let (base, cap) = (Duration::from_secs(1), Duration::from_secs(60));
        assert_eq!(backoff(1, base, cap, 1.0), Duration::from_secs(1));
        assert_eq!(backoff(3, base, cap, 1.0), Duration::from_secs(4));
        assert_eq!(backoff(30, base, cap, 1.0), cap);
        assert_eq!(backoff(3, base, cap, 0.0), Duration::from_secs(2));
        assert_eq!(backoff(0, base, cap, 1.0), Duration::from_secs(1));
    }

    #[test]
    fn worker_ids_are_unique_and_name_the_process() {
        let (a, b) = (worker_id(), worker_id());
        assert_ne!(a, b);
        let pid = std::process::id().to_string();
        assert_eq!(a.split(':').nth(1), Some(pid.as_str()));
        // and the host, so an operator can tell which machine holds a lease (a mutant
        // that dropped every hostname for "localhost" survived cargo mutants)
        let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
            .expect("Linux names its host in /proc/sys/kernel/hostname");
        assert_eq!(a.split(':').next(), Some(host.trim()));
    }

    #[test]
    fn the_listen_statement_names_the_channel() {
        assert!(JOB_LISTEN
            .trim_end()
            .ends_with(&format!("LISTEN {CHANNEL}")));
    }

    #[test]
    fn eta_follows_the_last_minute_rate() {
        let s = QueueStatus {
            pending: 500,
            running: 100,
            done_last_minute: 600,
            ..QueueStatus::default()
        };
        assert_eq!(s.eta(), Some(Duration::from_secs(60)));
        assert_eq!(QueueStatus::default().eta(), None);
    }
}
