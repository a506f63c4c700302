//! `tetto bench chaos`: a generated city worked by several `tetto work` processes
//! while a driver SIGKILLs workers at random moments (starting a new one for each) and
//! restarts PostgreSQL once; at the end it counts what the run lost or did twice.
//!
//! The moments are points of progress (shares of the buildings done) drawn from a
//! seeded RNG, so a run is repeatable up to timing. With a private cluster (no --db)
//! the restart is a real `pg_ctl restart -m fast`; on a server given with --db, which
//! is not ours to restart, every session of the bench database is terminated instead,
//! which the workers see the same way (their connections drop).
//!
//! The verdict, from the database: buildings lost (footprints without a stored
//! building or whose job is not done), buildings stored twice (committed finishes
//! beyond the first), and surfaces that do not match their building (orphaned,
//! missing or duplicated). Any of them non-zero is exit code 1.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitCode, Stdio};
use std::time::{Duration, Instant};

use anyhow::Context;
use clap::Args;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::bench_city::{bench_database, import_town, town, BENCH_DB};
use super::{runtime, Global};
use crate::db::bench::{self as db_bench, ChaosCounts};
use crate::db::DbTarget;

#[derive(Debug, Args)]
pub(crate) struct ChaosBench {
    /// Buildings in the generated town.
    #[arg(long, default_value_t = 2_000)]
    buildings: usize,
    /// Worker processes kept running.
    #[arg(long, default_value_t = 4)]
    workers: usize,
    /// SIGKILLs over the run.
    #[arg(long, default_value_t = 20)]
    kills: usize,
    /// Skip the PostgreSQL restart.
    #[arg(long)]
    no_restart: bool,
    /// Seed of the kill and restart moments.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Give up after this many seconds (the verdict then counts the unfinished as lost).
    #[arg(long, value_name = "S", default_value_t = 900.0)]
    time_limit_secs: f64,
    /// Working directory (town files, worker logs, private cluster).
    #[arg(long, default_value = "target/bench-chaos")]
    dir: PathBuf,
    /// Leave the private cluster running afterwards (prints how to stop it).
    #[arg(long)]
    keep: bool,
}

/// The worker processes, each with its log file.
struct Workers {
    exe: PathBuf,
    url: String,
    dir: PathBuf,
    children: Vec<Child>,
    started: usize,
}

impl Workers {
    fn spawn(&mut self) -> anyhow::Result<()> {
        self.started += 1;
        let log = std::fs::File::create(self.dir.join(format!("worker-{}.log", self.started)))
            .context("creating a worker log")?;
        let child = Command::new(&self.exe)
            .args(["work", "--until-empty", "--threads", "1", "--batch", "8"])
            .args(["--lease-secs", "3", "--heartbeat-secs", "0.5"])
            .args(["--poll-secs", "0.5", "--retry-secs", "0.2"])
            .env("DATABASE_URL", &self.url)
            .env("RUST_LOG", "warn")
            .stdout(Stdio::null())
            .stderr(log)
            .spawn()
            .context("starting a worker")?;
        self.children.push(child);
        Ok(())
    }

    /// SIGKILLs worker `i` and starts another in its place.
    fn kill_and_replace(&mut self, i: usize) -> anyhow::Result<()> {
        let mut victim = self.children.swap_remove(i);
        // An error from kill means it had already exited; wait reaps it either way.
        let _ = victim.kill();
        victim.wait().context("reaping a killed worker")?;
        self.spawn()
    }

    /// Starts a new worker for each one that exited while work remains.
    fn replace_exited(&mut self) -> anyhow::Result<usize> {
        let mut exited = 0;
        let mut i = 0;
        while i < self.children.len() {
            if self.children[i].try_wait()?.is_some() {
                // try_wait has reaped it.
                let mut gone = self.children.swap_remove(i);
                let _ = gone.wait();
                exited += 1;
            } else {
                i += 1;
            }
        }
        for _ in 0..exited {
            self.spawn()?;
        }
        Ok(exited)
    }

    fn kill_all(&mut self) {
        for c in &mut self.children {
            let _ = c.kill();
            let _ = c.wait();
        }
        self.children.clear();
    }
}

/// Done jobs, or `None` while the server is unreachable (restarting).
async fn done_jobs(client: &mut Option<tokio_postgres::Client>, target: &DbTarget) -> Option<i64> {
    if client.as_ref().is_none_or(|c| c.is_closed()) {
        *client = target.connect().await.ok();
    }
    let c = client.as_ref()?;
    match db_bench::jobs_done(c).await {
        Ok(n) => Some(n),
        Err(_) => {
            *client = None;
            None
        }
    }
}

async fn verdict(target: &DbTarget) -> anyhow::Result<ChaosCounts> {
    let c = target.connect().await?;
    Ok(db_bench::chaos_counts(&c).await?)
}

/// Cuts every session of the database but ours: the restart on a server that is not ours.
async fn terminate_sessions(target: &DbTarget) -> anyhow::Result<i64> {
    let c = target.connect().await?;
    db_bench::sessions_terminate(&c)
        .await
        .context("terminating the workers' sessions")
}

fn prepare(url: &str, dir: &Path, buildings: usize) -> anyhow::Result<()> {
    let files = town(&dir.join(format!("town-{buildings}")), buildings, 8.0)?;
    import_town(&files, url, crate::db::points::PointsMode::Stored).map(|_| ())
}

pub(crate) fn run(global: &Global, args: ChaosBench) -> anyhow::Result<ExitCode> {
    std::fs::create_dir_all(&args.dir)
        .with_context(|| format!("creating {}", args.dir.display()))?;
    let (target, url, cluster) = bench_database(global, &args.dir)?;
    prepare(&url, &args.dir, args.buildings)?;
    let total = args.buildings as f64;

    // Kill and restart moments as shares of the buildings done, ascending.
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let mut kills: Vec<f64> = (0..args.kills)
        .map(|_| rng.random_range(0.02..0.9))
        .collect();
    kills.sort_by(f64::total_cmp);
    let mut restart_at = (!args.no_restart).then(|| rng.random_range(0.3..0.7));

    let mut workers = Workers {
        exe: std::env::current_exe().context("finding the tetto binary")?,
        url: url.clone(),
        dir: args.dir.clone(),
        children: Vec::new(),
        started: 0,
    };
    for _ in 0..args.workers.max(1) {
        workers.spawn()?;
    }
    let rt = runtime()?;
    let started = Instant::now();
    let limit = Duration::from_secs_f64(args.time_limit_secs.max(1.0));
    let (mut killed, mut restarts, mut replaced) = (0usize, 0usize, 0usize);
    let mut client = None;
    let mut next_kill = 0;
    let mut done = 0;
    let outcome = loop {
        if started.elapsed() > limit {
            break Err(anyhow::anyhow!(
                "time limit of {:.0} s reached with {done} of {} done",
                limit.as_secs_f64(),
                args.buildings
            ));
        }
        std::thread::sleep(Duration::from_millis(50));
        if let Some(n) = rt.block_on(done_jobs(&mut client, &target)) {
            done = n;
        }
        if done as usize >= args.buildings {
            break Ok(());
        }
        let share = done as f64 / total;
        while next_kill < kills.len() && kills[next_kill] <= share {
            let i = rng.random_range(0..workers.children.len().max(1));
            if i < workers.children.len() {
                workers.kill_and_replace(i)?;
                killed += 1;
            }
            next_kill += 1;
        }
        if restart_at.is_some_and(|at| at <= share) {
            restart_at = None;
            restarts += 1;
            match &cluster {
                Some(c) => c.restart().context("restarting PostgreSQL")?,
                None => {
                    let n = rt.block_on(terminate_sessions(&target))?;
                    tracing::info!(sessions = n, "terminated the bench database's sessions");
                }
            }
            client = None;
        }
        replaced += workers.replace_exited()?;
    };
    let secs = started.elapsed().as_secs_f64();
    // The workers exit by themselves once the queue is empty; give them a moment.
    let settle = Instant::now();
    while !workers.children.is_empty() && settle.elapsed() < Duration::from_secs(30) {
        workers
            .children
            .retain_mut(|c| matches!(c.try_wait(), Ok(None)));
        std::thread::sleep(Duration::from_millis(100));
    }
    workers.kill_all();
    let v = rt.block_on(verdict(&target))?;
    println!(
        "chaos: {} buildings, {} workers, {killed} SIGKILLs, {restarts} PostgreSQL restart(s){}, \
         {replaced} workers replaced after exiting, {secs:.1} s",
        v.footprints,
        args.workers,
        if cluster.is_none() && restarts > 0 {
            " (sessions terminated: the server is not ours)"
        } else {
            ""
        }
    );
    println!(
        "lost {}  duplicated {}  bad surfaces {}  failed jobs {}",
        v.lost, v.duplicated, v.bad_surfaces, v.failed
    );
    if let Some(c) = &cluster {
        if args.keep {
            println!(
                "private cluster left running at {}; stop it with: {}",
                c.url(BENCH_DB),
                c.stop_command()
            );
        } else {
            c.stop().context("stopping the private cluster")?;
        }
    }
    outcome?;
    Ok(if v.lost == 0 && v.duplicated == 0 && v.bad_surfaces == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}
