//! `tetto bench scale`: the queue and store at a province's or a country's size, for
//! the record (issue 18; a benchmark, not a test).
//!
//! Fills a scratch database (`tetto_bench_scale_<pid>`, dropped at the end) with
//! synthetic footprints by bulk SQL (`generate_series`; the trigger queues their jobs),
//! not by reconstructing anything. Then, with the share of jobs done set to 0 %, 50 %
//! and 99 %, it times one-job claims (claim, then release); at 50 % it runs 1, 8 and 32
//! in-process workers with the no-op reconstruction of `tetto bench queue` (the store
//! path included: building row, six surfaces, completion) for a fixed number of jobs,
//! at each claim batch size, with the workers' own claim and store round trips. Last,
//! `reprocess` of a bounding box holding 1 % of the footprints, of everything in one
//! transaction (`tetto.reprocess_all()`) and in batches (`tetto reprocess --all`, with
//! 8 workers running on what it queues: their longest claim and store are what the
//! batches kept them waiting), the two queries of `tetto status`, what autovacuum did
//! while the jobs cycled, and the tables' and indexes' sizes.

use std::process::ExitCode;
use std::sync::Arc;
use std::time::{Duration, Instant};

use clap::Args;

use super::bench::{claim_latencies, on_scratch_database, quantile, NoopPrism};
use super::Global;
use crate::db::bench::{self as db_bench, QueueReset};
use crate::db::queue::{self, Selection};
use crate::db::DbTarget;
use crate::worker::metrics::{Histogram, Metrics};
use crate::worker::{self, WorkConfig};

#[derive(Debug, Args)]
pub(crate) struct ScaleBench {
    /// Footprints (and jobs) in the table, at least 10000.
    #[arg(long, default_value_t = 1_000_000)]
    footprints: usize,
    /// Concurrent no-op workers per throughput run, comma separated (each holds a few
    /// connections: mind the server's max_connections).
    #[arg(long, value_delimiter = ',', default_values_t = [1, 8, 32])]
    workers: Vec<usize>,
    /// Jobs claimed at a time by each worker, comma separated.
    #[arg(long, value_delimiter = ',', default_values_t = [1, 50])]
    batch: Vec<usize>,
    /// Jobs per throughput run at batch 1, at least 100 and at most 1 % of the
    /// footprints; a run at batch b does (1 + b/10) times as many.
    #[arg(long, default_value_t = 5_000)]
    jobs: usize,
    /// Claims timed per latency measurement, at least 10.
    #[arg(long, default_value_t = 300)]
    samples: usize,
}

/// Footprints per INSERT while filling, so progress shows and no statement runs for
/// minutes.
const FILL_BATCH: usize = 500_000;

impl ScaleBench {
    /// Refuses arguments that would make a run meaningless or fail hours in.
    fn check(&self) -> anyhow::Result<()> {
        anyhow::ensure!(
            self.footprints >= 10_000,
            "--footprints {}: at least 10000 (a scale bench below that says nothing)",
            self.footprints
        );
        anyhow::ensure!(
            (100..=self.footprints / 100).contains(&self.jobs),
            "--jobs {}: between 100 and 1 % of --footprints ({})",
            self.jobs,
            self.footprints / 100
        );
        anyhow::ensure!(
            !self.workers.is_empty() && self.workers.iter().all(|w| (1..=64).contains(w)),
            "--workers {:?}: each between 1 and 64",
            self.workers
        );
        anyhow::ensure!(
            !self.batch.is_empty() && self.batch.iter().all(|b| (1..=1000).contains(b)),
            "--batch {:?}: each between 1 and 1000",
            self.batch
        );
        anyhow::ensure!(
            self.samples >= 10,
            "--samples {}: at least 10",
            self.samples
        );
        Ok(())
    }
}

pub(crate) fn run(global: &Global, args: ScaleBench) -> anyhow::Result<ExitCode> {
    args.check()?;
    on_scratch_database(global, "tetto_bench_scale", |target| async move {
        bench(&target, &args).await
    })
}

async fn bench(target: &DbTarget, args: &ScaleBench) -> anyhow::Result<()> {
    let mut client = target.connect().await?;
    crate::db::migrate::migrate(&mut client, Some(28992)).await?;
    let n = args.footprints;

    let t = Instant::now();
    let mut from = 0;
    while from < n {
        let k = FILL_BATCH.min(n - from);
        db_bench::footprints_add_boxes(&client, from, k).await?;
        from += k;
        eprintln!(
            "filled {from} of {n} footprints ({:.0} a second)",
            from as f64 / t.elapsed().as_secs_f64()
        );
    }
    println!(
        "fill: {n} footprints and jobs in {:.1} s ({:.0} a second)",
        t.elapsed().as_secs_f64(),
        n as f64 / t.elapsed().as_secs_f64()
    );
    print_sizes(&client, "after the fill").await?;
    let before = db_bench::job_vacuum_stats(&client).await?;

    println!(
        "claim latency (one job, claim then release), {} samples:",
        args.samples
    );
    println!(
        "{:>8} {:>10} {:>10} {:>10} {:>10}",
        "done", "reset s", "p50 ms", "p99 ms", "max ms"
    );
    for done_share in [0.0, 0.5, 0.99] {
        let t = Instant::now();
        let pending = n - (done_share * n as f64) as usize;
        db_bench::queue_reset(
            &mut client,
            QueueReset {
                pending,
                keep_done: None,
                clear_results: true,
            },
        )
        .await?;
        let reset_s = t.elapsed().as_secs_f64();
        let lat = claim_latencies(&client, args.samples).await?;
        println!(
            "{:>7.0}% {reset_s:>10.1} {:>10.3} {:>10.3} {:>10.3}",
            100.0 * done_share,
            quantile(&lat, 0.5),
            quantile(&lat, 0.99),
            quantile(&lat, 1.0)
        );
    }

    println!(
        "throughput at 50 % done, no-op reconstruction (claim + store + complete), with the workers' round trips:"
    );
    println!(
        "{:>8} {:>6} {:>8} {:>9} {:>9} {:>14} {:>14}",
        "workers", "batch", "jobs", "seconds", "jobs/s", "claim p50/p99", "store p50/p99"
    );
    for &batch in &args.batch {
        for &workers in &args.workers {
            db_bench::queue_reset(
                &mut client,
                QueueReset {
                    pending: n / 2,
                    keep_done: None,
                    clear_results: true,
                },
            )
            .await?;
            let jobs = (args.jobs * (1 + batch / 10)).min(n / 4);
            let run = throughput(target, &client, workers, batch, jobs).await?;
            let ms = |h: &Histogram, q: f64| h.quantile_bound(q).map_or(f64::NAN, |s| s * 1e3);
            println!(
                "{workers:>8} {batch:>6} {jobs:>8} {:>9.2} {:>9.0} {:>6.1} /{:>6.1} {:>6.1} /{:>6.1}",
                run.seconds,
                jobs as f64 / run.seconds,
                ms(&run.metrics.claim_seconds, 0.5),
                ms(&run.metrics.claim_seconds, 0.99),
                ms(&run.metrics.store_seconds, 0.5),
                ms(&run.metrics.store_seconds, 0.99),
            );
        }
    }
    println!("  (round trips in ms, as bucket bounds of the workers' histograms: an upper bound)");
    let after = db_bench::job_vacuum_stats(&client).await?;
    println!(
        "autovacuum on tetto.job while the jobs cycled: {} runs, {} analyzes; {} live and {} dead rows after",
        after.autovacuums - before.autovacuums,
        after.autoanalyzes - before.autoanalyzes,
        after.live,
        after.dead
    );

    // A bounding box over the first 10 of the grid's 1000 columns: 1 % of them.
    let rows = n.div_ceil(1000) as f64;
    let bbox = [85000.0, 447000.0, 85199.0, 447000.0 + 20.0 * rows];
    for (what, selection) in [
        ("reprocess(bbox, 1 %)", Selection::Bbox(bbox)),
        ("reprocess_all() in one transaction", Selection::All),
    ] {
        db_bench::queue_reset(
            &mut client,
            QueueReset {
                pending: 0,
                keep_done: None,
                clear_results: false,
            },
        )
        .await?;
        let t = Instant::now();
        let queued = match selection {
            Selection::All => db_bench::reprocess_all_one_transaction(&client).await?,
            _ => queue::reprocess(&client, &selection, None)
                .await
                .map_err(|e| anyhow::anyhow!("{what}: {e}"))?,
        };
        println!(
            "{what}: {queued} jobs queued in {:.2} s",
            t.elapsed().as_secs_f64()
        );
    }
    reprocess_beside_workers(target, &mut client).await?;
    let t = Instant::now();
    queue::status(&client, 5).await?;
    let status_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    crate::db::report::summary(&client).await?;
    println!(
        "tetto status: job counts {:.2} s, building summary {:.2} s",
        status_s,
        t.elapsed().as_secs_f64()
    );
    print_sizes(&client, "at the end").await?;
    Ok(())
}

/// One throughput run: its wall time and the workers' metrics.
struct Throughput {
    seconds: f64,
    metrics: Arc<Metrics>,
}

/// Runs `workers` no-op workers claiming `batch` jobs at a time until `jobs` buildings
/// are stored, then stops them. The results were cleared before, so the progress is
/// the few stored buildings, not a count over every done job, which would load the
/// server being measured.
async fn throughput(
    target: &DbTarget,
    client: &tokio_postgres::Client,
    workers: usize,
    batch: usize,
    jobs: usize,
) -> anyhow::Result<Throughput> {
    let (stop, handles, metrics) = start_workers(target, workers, batch);
    let t = Instant::now();
    let seconds = loop {
        tokio::time::sleep(Duration::from_millis(50)).await;
        if db_bench::buildings_stored(client).await? >= jobs as i64 {
            break t.elapsed().as_secs_f64();
        }
        // A worker that stops on its own failed; its error comes below.
        if handles.iter().any(|h| h.is_finished()) {
            break f64::NAN;
        }
    };
    stop_workers(stop, handles).await?;
    anyhow::ensure!(
        seconds.is_finite(),
        "a worker stopped before {jobs} jobs were done"
    );
    Ok(Throughput { seconds, metrics })
}

type WorkerHandle = tokio::task::JoinHandle<Result<worker::WorkReport, worker::WorkerError>>;

/// Starts `workers` no-op workers sharing one set of metrics.
fn start_workers(
    target: &DbTarget,
    workers: usize,
    batch: usize,
) -> (worker::shutdown::Trigger, Vec<WorkerHandle>, Arc<Metrics>) {
    let (stop, shutdown) = worker::shutdown::channel();
    let metrics = Arc::new(Metrics::default());
    let handles = (0..workers)
        .map(|_| {
            let cfg = WorkConfig {
                threads: 1,
                batch,
                poll_only: true,
                poll_interval: Duration::from_millis(50),
                metrics: metrics.clone(),
                ..WorkConfig::default()
            };
            tokio::spawn(worker::run(
                target.clone(),
                cfg,
                Arc::new(NoopPrism),
                shutdown.clone(),
            ))
        })
        .collect();
    (stop, handles, metrics)
}

async fn stop_workers(
    stop: worker::shutdown::Trigger,
    handles: Vec<WorkerHandle>,
) -> anyhow::Result<()> {
    stop.fire();
    for h in handles {
        h.await??;
    }
    Ok(())
}

/// `tetto reprocess --all` (batches that commit one by one) over a table of done jobs,
/// while 8 no-op workers claim and store the jobs the batches queue: how long it takes,
/// and the longest claim and store of the workers meanwhile, which is what the batches
/// kept them waiting.
async fn reprocess_beside_workers(
    target: &DbTarget,
    client: &mut tokio_postgres::Client,
) -> anyhow::Result<()> {
    db_bench::queue_reset(
        client,
        QueueReset {
            pending: 0,
            keep_done: None,
            clear_results: true,
        },
    )
    .await?;
    let (stop, handles, metrics) = start_workers(target, 8, 50);
    tokio::time::sleep(Duration::from_secs(2)).await;
    let (claims_before, stores_before) =
        (metrics.claim_seconds.count(), metrics.store_seconds.count());
    let t = Instant::now();
    let queued = queue::reprocess_all_in_batches(client, None, queue::REPROCESS_BATCH, |_| {})
        .await
        .map_err(|e| anyhow::anyhow!("reprocess --all: {e}"))?;
    let secs = t.elapsed().as_secs_f64();
    stop_workers(stop, handles).await?;
    println!(
        "reprocess --all in batches of {}, all jobs done before: {queued} jobs queued in {secs:.2} s, beside 8 workers (batch 50) that claimed {} and stored {} times meanwhile, longest claim {:.0} ms, longest store {:.0} ms",
        queue::REPROCESS_BATCH,
        metrics.claim_seconds.count() - claims_before,
        metrics.store_seconds.count() - stores_before,
        metrics.claim_seconds.max() * 1e3,
        metrics.store_seconds.max() * 1e3,
    );
    Ok(())
}

async fn print_sizes(client: &tokio_postgres::Client, when: &str) -> anyhow::Result<()> {
    let sizes = db_bench::table_sizes(client).await?;
    let mb = |b: i64| b as f64 / (1 << 20) as f64;
    let total: i64 = sizes.iter().map(|s| s.bytes).sum();
    println!("sizes {when}: {:.0} MB in all", mb(total));
    for s in sizes.iter().filter(|s| s.bytes >= 1 << 20) {
        println!("  {:<36} {:<6} {:>9.1} MB", s.name, s.kind, mb(s.bytes));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(footprints: usize, workers: Vec<usize>, jobs: usize) -> ScaleBench {
        ScaleBench {
            footprints,
            workers,
            batch: vec![1, 50],
            jobs,
            samples: 300,
        }
    }

    #[test]
    fn arguments_that_make_no_bench_are_refused_before_anything_runs() {
        assert!(args(1_000_000, vec![1, 8, 32], 5_000).check().is_ok());
        for (bad, names) in [
            (args(5, vec![1], 100), "--footprints 5"),
            (args(100_000, vec![1], 5_000), "--jobs 5000"),
            (args(100_000, vec![1], 10), "--jobs 10"),
            (args(100_000, vec![0, 8], 500), "--workers [0, 8]"),
            (args(100_000, vec![], 500), "--workers []"),
            (
                ScaleBench {
                    batch: vec![0],
                    ..args(100_000, vec![1], 500)
                },
                "--batch [0]",
            ),
        ] {
            let e = bad.check().expect_err(names).to_string();
            assert!(e.starts_with(names), "{e}");
        }
    }
}
