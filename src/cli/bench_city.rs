//! `tetto bench import` and `tetto bench e2e`: city-scale figures for the record (not
//! tests). Both generate a synthetic town, run the real `tetto` binary as child
//! processes against a fresh database and report throughput and peak memory.
//!
//! The database is a scratch one (`tetto_bench`) on the server given with --db /
//! DATABASE_URL, or on a private cluster under --dir when none is given. Peak memory is
//! the child's `VmHWM` from /proc, sampled until it exits.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use clap::Args;

use super::demo::fresh_database;
use super::import::PointsModeArg;
use super::{runtime, Global};
use crate::db::bench as db_bench;
use crate::db::cluster::PrivateCluster;
use crate::db::points::PointsMode;
use crate::db::queue::{self, Selection};
use crate::db::DbTarget;
use crate::synth::{self, TownParams};

#[derive(Debug, Args)]
pub(crate) struct ImportBench {
    /// Buildings in the generated town (its LAZ has about 2,700 points a building).
    #[arg(long, default_value_t = 5_000)]
    buildings: usize,
    /// LiDAR density, points per m2.
    #[arg(long, default_value_t = 8.0)]
    density: f64,
    /// Working directory (town files, private cluster).
    #[arg(long, default_value = "target/bench")]
    dir: PathBuf,
}

#[derive(Debug, Args)]
pub(crate) struct E2eBench {
    /// Town sizes to run, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "1000,10000")]
    buildings: Vec<usize>,
    /// Worker process counts to run, comma separated; the cores are shared among them.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    workers: Vec<usize>,
    /// LiDAR density, points per m2.
    #[arg(long, default_value_t = 8.0)]
    density: f64,
    /// Working directory (town files, private cluster).
    #[arg(long, default_value = "target/bench")]
    dir: PathBuf,
    /// How the points are imported (`import points --points-mode`).
    #[arg(long, value_enum, default_value_t = PointsModeArg::Stored)]
    points_mode: PointsModeArg,
}

pub(crate) const BENCH_DB: &str = "tetto_bench";

/// A child's wall time and peak resident memory.
pub(crate) struct Measured {
    elapsed: Duration,
    peak_rss_mb: f64,
}

/// Runs the `tetto` binary with `args` against `target`, sampling its peak memory.
fn run_tetto(args: &[&str], url: &str) -> anyhow::Result<Measured> {
    let exe = std::env::current_exe().context("finding the tetto binary")?;
    let start = Instant::now();
    let mut child = Command::new(exe)
        .args(args)
        .env("DATABASE_URL", url)
        .env("RUST_LOG", "warn")
        .stdout(std::process::Stdio::null())
        .spawn()
        .context("starting tetto")?;
    let status_path = format!("/proc/{}/status", child.id());
    let mut peak_kb = 0u64;
    let status = loop {
        if let Ok(text) = std::fs::read_to_string(&status_path) {
            if let Some(kb) = text
                .lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse::<u64>().ok())
            {
                peak_kb = peak_kb.max(kb);
            }
        }
        if let Some(s) = child.try_wait()? {
            break s;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    if !status.success() {
        bail!("tetto {} failed ({status})", args.join(" "));
    }
    Ok(Measured {
        elapsed: start.elapsed(),
        peak_rss_mb: peak_kb as f64 / 1024.0,
    })
}

/// CPU seconds spent so far, for the "where the time goes" profile of a phase.
#[derive(Debug, Clone, Copy)]
struct CpuClock {
    /// The whole machine: busy (not idle, not waiting for I/O) over all cores.
    machine_busy: f64,
    machine_idle: f64,
    /// This process's children that have been waited for (the tetto workers).
    children: f64,
}

/// USER_HZ: /proc reports CPU time in these ticks, fixed at 100 by the Linux ABI.
const TICKS_PER_S: f64 = 100.0;

/// A /proc/<pid>/stat line's command name, its own CPU seconds (utime + stime) and
/// those of its waited-for children (cutime + cstime).
fn proc_cpu(stat: &str) -> Option<(&str, f64, f64)> {
    let (head, rest) = stat.rsplit_once(')')?;
    let comm = head.split_once('(')?.1;
    // Fields after the command name start at field 3 (state): utime is 14, stime 15,
    // cutime 16, cstime 17.
    let f: Vec<&str> = rest.split_whitespace().collect();
    let field = |n: usize| -> Option<f64> { f.get(n - 3)?.parse().ok() };
    Some((
        comm,
        (field(14)? + field(15)?) / TICKS_PER_S,
        (field(16)? + field(17)?) / TICKS_PER_S,
    ))
}

impl CpuClock {
    /// Reads /proc; `None` where it is not Linux.
    fn now() -> Option<CpuClock> {
        let stat = std::fs::read_to_string("/proc/stat").ok()?;
        let cpu: Vec<f64> = stat
            .lines()
            .next()?
            .split_whitespace()
            .skip(1)
            .filter_map(|v| v.parse().ok())
            .collect();
        // user nice system idle iowait irq softirq steal ...
        let idle = cpu.get(3)? + cpu.get(4)?;
        let busy = cpu.iter().take(8).sum::<f64>() - idle;
        let me = std::fs::read_to_string("/proc/self/stat").ok()?;
        let (_, _, children) = proc_cpu(&me)?;
        Some(CpuClock {
            machine_busy: busy / TICKS_PER_S,
            machine_idle: idle / TICKS_PER_S,
            children,
        })
    }
}

/// CPU used by PostgreSQL (backends and background processes) while it runs: samples
/// every process named `postgres` on the machine every 50 ms, so a backend that exits
/// loses at most its last 50 ms (and a second server on the machine would count too).
struct PostgresCpu {
    stop: Arc<AtomicBool>,
    handle: std::thread::JoinHandle<f64>,
}

impl PostgresCpu {
    fn start() -> PostgresCpu {
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let handle = std::thread::spawn(move || {
            // pid -> (CPU when first seen, CPU when last seen)
            let mut seen: BTreeMap<u32, (f64, f64)> = BTreeMap::new();
            let mut first_pass = true;
            loop {
                let done = flag.load(Ordering::Relaxed);
                for entry in std::fs::read_dir("/proc").into_iter().flatten().flatten() {
                    let Some(pid) = entry.file_name().to_str().and_then(|n| n.parse().ok()) else {
                        continue;
                    };
                    let Ok(stat) = std::fs::read_to_string(entry.path().join("stat")) else {
                        continue;
                    };
                    if let Some(("postgres", cpu, _)) = proc_cpu(&stat) {
                        // A backend born during the phase counts from 0.
                        let base = if first_pass { cpu } else { 0.0 };
                        seen.entry(pid).or_insert((base, cpu)).1 = cpu;
                    }
                }
                first_pass = false;
                if done {
                    return seen.values().map(|(a, b)| b - a).sum();
                }
                std::thread::sleep(Duration::from_millis(50));
            }
        });
        PostgresCpu { stop, handle }
    }

    /// CPU seconds used since [`PostgresCpu::start`].
    fn finish(self) -> f64 {
        self.stop.store(true, Ordering::Relaxed);
        self.handle.join().unwrap_or(0.0)
    }
}

/// A fresh scratch database and its URL; the cluster, if one was started.
pub(crate) fn bench_database(
    global: &Global,
    dir: &Path,
) -> anyhow::Result<(DbTarget, String, Option<PrivateCluster>)> {
    if global.db_given() {
        let admin = global.target()?;
        let target = fresh_database(&admin, BENCH_DB)?;
        // The children need a URL: rebuild it from the given one with the new name.
        let given = global
            .db
            .clone()
            .or_else(|| std::env::var("DATABASE_URL").ok())
            .unwrap_or_default();
        if !given.starts_with("postgres") {
            bail!("bench needs --db as a postgres:// URL");
        }
        Ok((
            target,
            crate::db::connect::url_with_dbname(&given, BENCH_DB),
            None,
        ))
    } else {
        let cluster = PrivateCluster::start(&dir.join("pg"))
            .context("starting the private PostGIS cluster")?;
        let admin = DbTarget::parse(&cluster.url("postgres"))?;
        let target = fresh_database(&admin, BENCH_DB)?;
        Ok((target, cluster.url(BENCH_DB), Some(cluster)))
    }
}

pub(crate) fn town(dir: &Path, buildings: usize, density: f64) -> anyhow::Result<synth::TownFiles> {
    let params = TownParams {
        seed: 42,
        buildings,
        density_pts_m2: density,
        ..TownParams::default()
    };
    let t = Instant::now();
    let files = synth::write_town_streaming(&params, dir).context("generating the town")?;
    println!(
        "town: {buildings} buildings, {} points at {density} pts/m2, generated in {:.1} s",
        files.point_count,
        t.elapsed().as_secs_f64()
    );
    Ok(files)
}

/// Migrates the database at `url` and imports a town's footprints, DTM and points, as
/// child processes; returns each step's measurement, in that order.
pub(crate) fn import_town(
    files: &synth::TownFiles,
    url: &str,
    points_mode: PointsMode,
) -> anyhow::Result<Vec<(&'static str, Measured)>> {
    let migrate = run_tetto(&["db", "migrate", "--srid", "28992"], url)?;
    let footprints = path_str(&files.footprints);
    let footprints = run_tetto(
        &["import", "footprints", &footprints, "--ref-field", "ref"],
        url,
    )?;
    let mut dtm: Vec<String> = vec!["import".into(), "dtm".into()];
    dtm.extend(files.dtm.iter().map(|p| path_str(p)));
    let dtm = run_tetto(&dtm.iter().map(String::as_str).collect::<Vec<_>>(), url)?;
    let points = run_tetto(
        &[
            "import",
            "points",
            "--points-mode",
            points_mode.as_str(),
            &path_str(&files.points),
        ],
        url,
    )?;
    Ok(vec![
        ("migrate", migrate),
        ("footprints", footprints),
        ("dtm", dtm),
        ("points", points),
    ])
}

fn path_str(p: &Path) -> String {
    p.display().to_string()
}

pub(crate) fn run_import(global: &Global, args: ImportBench) -> anyhow::Result<ExitCode> {
    let files = town(
        &args.dir.join(format!("town-{}", args.buildings)),
        args.buildings,
        args.density,
    )?;
    let (_target, url, _cluster) = bench_database(global, &args.dir)?;
    let fp = path_str(&files.footprints);
    run_tetto(&["db", "migrate", "--srid", "28992"], &url)?;
    run_tetto(&["import", "footprints", &fp, "--ref-field", "ref"], &url)?;
    let laz = path_str(&files.points);
    let m = run_tetto(&["import", "points", &laz], &url)?;
    let secs = m.elapsed.as_secs_f64();
    println!(
        "import points: {} points over {} footprints in {:.2} s = {:.2} M points/s, peak RSS {:.0} MB",
        files.point_count,
        args.buildings,
        secs,
        files.point_count as f64 / secs / 1e6,
        m.peak_rss_mb
    );
    Ok(ExitCode::SUCCESS)
}

pub(crate) fn run_e2e(global: &Global, args: E2eBench) -> anyhow::Result<ExitCode> {
    let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
    println!("machine: {cores} cores");
    for &n in &args.buildings {
        let files = town(&args.dir.join(format!("town-{n}")), n, args.density)?;
        let (target, url, _cluster) = bench_database(global, &args.dir)?;
        let t = Instant::now();
        let points_mode = PointsMode::from(args.points_mode);
        let steps = import_town(&files, &url, points_mode)?;
        let import_secs = t.elapsed().as_secs_f64();
        let sizes = runtime()?.block_on(async {
            let client = target.connect().await?;
            anyhow::Ok(db_bench::table_sizes(&client).await?)
        })?;
        let mb = |name: &str| {
            sizes
                .iter()
                .filter(|r| r.name.starts_with(name))
                .map(|r| r.bytes)
                .sum::<i64>() as f64
                / 1e6
        };
        println!(
            "  points {}: tetto.footprint_points {:.1} MB, tetto.footprint_point_ref {:.2} MB (tables and indexes)",
            points_mode.as_str(),
            mb("footprint_points"),
            mb("footprint_point_ref"),
        );
        let detail: Vec<String> = steps
            .iter()
            .map(|(what, m)| {
                format!(
                    "{what} {:.1} s, {:.0} MB",
                    m.elapsed.as_secs_f64(),
                    m.peak_rss_mb
                )
            })
            .collect();
        println!(
            "  {n} buildings: import {import_secs:.1} s ({})",
            detail.join("; ")
        );
        for &k in &args.workers {
            let threads = (cores / k.max(1)).max(1).to_string();
            if k != args.workers[0] {
                requeue(&target)?;
            }
            let cpu_before = CpuClock::now();
            let pg_cpu = PostgresCpu::start();
            let t = Instant::now();
            let workers: Vec<_> = (0..k)
                .map(|_| {
                    let url = url.clone();
                    let threads = threads.clone();
                    std::thread::spawn(move || {
                        run_tetto(
                            &[
                                "work",
                                "--until-empty",
                                "--threads",
                                &threads,
                                "--batch",
                                "32",
                            ],
                            &url,
                        )
                    })
                })
                .collect();
            let mut peaks = Vec::new();
            for w in workers {
                let m = w
                    .join()
                    .map_err(|_| anyhow::anyhow!("worker thread panicked"))??;
                peaks.push(m.peak_rss_mb);
            }
            let secs = t.elapsed().as_secs_f64();
            let cpu_after = CpuClock::now();
            let postgres_s = pg_cpu.finish();
            let (done, recon_s) = done_and_recon_seconds(&target)?;
            println!(
                "    {k} worker(s) x {threads} threads: {done} buildings in {secs:.1} s = {:.0} buildings/s (end to end with import: {:.0}/s); peak RSS per worker {} MB",
                done as f64 / secs,
                done as f64 / (secs + import_secs),
                peaks.iter().map(|p| format!("{p:.0}")).collect::<Vec<_>>().join("/"),
            );
            if let (Some(a), Some(b)) = (cpu_before, cpu_after) {
                print_profile(&a, &b, postgres_s, recon_s, done, cores);
            }
        }
        // The results as 3D Tiles (issue 15's figure): what a viewer gets of the town.
        let tiles = args.dir.join(format!("town-{n}-3dtiles"));
        let m = run_tetto(&["export", "3dtiles", &path_str(&tiles)], &url)?;
        let (done, _) = done_and_recon_seconds(&target)?;
        println!(
            "    export 3dtiles: {done} buildings in {:.1} s = {:.0} buildings/s; peak RSS {:.0} MB",
            m.elapsed.as_secs_f64(),
            done as f64 / m.elapsed.as_secs_f64().max(1e-9),
            m.peak_rss_mb
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// Where the cores' time went during a work phase, in core-seconds, shares of the
/// phase's core time (wall time x cores) and milliseconds per building.
fn print_profile(
    before: &CpuClock,
    after: &CpuClock,
    postgres_s: f64,
    recon_wall_s: f64,
    done: i64,
    cores: usize,
) {
    let busy = after.machine_busy - before.machine_busy;
    let total = busy + (after.machine_idle - before.machine_idle);
    let workers = after.children - before.children;
    let rows = [
        ("tetto worker processes", workers),
        ("PostgreSQL (claim, load, store, WAL)", postgres_s),
        (
            "anything else on the machine",
            (busy - workers - postgres_s).max(0.0),
        ),
        ("idle", total - busy),
    ];
    let per = |s: f64| 1000.0 * s / (done.max(1) as f64);
    println!("      where the time goes ({cores} cores, {total:.1} core-s):");
    for (what, s) in rows {
        println!(
            "        {what:<38} {s:>6.1} core-s {:>5.1}% {:>6.2} ms/building",
            100.0 * s / total.max(1e-9),
            per(s)
        );
    }
    println!(
        "        (reconstruction wall time, summed over buildings: {recon_wall_s:.1} s, {:.2} ms/building)",
        per(recon_wall_s)
    );
}

fn requeue(target: &DbTarget) -> anyhow::Result<()> {
    runtime()?.block_on(async {
        let client = target.connect().await?;
        queue::reprocess(&client, &Selection::All, None)
            .await
            .context("requeueing")?;
        anyhow::Ok(())
    })
}

/// Done jobs and the summed reconstruction time of the stored buildings.
fn done_and_recon_seconds(target: &DbTarget) -> anyhow::Result<(i64, f64)> {
    runtime()?.block_on(async {
        let client = target.connect().await?;
        anyhow::Ok(db_bench::done_and_recon_seconds(&client).await?)
    })
}
