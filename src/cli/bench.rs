//! `tetto bench queue`: queue throughput and claim latency, for the record (not a test).
//!
//! Creates a scratch database on the server given (`tetto_bench_<pid>`, dropped at the
//! end), fills it with footprints, and runs in-process workers with a no-op
//! reconstruction (the footprint's prism from 0 to 10 m, so the full store path runs:
//! building row, six surfaces, job completion). Then measures the latency of a
//! one-job claim with few and with very many done jobs in the table.

use std::process::ExitCode;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context;
use clap::{Args, Subcommand};

use super::{runtime, Global};
use crate::db::bench::{self as db_bench, QueueReset};
use crate::db::inputs::BuildingInputs;
use crate::db::store::{BuildingAttrs, BuildingModel, Lod};
use crate::db::DbTarget;
use crate::db::{queue, scratch};
use crate::geom::prism::prism;
use crate::params::JobParams;
use crate::worker::{self, JobError, Reconstruct, WorkConfig};

#[derive(Debug, Subcommand)]
pub(crate) enum BenchCommand {
    /// Jobs per second through claim + store + complete, and claim latency.
    Queue(QueueBench),
    /// Points per second and peak memory of `tetto import points` on a generated town.
    Import(super::bench_city::ImportBench),
    /// A generated city through import, work and store: buildings per second and peak
    /// memory per worker, with 1 and 2 worker processes.
    E2e(super::bench_city::E2eBench),
    /// Workers SIGKILLed at random moments and PostgreSQL restarted during a run:
    /// buildings lost and duplicated (both must be 0).
    Chaos(super::bench_chaos::ChaosBench),
    /// The queue and store at a country's size: bulk-filled footprints and jobs, claim
    /// latency at 0, 50 and 99 % done, throughput with 1, 8 and 32 workers, reprocess,
    /// status, autovacuum and table sizes.
    Scale(super::bench_scale::ScaleBench),
}

#[derive(Debug, Args)]
pub(crate) struct QueueBench {
    /// Jobs per throughput run.
    #[arg(long, default_value_t = 10_000)]
    jobs: usize,
    /// Done jobs in the table for the small latency measurement.
    #[arg(long, default_value_t = 10_000)]
    done_small: usize,
    /// Done jobs in the table for the large latency measurement (0 to skip).
    #[arg(long, default_value_t = 1_000_000)]
    done_large: usize,
    /// Claims timed per latency measurement.
    #[arg(long, default_value_t = 500)]
    samples: usize,
}

/// Stores the footprint's prism without looking at points.
pub(crate) struct NoopPrism;

impl Reconstruct for NoopPrism {
    fn reconstruct(
        &self,
        input: &BuildingInputs,
        _params: &JobParams,
    ) -> Result<BuildingModel, JobError> {
        let solid = prism(&input.footprint, 0.0, 10.0).map_err(JobError::Permanent)?;
        Ok(BuildingModel::new(
            Lod::Lod12,
            solid,
            BuildingAttrs {
                valid: true,
                ..BuildingAttrs::default()
            },
        ))
    }
}

pub(crate) fn run(global: &Global, cmd: BenchCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        BenchCommand::Queue(args) => run_queue(global, args),
        BenchCommand::Import(args) => super::bench_city::run_import(global, args),
        BenchCommand::E2e(args) => super::bench_city::run_e2e(global, args),
        BenchCommand::Chaos(args) => super::bench_chaos::run(global, args),
        BenchCommand::Scale(args) => super::bench_scale::run(global, args),
    }
}

fn run_queue(global: &Global, args: QueueBench) -> anyhow::Result<ExitCode> {
    on_scratch_database(global, "tetto_bench", |target| async move {
        bench(&target, &args).await
    })
}

/// Runs `bench` on a scratch database `<prefix>_<pid>` created on the server given and
/// dropped afterwards, whatever the bench returned.
pub(super) fn on_scratch_database<F, Fut>(
    global: &Global,
    prefix: &str,
    bench: F,
) -> anyhow::Result<ExitCode>
where
    F: FnOnce(DbTarget) -> Fut,
    Fut: std::future::Future<Output = anyhow::Result<()>>,
{
    let admin = global.target()?;
    runtime()?.block_on(async move {
        let name = format!("{prefix}_{}", std::process::id());
        let admin_client = admin.connect().await?;
        scratch::database_create(&admin_client, &name)
            .await
            .with_context(|| format!("on {admin}"))?;
        let result = bench(admin.with_dbname(&name)).await;
        scratch::database_drop(&admin_client, &name).await.ok();
        result?;
        Ok(ExitCode::SUCCESS)
    })
}

/// Times `samples` one-job claims, each released again; ms, sorted.
pub(super) async fn claim_latencies(
    client: &tokio_postgres::Client,
    samples: usize,
) -> anyhow::Result<Vec<f64>> {
    let owner = queue::worker_id();
    let mut lat = Vec::with_capacity(samples);
    for _ in 0..samples {
        let t = Instant::now();
        let c = queue::claim(client, &owner, 1, Duration::from_secs(30), None).await?;
        lat.push(t.elapsed().as_secs_f64() * 1000.0);
        let leases: Vec<_> = c.iter().map(|c| c.lease).collect();
        queue::release(client, &leases).await?;
    }
    lat.sort_by(f64::total_cmp);
    Ok(lat)
}

/// The `q` quantile (nearest rank, rounded down) of the non-empty sorted `v`.
pub(super) fn quantile(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q) as usize]
}

async fn bench(target: &DbTarget, args: &QueueBench) -> anyhow::Result<()> {
    let mut client = target.connect().await?;
    crate::db::migrate::migrate(&mut client, Some(28992)).await?;
    db_bench::footprints_add_boxes(&client, 0, args.jobs.max(args.done_small)).await?;
    println!(
        "throughput, no-op reconstruction, {} jobs per run (claim + inputs + store + complete):",
        args.jobs
    );
    println!(
        "{:>8} {:>6} {:>10} {:>10}",
        "workers", "batch", "seconds", "jobs/s"
    );
    for (workers, batch) in [(1, 1), (1, 50), (4, 1), (4, 50)] {
        db_bench::queue_reset(
            &mut client,
            QueueReset {
                pending: args.jobs,
                keep_done: None,
                clear_results: true,
            },
        )
        .await?;
        let t = Instant::now();
        let mut handles = Vec::new();
        for _ in 0..workers {
            let cfg = WorkConfig {
                threads: 2,
                batch,
                until_empty: true,
                poll_interval: Duration::from_millis(200),
                ..WorkConfig::default()
            };
            handles.push(tokio::spawn(worker::run(
                target.clone(),
                cfg,
                Arc::new(NoopPrism),
                worker::Shutdown::never(),
            )));
        }
        let mut stored = 0;
        for h in handles {
            stored += h.await??.stored;
        }
        let secs = t.elapsed().as_secs_f64();
        anyhow::ensure!(
            stored as usize == args.jobs,
            "stored {stored} of {} jobs",
            args.jobs
        );
        println!(
            "{workers:>8} {batch:>6} {secs:>10.2} {:>10.0}",
            args.jobs as f64 / secs
        );
    }

    println!(
        "claim latency (one job, claim then release), {} samples:",
        args.samples
    );
    println!(
        "{:>10} {:>10} {:>10} {:>10}",
        "done jobs", "p50 ms", "p99 ms", "max ms"
    );
    let mut have = args.jobs.max(args.done_small);
    for done in [args.done_small, args.done_large] {
        if done == 0 {
            continue;
        }
        if done + 1000 > have {
            db_bench::footprints_add_boxes(&client, have, done + 1000 - have).await?;
            have = done + 1000;
        }
        db_bench::queue_reset(
            &mut client,
            QueueReset {
                pending: 1000,
                keep_done: Some(done),
                clear_results: false,
            },
        )
        .await?;
        let lat = claim_latencies(&client, args.samples).await?;
        let q = |p: f64| quantile(&lat, p);
        let n_done = db_bench::jobs_done(&client).await?;
        println!(
            "{n_done:>10} {:>10.3} {:>10.3} {:>10.3}",
            q(0.5),
            q(0.99),
            q(1.0)
        );
    }
    Ok(())
}
