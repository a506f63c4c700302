//! `tetto work`: run a worker until stopped (SIGTERM/SIGINT) or, with `--until-empty`,
//! until the queue is empty.

use std::process::ExitCode;
use std::sync::Arc;
use std::time::Duration;

use anyhow::Context;
use clap::Args;

use super::{runtime, Global};
use crate::worker::point_files::PointsRoot;
#[cfg(feature = "test-hooks")]
use crate::worker::testhooks;
use crate::worker::{self, Lod22, WorkConfig};

#[derive(Debug, Args)]
pub(crate) struct WorkArgs {
    /// Buildings reconstructed at once (default: the number of CPUs).
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// Jobs claimed per round trip.
    #[arg(long, value_name = "N", default_value_t = 16)]
    batch: usize,
    /// Exit 0 once no job is pending or running, instead of waiting for more.
    #[arg(long)]
    until_empty: bool,
    /// Do not LISTEN for new jobs; poll only (for transaction-pooling PgBouncer).
    #[arg(long)]
    poll_only: bool,
    /// Seconds between polls when idle (also the fallback when LISTEN is used).
    #[arg(long, value_name = "S", default_value_t = 5.0)]
    poll_secs: f64,
    /// Lease length in seconds: a job whose worker stops heartbeating for this long is
    /// given to another worker.
    #[arg(long, value_name = "S", default_value_t = 30.0)]
    lease_secs: f64,
    /// Seconds between heartbeats (and rescue ticks); default a third of the lease.
    #[arg(long, value_name = "S")]
    heartbeat_secs: Option<f64>,
    /// Attempts before a job ends failed (replaces the limit stored on each job).
    #[arg(long, value_name = "N")]
    max_attempts: Option<i32>,
    /// Per-building time limit in seconds.
    #[arg(long, value_name = "S", default_value_t = 300.0)]
    building_timeout_secs: f64,
    /// Seconds to finish the buildings in hand after SIGTERM before giving them back.
    #[arg(long, value_name = "S", default_value_t = 20.0)]
    grace_secs: f64,
    /// First retry delay in seconds after a retryable failure (doubles, with jitter).
    #[arg(long, value_name = "S", default_value_t = 2.0)]
    retry_secs: f64,
    /// Serve Prometheus metrics on this address (e.g. 0.0.0.0:9464): jobs claimed,
    /// done, failed, rescued; reconstruction time and points per building.
    #[arg(long, value_name = "ADDR")]
    metrics_addr: Option<std::net::SocketAddr>,
    /// Where this worker sees the files imported with `--points-mode reference` when
    /// not at their import paths: FROM is the directory they were imported from, TO
    /// where this machine mounts it (e.g. /data/ahn=/mnt/share/ahn).
    #[arg(long, value_name = "FROM=TO", value_parser = parse_points_root)]
    points_root: Option<PointsRoot>,
}

/// `FROM=TO`, two absolute paths, TO a directory this machine sees.
fn parse_points_root(s: &str) -> Result<PointsRoot, String> {
    let (from, to) = s
        .split_once('=')
        .ok_or_else(|| format!("'{s}' is not FROM=TO"))?;
    let (from, to) = (std::path::PathBuf::from(from), std::path::PathBuf::from(to));
    if !from.is_absolute() || !to.is_absolute() {
        return Err(format!("'{s}': FROM and TO must be absolute paths"));
    }
    if !to.is_dir() {
        return Err(format!("'{}' is not a directory here", to.display()));
    }
    Ok(PointsRoot { from, to })
}

fn secs(name: &str, s: f64) -> anyhow::Result<Duration> {
    anyhow::ensure!(
        s.is_finite() && s > 0.0,
        "--{name} must be a positive number of seconds"
    );
    Ok(Duration::from_secs_f64(s))
}

impl WorkArgs {
    fn config(&self) -> anyhow::Result<WorkConfig> {
        let d = WorkConfig::default();
        let lease = secs("lease-secs", self.lease_secs)?;
        let heartbeat = match self.heartbeat_secs {
            Some(h) => secs("heartbeat-secs", h)?,
            None => lease / 3,
        };
        anyhow::ensure!(
            heartbeat < lease,
            "--heartbeat-secs must be shorter than --lease-secs"
        );
        anyhow::ensure!(self.batch > 0, "--batch must be at least 1");
        if let Some(n) = self.max_attempts {
            anyhow::ensure!(n > 0, "--max-attempts must be at least 1");
        }
        Ok(WorkConfig {
            threads: self.threads.unwrap_or(d.threads).max(1),
            batch: self.batch,
            until_empty: self.until_empty,
            poll_only: self.poll_only,
            poll_interval: secs("poll-secs", self.poll_secs)?,
            lease,
            heartbeat,
            max_attempts: self.max_attempts,
            building_timeout: secs("building-timeout-secs", self.building_timeout_secs)?,
            grace: secs("grace-secs", self.grace_secs)?,
            retry_base: secs("retry-secs", self.retry_secs)?,
            points_root: self.points_root.clone(),
            ..d
        })
    }
}

pub(crate) fn run(global: &Global, args: WorkArgs) -> anyhow::Result<ExitCode> {
    let cfg = args.config()?;
    let target = global.target()?;
    let rt = runtime()?;
    let result = rt.block_on(async move {
        let (trigger, shutdown) = worker::shutdown::channel();
        worker::shutdown::on_signals(trigger);
        if let Some(addr) = args.metrics_addr {
            let listener = worker::metrics::serve(addr, cfg.metrics.clone(), shutdown.clone());
            tokio::spawn(async move {
                if let Err(e) = listener.await {
                    tracing::warn!(%addr, error = %e, "metrics endpoint failed");
                }
            });
        }
        // Only a build with the `test-hooks` feature (`make test`) reads the variable.
        #[cfg(feature = "test-hooks")]
        let report = match std::env::var(testhooks::ENV) {
            Ok(spec) => {
                let hooked =
                    testhooks::TestHooks::parse(Lod22, &spec).map_err(anyhow::Error::msg)?;
                tracing::warn!("{} is set: test hooks enabled", testhooks::ENV);
                worker::run(target.clone(), cfg, Arc::new(hooked), shutdown).await
            }
            Err(_) => worker::run(target.clone(), cfg, Arc::new(Lod22), shutdown).await,
        };
        #[cfg(not(feature = "test-hooks"))]
        let report = worker::run(target.clone(), cfg, Arc::new(Lod22), shutdown).await;
        let report = report.with_context(|| format!("working on {target}"))?;
        tracing::info!(
            stored = report.stored,
            failed = report.failed,
            lost = report.lost,
            released = report.released,
            "done"
        );
        Ok(ExitCode::SUCCESS)
    });
    // A reconstruction that overran its time limit may still be running on a blocking
    // thread; its job is already recorded, so do not wait for it (dropping the runtime
    // would).
    rt.shutdown_background();
    result
}
