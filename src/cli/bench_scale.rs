//! `tetto bench scale`: the queue and store at a province's or a country's size, for
//! the record (issue 18; a benchmark, not a test).
//!
//! Fills a scratch database (`tetto_bench_scale_<pid>`, dropped at the end) with
//! synthetic footprints by bulk SQL (`generate_series`; the trigger queues their jobs),
//! not by reconstructing anything. Then, with the share of jobs done set to 0 %, 50 %
//! and 99 %, it times one-job claims (claim, then release); at 50 % it runs 1, 8 and 32
//! in-process workers with the no-op reconstruction of `tetto bench queue` (the store
//! path included: building row, six surfaces, completion) for a fixed number of jobs.
//! Last, `reprocess` of a bounding box holding 1 % of the footprints and of
//! everything, the two queries of `tetto status`, what autovacuum did while the jobs
//! cycled, and the tables' and indexes' sizes.

use std::process::ExitCode;
use std::sync::Arc;
use std::time::{Duration, Instant};

use clap::Args;

use super::bench::{claim_latencies, on_scratch_database, quantile, NoopPrism};
use super::Global;
use crate::db::bench::{self as db_bench, QueueReset};
use crate::db::queue::{self, Selection};
use crate::db::DbTarget;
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
    /// Jobs per throughput run, at least 100 and at most 1 % of the footprints.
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
        "throughput at 50 % done, no-op reconstruction, {} jobs per run (claim + store + complete, batch 1):",
        args.jobs
    );
    println!("{:>8} {:>10} {:>10}", "workers", "seconds", "jobs/s");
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
        let secs = throughput(target, &client, workers, args.jobs).await?;
        println!(
            "{workers:>8} {secs:>10.2} {:>10.0}",
            args.jobs as f64 / secs
        );
    }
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
        ("reprocess_all", Selection::All),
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
        let queued = queue::reprocess(&client, &selection, None)
            .await
            .map_err(|e| anyhow::anyhow!("{what}: {e}"))?;
        println!(
            "{what}: {queued} jobs queued in {:.2} s",
            t.elapsed().as_secs_f64()
        );
    }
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

/// Seconds `workers` no-op workers take to finish `jobs` jobs (they are stopped then).
/// The results were cleared before, so the progress is the few stored buildings, not a
/// count over every done job, which would load the server being measured.
async fn throughput(
    target: &DbTarget,
    client: &tokio_postgres::Client,
    workers: usize,
    jobs: usize,
) -> anyhow::Result<f64> {
    let (stop, shutdown) = worker::shutdown::channel();
    let t = Instant::now();
    let mut handles = Vec::with_capacity(workers);
    for _ in 0..workers {
        let cfg = WorkConfig {
            threads: 1,
            batch: 1,
            poll_only: true,
            poll_interval: Duration::from_millis(50),
            ..WorkConfig::default()
        };
        handles.push(tokio::spawn(worker::run(
            target.clone(),
            cfg,
            Arc::new(NoopPrism),
            shutdown.clone(),
        )));
    }
    let secs = loop {
        tokio::time::sleep(Duration::from_millis(50)).await;
        if db_bench::buildings_stored(client).await? >= jobs as i64 {
            break t.elapsed().as_secs_f64();
        }
        // A worker that stops on its own failed; its error comes below.
        if handles.iter().any(|h| h.is_finished()) {
            break f64::NAN;
        }
    };
    stop.fire();
    for h in handles {
        h.await??;
    }
    anyhow::ensure!(
        secs.is_finite(),
        "a worker stopped before {jobs} jobs were done"
    );
    Ok(secs)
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
        ] {
            let e = bad.check().expect_err(names).to_string();
            assert!(e.starts_with(names), "{e}");
        }
    }
}
