//! The worker: claim -> load -> reconstruct -> store, with leases, heartbeats, rescue,
//! retries and graceful shutdown. The only async orchestration in tetto.
//!
//! One process runs these tasks, each on its own database connection so that a slow
//! one never delays another (a heartbeat stuck behind a large input load would lose
//! leases):
//!
//! - the **claim loop** ([`run`]): claims a batch when there is room in hand, loads its
//!   inputs in three queries, and hands each building to a blocking thread under a
//!   semaphore of `threads` permits. Idle, it waits for a NOTIFY, the poll interval or
//!   shutdown.
//! - the **listener** (`listen`): `LISTEN tetto_jobs` on a connection driven with
//!   `Connection::poll_message` (a plain `connection.await` drops notifications).
//!   Skipped with `poll_only` (transaction-pooling PgBouncer).
//! - the **ticker**: every heartbeat interval extends all leases in hand (one
//!   statement) and rescues expired leases of any worker (`job_rescue_stuck`).
//! - the **finisher**: drains finished buildings and writes each group with its jobs'
//!   completion in one token-checked statement ([`crate::db::store::finish`]).
//!
//! A building that fails, panics or overruns its time limit is recorded on its job and
//! the worker goes on. Lost connections are reopened with exponential backoff.
//! Reconstruction runs outside any transaction.

mod conn;
mod listen;
pub mod lod22;
pub mod metrics;
pub mod point_files;
pub mod shutdown;
#[cfg(feature = "test-hooks")]
pub mod testhooks;

use std::collections::BTreeSet;
use std::panic::AssertUnwindSafe;
use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use tokio::sync::{mpsc, Notify, OwnedSemaphorePermit, Semaphore};
use tracing::Instrument;

use crate::db::inputs::{self, BuildingInputs};
use crate::db::queue::{self, Claim, FailOutcome, Failure, Lease};
use crate::db::store::{self, BuildingModel, Finished};
use crate::db::{DbError, DbTarget};
use crate::params::JobParams;

pub use lod22::Lod22;
pub use shutdown::Shutdown;

/// Turns one footprint's inputs into a model. Implementations are pure and may run on
/// many threads at once; a panic is caught and recorded on the job.
pub trait Reconstruct: Send + Sync + 'static {
    fn reconstruct(
        &self,
        input: &BuildingInputs,
        params: &JobParams,
    ) -> Result<BuildingModel, JobError>;
}

/// Why one building could not be reconstructed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum JobError {
    /// The footprint has no stored points: nothing to reconstruct from.
    #[error("footprint {id}: no points")]
    NoPoints { id: i64 },
    /// Retrying cannot help (invalid footprint, unusable points).
    #[error("{0}")]
    Permanent(String),
    /// May succeed later (a resource was unavailable).
    #[error("{0}")]
    Retryable(String),
}

impl JobError {
    /// Whether the job should fail at once instead of being retried.
    pub fn is_permanent(&self) -> bool {
        !matches!(self, JobError::Retryable(_))
    }
}

/// Errors that stop the worker (everything else is retried or recorded on a job).
#[derive(Debug, thiserror::Error)]
pub enum WorkerError {
    #[error(transparent)]
    Db(#[from] DbError),
}

/// How a worker runs. `Default` gives the production values.
#[derive(Debug, Clone)]
pub struct WorkConfig {
    /// Buildings reconstructed at once.
    pub threads: usize,
    /// Jobs per claim.
    pub batch: usize,
    /// Exit when no job is pending or running (instead of waiting for more).
    pub until_empty: bool,
    /// No LISTEN: poll only (for transaction-pooling PgBouncer).
    pub poll_only: bool,
    /// How often an idle worker looks for work without a notification.
    pub poll_interval: Duration,
    /// Lease length; a job whose lease is not extended becomes claimable again.
    pub lease: Duration,
    /// How often leases are extended and expired ones rescued.
    pub heartbeat: Duration,
    /// Replaces each claimed job's attempt limit when set.
    pub max_attempts: Option<i32>,
    /// Per-building time limit.
    pub building_timeout: Duration,
    /// On shutdown, how long to finish the buildings in hand before releasing them.
    pub grace: Duration,
    /// First retry delay; doubles each attempt up to `retry_cap`, with jitter.
    pub retry_base: Duration,
    pub retry_cap: Duration,
    /// DTM tiles within this distance (CRS units) of a footprint are loaded.
    pub dtm_margin: f64,
    /// Where files imported by reference are, when not at their import paths.
    pub points_root: Option<point_files::PointsRoot>,
    /// Where the worker counts what it does (served by `--metrics-addr`).
    pub metrics: Arc<metrics::Metrics>,
}

impl Default for WorkConfig {
    fn default() -> WorkConfig {
        WorkConfig {
            threads: std::thread::available_parallelism().map_or(2, |n| n.get()),
            batch: 16,
            until_empty: false,
            poll_only: false,
            poll_interval: Duration::from_secs(5),
            lease: Duration::from_secs(30),
            heartbeat: Duration::from_secs(10),
            max_attempts: None,
            building_timeout: Duration::from_secs(300),
            grace: Duration::from_secs(20),
            retry_base: Duration::from_secs(2),
            retry_cap: Duration::from_secs(600),
            dtm_margin: 5.0,
            points_root: None,
            metrics: Arc::default(),
        }
    }
}

/// What a worker did before it stopped.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct WorkReport {
    pub claimed: u64,
    pub stored: u64,
    /// Failed attempts recorded (retried or failed for good).
    pub failed: u64,
    /// Results refused because the lease had moved on.
    pub lost: u64,
    /// Jobs given back at shutdown.
    pub released: u64,
}

/// How one building ended, on its way to the finisher.
#[derive(Debug)]
enum Outcome {
    Done(Box<Finished>),
    Failed(Failure),
    /// Not worked on (shutdown): give the job back.
    Release(Lease),
}

impl Outcome {
    fn lease(&self) -> Lease {
        match self {
            Outcome::Done(f) => f.lease,
            Outcome::Failed(f) => f.lease,
            Outcome::Release(l) => *l,
        }
    }
}

/// State shared by the tasks of one worker.
struct Shared {
    cfg: WorkConfig,
    owner: String,
    srid: i32,
    /// Leases in hand. A footprint may appear under two tokens when its job was
    /// rescued and claimed here again while the first attempt still runs. A std Mutex:
    /// held for set operations only, never across an await.
    in_hand: Mutex<BTreeSet<Lease>>,
    /// Signalled when the finisher frees room in hand.
    room: Notify,
    /// Signalled by NOTIFY tetto_jobs and by rescues.
    wake: Notify,
    metrics: Arc<metrics::Metrics>,
    /// One permit per loaded point, [`MAX_LOADED_POINTS`] in all.
    point_budget: Arc<Semaphore>,
    /// Chunks of files imported by reference, decoded by earlier batches.
    chunk_cache: point_files::ChunkCache,
}

impl Shared {
    fn in_hand_len(&self) -> usize {
        self.in_hand.lock().map_or(0, |m| m.len())
    }

    fn leases(&self) -> Vec<Lease> {
        self.in_hand
            .lock()
            .map_or_else(|_| Vec::new(), |m| m.iter().copied().collect())
    }

    fn settle(&self, leases: impl IntoIterator<Item = Lease>) {
        if let Ok(mut m) = self.in_hand.lock() {
            for l in leases {
                m.remove(&l);
            }
        }
        self.room.notify_waiters();
        self.room.notify_one();
    }

    fn report(&self) -> WorkReport {
        WorkReport {
            claimed: self.metrics.claimed.load(Ordering::Relaxed),
            stored: self.metrics.stored.load(Ordering::Relaxed),
            failed: self.metrics.failed.load(Ordering::Relaxed),
            lost: self.metrics.lost.load(Ordering::Relaxed),
            released: self.metrics.released.load(Ordering::Relaxed),
        }
    }
}

/// Runs a worker until `shutdown` fires (or, with `until_empty`, the queue is empty),
/// then finishes or releases what it holds within the grace period.
///
/// # Errors
///
/// Only when the database is reachable but unusable (schema missing, a query the server
/// rejects); an unreachable database is retried with backoff for as long as it takes.
pub async fn run<R: Reconstruct>(
    target: DbTarget,
    cfg: WorkConfig,
    recon: Arc<R>,
    shutdown: Shutdown,
) -> Result<WorkReport, WorkerError> {
    let cfg = WorkConfig {
        threads: cfg.threads.max(1),
        batch: cfg.batch.max(1),
        ..cfg
    };
    let (hard_trigger, hard) = shutdown::channel();
    let reader = conn::Conn::new(target.clone(), "claim");
    let client = match reader.get(&mut shutdown.clone()).await {
        Some(c) => c,
        None => return Ok(WorkReport::default()),
    };
    let srid = crate::db::migrate::stored_srid(&client)
        .await?
        .ok_or(DbError::NotMigrated)?;
    let shared = Arc::new(Shared {
        owner: queue::worker_id(),
        srid,
        in_hand: Mutex::new(BTreeSet::new()),
        room: Notify::new(),
        wake: Notify::new(),
        metrics: cfg.metrics.clone(),
        point_budget: Arc::new(Semaphore::new(MAX_LOADED_POINTS as usize)),
        chunk_cache: point_files::ChunkCache::new(point_files::CHUNK_CACHE_POINTS),
        cfg,
    });
    tracing::info!(
        worker = %shared.owner,
        threads = shared.cfg.threads,
        batch = shared.cfg.batch,
        poll_only = shared.cfg.poll_only,
        "worker started"
    );

    let (tx, rx) = mpsc::unbounded_channel::<Outcome>();
    let finisher = tokio::spawn(finisher(target.clone(), shared.clone(), rx, hard.clone()));
    let ticker = tokio::spawn(ticker(target.clone(), shared.clone(), hard.clone()));
    let listener = (!shared.cfg.poll_only)
        .then(|| tokio::spawn(listen::listen(target.clone(), shared.clone(), hard.clone())));

    let sem = Arc::new(Semaphore::new(shared.cfg.threads));
    let result = claim_loop(&reader, &shared, &recon, &sem, &tx, shutdown.clone()).await;

    // Drain: buildings in hand finish (or are released) within the grace period.
    drop(tx);
    let deadline = Instant::now() + shared.cfg.grace;
    while shared.in_hand_len() > 0 && Instant::now() < deadline {
        let _ = tokio::time::timeout(Duration::from_millis(50), shared.room.notified()).await;
    }
    let left = shared.leases();
    if !left.is_empty() {
        if let Some(c) = reader.get_until(deadline + Duration::from_secs(2)).await {
            match queue::release(&c, &left).await {
                Ok(ids) => {
                    tracing::info!(released = ids.len(), "gave back unfinished jobs");
                    shared
                        .metrics
                        .released
                        .fetch_add(ids.len() as u64, Ordering::Relaxed);
                }
                Err(e) => {
                    tracing::warn!(error = %e, "could not give back jobs; their leases will expire")
                }
            }
        }
    }
    hard_trigger.fire();
    let _ = finisher.await;
    let _ = ticker.await;
    if let Some(l) = listener {
        let _ = l.await;
    }
    let report = shared.report();
    tracing::info!(?report, "worker stopped");
    result.map(|_| report)
}

async fn claim_loop<R: Reconstruct>(
    reader: &conn::Conn,
    shared: &Arc<Shared>,
    recon: &Arc<R>,
    sem: &Arc<Semaphore>,
    tx: &mpsc::UnboundedSender<Outcome>,
    mut shutdown: Shutdown,
) -> Result<(), WorkerError> {
    let cfg = &shared.cfg;
    // Room for a batch in reconstruction, the next one loading and the results of the
    // one before waiting for the finisher: with only two, a batch's last buildings
    // waiting to be stored kept the next claim back and the threads idle.
    let capacity = cfg.batch.max(cfg.threads) * 3;
    let mut retry = conn::Backoff::new();
    loop {
        if shutdown.is_fired() {
            return Ok(());
        }
        if shared.in_hand_len() + cfg.batch > capacity {
            tokio::select! {
                _ = shared.room.notified() => {}
                _ = shutdown.wait() => return Ok(()),
            }
            continue;
        }
        let Some(client) = reader.get(&mut shutdown).await else {
            return Ok(());
        };
        let asked = Instant::now();
        let claims = match queue::claim(
            &client,
            &shared.owner,
            cfg.batch,
            cfg.lease,
            cfg.max_attempts,
        )
        .await
        {
            Ok(c) => {
                retry.reset();
                if !c.is_empty() {
                    shared
                        .metrics
                        .claim_seconds
                        .observe(asked.elapsed().as_secs_f64());
                }
                c
            }
            Err(e) if e.is_transient() => {
                let wait = retry.next();
                tracing::warn!(error = %e, retry_in_ms = wait.as_millis() as u64, "claim failed");
                tokio::select! {
                    _ = tokio::time::sleep(wait) => {}
                    _ = shutdown.wait() => return Ok(()),
                }
                continue;
            }
            Err(e) => return Err(e.into()),
        };
        if claims.is_empty() {
            if cfg.until_empty && shared.in_hand_len() == 0 {
                match queue::remaining(&client).await {
                    Ok(false) => return Ok(()),
                    Ok(true) => {}
                    Err(e) if e.is_transient() => {}
                    Err(e) => return Err(e.into()),
                }
            }
            // An until-empty worker whose own work is done waits for the others' last
            // jobs: nothing tells it when they finish, so it looks again soon (at the
            // poll interval it would idle up to 5 s after the queue has emptied).
            let wait = if cfg.until_empty {
                cfg.poll_interval.min(UNTIL_EMPTY_RECHECK)
            } else {
                cfg.poll_interval
            };
            tokio::select! {
                _ = shared.wake.notified() => {}
                _ = tokio::time::sleep(wait) => {}
                // An until-empty worker rechecks when its own work is done.
                _ = shared.room.notified(), if cfg.until_empty => {}
                _ = shutdown.wait() => return Ok(()),
            }
            continue;
        }
        shared
            .metrics
            .claimed
            .fetch_add(claims.len() as u64, Ordering::Relaxed);
        if let Ok(mut m) = shared.in_hand.lock() {
            for c in &claims {
                m.insert(c.lease);
            }
        }
        tracing::debug!(n = claims.len(), "claimed");
        tokio::spawn(run_batch(
            claims,
            client,
            shared.clone(),
            recon.clone(),
            sem.clone(),
            tx.clone(),
            shutdown.clone(),
        ));
    }
}

/// How often an until-empty worker with nothing to do checks whether the jobs still
/// running elsewhere have finished.
const UNTIL_EMPTY_RECHECK: Duration = Duration::from_millis(200);

/// Points a worker holds loaded at once, over all buildings in hand (about 32 bytes
/// each decoded): the budget that keeps its memory independent of how big the city or
/// its buildings are. A building with more points than this is loaded alone.
pub const MAX_LOADED_POINTS: i64 = 3_000_000;

/// A building with more stored points is refused rather than loaded: beyond this a
/// footprint is a whole block or the cloud needs thinning, and one worker thread would
/// hold about 300 MB for it.
pub const MAX_BUILDING_POINTS: i64 = 8_000_000;

/// Loads a batch's inputs, in parts that fit the worker's point budget, and
/// reconstructs each building on a blocking thread.
async fn run_batch<R: Reconstruct>(
    claims: Vec<Claim>,
    client: Arc<tokio_postgres::Client>,
    shared: Arc<Shared>,
    recon: Arc<R>,
    sem: Arc<Semaphore>,
    tx: mpsc::UnboundedSender<Outcome>,
    mut shutdown: Shutdown,
) {
    let fail_all = |claims: &[Claim], e: &DbError| {
        tracing::warn!(error = %e, n = claims.len(), "loading inputs failed");
        for c in claims {
            let _ = tx.send(Outcome::Failed(failure(
                &shared,
                c,
                &JobError::Retryable(format!("loading inputs: {e}")),
            )));
        }
    };
    let ids: Vec<i64> = claims.iter().map(|c| c.lease.footprint_id).collect();
    let counts = match inputs::point_counts(&client, &ids).await {
        Ok(c) => c,
        Err(e) => return fail_all(&claims, &e),
    };
    let mut parts: Vec<(Vec<Claim>, i64)> = Vec::new();
    for claim in claims {
        let n = counts.get(&claim.lease.footprint_id).copied().unwrap_or(0);
        if n > MAX_BUILDING_POINTS {
            let err = JobError::Permanent(format!(
                "footprint {}: {n} stored points, more than the {MAX_BUILDING_POINTS} a worker loads for one building (split the footprint or thin the cloud)",
                claim.lease.footprint_id
            ));
            tracing::warn!(footprint_id = claim.lease.footprint_id, error = %err, "building refused");
            let _ = tx.send(Outcome::Failed(failure(&shared, &claim, &err)));
            continue;
        }
        // Half the budget per part, so one part can load while another reconstructs.
        match parts.last_mut() {
            Some((part, total)) if *total + n <= MAX_LOADED_POINTS / 2 => {
                part.push(claim);
                *total += n;
            }
            _ => parts.push((vec![claim], n)),
        }
    }
    for (part, total) in parts {
        let permits = total.clamp(1, MAX_LOADED_POINTS) as u32;
        let budget = tokio::select! {
            biased;
            p = shared.point_budget.clone().acquire_many_owned(permits) => p.ok(),
            _ = shutdown.wait() => None,
        };
        let Some(mut budget) = budget else {
            for c in part {
                let _ = tx.send(Outcome::Release(c.lease));
            }
            continue;
        };
        let ids: Vec<i64> = part.iter().map(|c| c.lease.footprint_id).collect();
        let mut loaded = match inputs::load(&client, &ids, shared.cfg.dtm_margin).await {
            Ok(v) => v,
            Err(e) => {
                fail_all(&part, &e);
                continue;
            }
        };
        let referenced = loaded
            .iter()
            .any(|(_, i)| i.as_ref().is_ok_and(|i| !i.point_refs.is_empty()));
        if referenced {
            let cached = shared.clone();
            let read = tokio::task::spawn_blocking(move || {
                let root = cached.cfg.points_root.as_ref();
                point_files::read_referenced(&mut loaded, &cached.chunk_cache, root);
                loaded
            });
            loaded = match read.await {
                Ok(l) => l,
                Err(e) => {
                    tracing::warn!(error = %e, n = part.len(), "reading referenced points failed");
                    for c in &part {
                        let err = JobError::Retryable(format!("reading referenced points: {e}"));
                        let _ = tx.send(Outcome::Failed(failure(&shared, c, &err)));
                    }
                    continue;
                }
            };
        }
        for (claim, (_, input)) in part.into_iter().zip(loaded) {
            // Each building gives its share of the budget back when it ends.
            let n = counts.get(&claim.lease.footprint_id).copied().unwrap_or(0);
            let share = (n.clamp(0, MAX_LOADED_POINTS) as usize).min(budget.num_permits());
            let share = budget.split(share);
            let span = tracing::info_span!(
                "building",
                footprint_id = claim.lease.footprint_id,
                footprint_ref = tracing::field::Empty,
                attempt = claim.attempt
            );
            let task = building(
                claim,
                input,
                share,
                shared.clone(),
                recon.clone(),
                sem.clone(),
                shutdown.clone(),
                span.clone(),
            );
            let tx = tx.clone();
            tokio::spawn(
                async move {
                    let outcome = task.await;
                    let _ = tx.send(outcome);
                }
                .instrument(span),
            );
        }
    }
}

/// One building: wait for a thread, reconstruct under the time limit, catch panics.
#[allow(clippy::too_many_arguments)]
async fn building<R: Reconstruct>(
    claim: Claim,
    input: Result<BuildingInputs, inputs::InputError>,
    budget: Option<OwnedSemaphorePermit>,
    shared: Arc<Shared>,
    recon: Arc<R>,
    sem: Arc<Semaphore>,
    mut shutdown: Shutdown,
    span: tracing::Span,
) -> Outcome {
    let input = match input {
        Ok(i) => i,
        Err(e) => {
            let err = if e.is_retryable() {
                JobError::Retryable(e.to_string())
            } else {
                JobError::Permanent(e.to_string())
            };
            tracing::warn!(error = %err, "building inputs unreadable");
            return Outcome::Failed(failure(&shared, &claim, &err));
        }
    };
    span.record("footprint_ref", input.footprint_ref.as_str());
    // A building with a free thread starts even when shutdown has just fired; one
    // still waiting for a thread is given back instead.
    let permit = tokio::select! {
        biased;
        p = sem.acquire_owned() => match p {
            Ok(p) => p,
            Err(_) => return Outcome::Release(claim.lease),
        },
        _ = shutdown.wait() => return Outcome::Release(claim.lease),
    };
    // Parameters were checked when queued; rows written around `tetto.reprocess*`
    // (an UPDATE of tetto.job) are checked here.
    let params = match JobParams::from_overrides(claim.params.as_ref()) {
        Ok(p) => p,
        Err(e) => {
            let err = JobError::Permanent(format!("footprint {}: {e}", claim.lease.footprint_id));
            return Outcome::Failed(failure(&shared, &claim, &err));
        }
    };
    let params_hash = params.hash();
    let points = input.points.len();
    let limit = shared.cfg.building_timeout;
    let inner_span = span.clone();
    let started = Instant::now();
    // The permit moves into the thread: a building that overran its limit keeps its
    // slot until it really ends, so runaway threads cannot pile up beyond `threads`.
    let handle = tokio::task::spawn_blocking(move || {
        let _permit = permit;
        let _budget = budget;
        inner_span.in_scope(|| {
            std::panic::catch_unwind(AssertUnwindSafe(|| recon.reconstruct(&input, &params)))
        })
    });
    let result = tokio::time::timeout(limit, handle).await;
    let elapsed_ms = started.elapsed().as_secs_f64() * 1000.0;
    shared.metrics.recon_seconds.observe(elapsed_ms / 1000.0);
    shared.metrics.points.observe(points as f64);
    let err = match result {
        Err(_) => JobError::Permanent(format!("timed out after {} s", fmt_secs(limit))),
        Ok(Err(join)) => JobError::Permanent(format!("panic in reconstruct: {join}")),
        Ok(Ok(Err(panic))) => {
            JobError::Permanent(format!("panic in reconstruct: {}", panic_message(&panic)))
        }
        Ok(Ok(Ok(Err(e)))) => e,
        Ok(Ok(Ok(Ok(model)))) => match model.check() {
            Ok(()) => {
                return Outcome::Done(Box::new(Finished {
                    lease: claim.lease,
                    model,
                    params_hash,
                    elapsed_ms,
                }))
            }
            Err(e) => JobError::Permanent(format!("invalid model: {e}")),
        },
    };
    tracing::warn!(error = %err, "building failed");
    Outcome::Failed(failure(&shared, &claim, &err))
}

fn failure(shared: &Shared, claim: &Claim, err: &JobError) -> Failure {
    Failure {
        lease: claim.lease,
        error: err.to_string(),
        permanent: err.is_permanent(),
        backoff: queue::backoff(
            claim.attempt,
            shared.cfg.retry_base,
            shared.cfg.retry_cap,
            rand::random::<f64>(),
        ),
    }
}

fn fmt_secs(d: Duration) -> String {
    let s = d.as_secs_f64();
    if s.fract() == 0.0 {
        format!("{}", s as u64)
    } else {
        format!("{s:.1}")
    }
}

fn panic_message(p: &Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "non-string panic payload".to_string()
    }
}

/// Most outcomes written in one finish transaction.
const FINISH_GROUP: usize = 256;

/// Writes outcomes as they arrive, grouping whatever is ready into one transaction.
/// Stops when every sender is gone and everything is written, or when `hard` fires.
async fn finisher(
    target: DbTarget,
    shared: Arc<Shared>,
    mut rx: mpsc::UnboundedReceiver<Outcome>,
    mut hard: Shutdown,
) {
    let mut client: Option<tokio_postgres::Client> = None;
    let mut retry = conn::Backoff::new();
    loop {
        let first = tokio::select! {
            o = rx.recv() => match o { Some(o) => o, None => return },
            _ = hard.wait() => return,
        };
        let mut group = vec![first];
        while group.len() < FINISH_GROUP {
            match rx.try_recv() {
                Ok(o) => group.push(o),
                Err(_) => break,
            }
        }
        // Retry the group until written; a lease lost meanwhile makes it a no-op.
        let mut pending = vec![group];
        while let Some(g) = pending.pop() {
            loop {
                if client.as_ref().is_none_or(|c| c.is_closed()) {
                    client = conn::connect_backoff(&target, "finish", &mut hard).await;
                }
                let Some(c) = client.as_ref() else { return };
                match write_group(c, &shared, &g).await {
                    Ok(()) => {
                        retry.reset();
                        break;
                    }
                    Err(e) if e.is_transient() => {
                        let wait = retry.next();
                        tracing::warn!(error = %e, retry_in_ms = wait.as_millis() as u64, "storing results failed");
                        tokio::select! {
                            _ = tokio::time::sleep(wait) => {}
                            _ = hard.wait() => return,
                        }
                    }
                    Err(e) if g.len() > 1 => {
                        // One bad row aborts the transaction: write one by one to find it.
                        tracing::warn!(error = %e, n = g.len(), "storing a group failed; retrying one by one");
                        pending.extend(g.into_iter().map(|o| vec![o]));
                        break;
                    }
                    Err(e) => {
                        let Some(o) = g.into_iter().next() else { break };
                        match o {
                            Outcome::Done(f) => {
                                tracing::warn!(footprint_id = f.lease.footprint_id, error = %e, "model refused by the database");
                                pending.push(vec![Outcome::Failed(Failure {
                                    lease: f.lease,
                                    error: format!("storing the model: {e}"),
                                    permanent: true,
                                    backoff: Duration::ZERO,
                                })]);
                            }
                            other => {
                                tracing::error!(footprint_id = other.lease().footprint_id, error = %e, "cannot record the job's outcome; its lease will expire");
                                shared.settle([other.lease()]);
                            }
                        }
                        break;
                    }
                }
            }
        }
    }
}

async fn write_group(
    client: &tokio_postgres::Client,
    shared: &Shared,
    group: &[Outcome],
) -> Result<(), DbError> {
    let mut done = Vec::new();
    let mut failures = Vec::new();
    let mut releases = Vec::new();
    for o in group {
        match o {
            Outcome::Done(f) => done.push((**f).clone()),
            Outcome::Failed(f) => failures.push(f.clone()),
            Outcome::Release(l) => releases.push(*l),
        }
    }
    if !releases.is_empty() {
        let ids = queue::release(client, &releases).await?;
        shared
            .metrics
            .released
            .fetch_add(ids.len() as u64, Ordering::Relaxed);
    }
    let asked = Instant::now();
    let report = store::finish(client, shared.srid, &done, &failures).await?;
    shared
        .metrics
        .store_seconds
        .observe(asked.elapsed().as_secs_f64());
    if !report.stored.is_empty() {
        // QGIS layers with "refresh on notification" redraw as buildings arrive.
        if let Err(e) = queue::notify_stored(client).await {
            tracing::debug!(error = %e, "NOTIFY qgis failed");
        }
    }
    for id in &report.lost {
        tracing::warn!(
            footprint_id = id,
            "building {id}: lease lost, result discarded"
        );
    }
    for (id, outcome) in &report.failures {
        match outcome {
            FailOutcome::LeaseLost => {
                tracing::warn!(
                    footprint_id = id,
                    "building {id}: lease lost, failure not recorded"
                )
            }
            FailOutcome::Failed => tracing::warn!(footprint_id = id, "building {id}: failed"),
            FailOutcome::Retried => {
                tracing::info!(footprint_id = id, "building {id}: will be retried")
            }
        }
    }
    shared
        .metrics
        .stored
        .fetch_add(report.stored.len() as u64, Ordering::Relaxed);
    shared
        .metrics
        .lost
        .fetch_add(report.lost.len() as u64, Ordering::Relaxed);
    shared.metrics.failed.fetch_add(
        report
            .failures
            .iter()
            .filter(|(_, o)| *o != FailOutcome::LeaseLost)
            .count() as u64,
        Ordering::Relaxed,
    );
    if !report.stored.is_empty() {
        tracing::debug!(n = report.stored.len(), "stored");
    }
    shared.settle(group.iter().map(Outcome::lease));
    Ok(())
}

/// Most expired leases rescued per tick.
const RESCUE_LIMIT: usize = 1000;

/// Every heartbeat interval: extend the leases in hand, rescue expired ones.
async fn ticker(target: DbTarget, shared: Arc<Shared>, mut hard: Shutdown) {
    let c = conn::Conn::new(target, "heartbeat");
    let mut every = tokio::time::interval(shared.cfg.heartbeat);
    every.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    loop {
        tokio::select! {
            _ = every.tick() => {}
            _ = hard.wait() => return,
        }
        let Some(client) = c.get(&mut hard).await else {
            return;
        };
        let leases = shared.leases();
        match queue::heartbeat(&client, &leases, shared.cfg.lease).await {
            Ok(held) if held.len() < leases.len() => {
                tracing::debug!(lost = leases.len() - held.len(), "some leases moved on");
            }
            Ok(_) => {}
            Err(e) => tracing::warn!(error = %e, "heartbeat failed"),
        }
        match queue::rescue_stuck(&client, RESCUE_LIMIT).await {
            Ok(r) => {
                shared
                    .metrics
                    .rescued
                    .fetch_add(r.requeued.len() as u64, Ordering::Relaxed);
                if !r.requeued.is_empty() || !r.failed.is_empty() {
                    tracing::info!(
                        requeued = r.requeued.len(),
                        failed = r.failed.len(),
                        "rescued expired leases"
                    );
                    shared.wake.notify_one();
                }
            }
            Err(e) => tracing::warn!(error = %e, "rescue failed"),
        }
    }
}
