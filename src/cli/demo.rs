//! `tetto demo`: the whole mission on an embedded default. Without a database given it
//! starts a private PostGIS cluster, generates a small town with exact truth, imports
//! it, reconstructs every building and prints a summary and where to look.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

use anyhow::Context;
use clap::Args;

use super::{import, qgis, runtime, Global};
use crate::db::cluster::PrivateCluster;
use crate::db::scratch;
use crate::db::DbTarget;
use crate::import::{DtmConfig, FootprintConfig, PointConfig};
use crate::synth::{self, TownParams};
use crate::worker::{self, Lod22, WorkConfig};

#[derive(Debug, Args)]
pub(crate) struct DemoArgs {
    /// Directory for the generated town, the private cluster and the outputs.
    #[arg(long, default_value = "tetto-demo")]
    dir: PathBuf,
    /// Buildings in the town.
    #[arg(long, default_value_t = 120)]
    buildings: usize,
    /// Seed of the town generator (same seed, same town).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// LiDAR density, points per m2.
    #[arg(long, default_value_t = 8.0)]
    density: f64,
}

const DEMO_DB: &str = "tetto_demo";

/// Drops and creates database `name` on the server of `admin` (a superuser): a fresh
/// database each run, so running again is safe and gives the same result.
pub(crate) fn fresh_database(admin: &DbTarget, name: &str) -> anyhow::Result<DbTarget> {
    runtime()?.block_on(async {
        let client = admin.connect().await?;
        scratch::database_drop(&client, name).await?;
        scratch::database_create(&client, name).await?;
        anyhow::Ok(())
    })?;
    Ok(admin.with_dbname(name))
}

pub(crate) fn run(global: &Global, args: DemoArgs) -> anyhow::Result<ExitCode> {
    let started = Instant::now();
    std::fs::create_dir_all(&args.dir)
        .with_context(|| format!("creating {}", args.dir.display()))?;
    let (target, cluster) = if global.db_given() {
        (global.target()?, None)
    } else {
        let cluster = PrivateCluster::start(&args.dir.join("pg"))
            .context("starting the private PostGIS cluster")?;
        let admin = DbTarget::parse(&cluster.url("postgres"))?;
        (fresh_database(&admin, DEMO_DB)?, Some(cluster))
    };
    println!("tetto demo: database {target}");

    let town_dir = args.dir.join("town");
    let params = TownParams {
        seed: args.seed,
        buildings: args.buildings,
        density_pts_m2: args.density,
        ..TownParams::default()
    };
    let t = Instant::now();
    let town = synth::generate_town(&params);
    let files = synth::write_town(&town, &town_dir).context("writing the generated town")?;
    println!(
        "generated {} buildings, {} points, a {}x{} DTM in {:.1} s ({})",
        town.buildings.len(),
        files.point_count,
        town.dtm.width,
        town.dtm.height,
        t.elapsed().as_secs_f64(),
        town_dir.display()
    );

    let rt = runtime()?;
    let summary = rt.block_on(async {
        let mut client = target.connect().await?;
        crate::db::migrate::migrate(&mut client, Some(town.epsg as i32)).await?;
        import::import_footprints(
            &target,
            FootprintConfig {
                ref_field: Some("ref".into()),
                ..FootprintConfig::new(&files.footprints)
            },
        )
        .await?;
        import::import_dtm(&target, DtmConfig::new(files.dtm.clone())).await?;
        import::import_points(
            &target,
            PointConfig {
                jobs: 1,
                ..PointConfig::new(vec![files.points.clone()])
            },
        )
        .await?;
        let t = Instant::now();
        let cfg = WorkConfig {
            until_empty: true,
            ..WorkConfig::default()
        };
        let report = worker::run(
            target.clone(),
            cfg,
            Arc::new(Lod22),
            worker::Shutdown::never(),
        )
        .await?;
        let work_secs = t.elapsed().as_secs_f64();
        println!(
            "reconstructed {} buildings in {:.1} s ({:.0} buildings/s), {} failed",
            report.stored,
            work_secs,
            report.stored as f64 / work_secs.max(1e-9),
            report.failed
        );
        qgis::write_project(
            &target,
            &args.dir.join("tetto.qgs"),
            Some("tetto demo".into()),
        )
        .await?;
        anyhow::Ok(crate::db::report::summary(&client).await?)
    })?;

    let pct = |n: i64| 100.0 * n as f64 / summary.buildings.max(1) as f64;
    println!();
    println!("summary");
    println!("  footprints        {}", summary.footprints);
    println!(
        "  buildings         {} (LoD2.2 {}, LoD1.3 {}, LoD1.2 {}), {} failed",
        summary.buildings, summary.lod22, summary.lod13, summary.lod12, summary.failed
    );
    println!(
        "  valid solids      {} ({:.0}%)",
        summary.valid,
        pct(summary.valid)
    );
    if let (Some(p50), Some(p90)) = (summary.rmse_p50, summary.rmse_p90) {
        println!("  RMSE points-model median {p50:.3} m, p90 {p90:.3} m");
    }
    if summary.typed > 0 {
        println!(
            "  roof type right   {} of {} ({:.0}%)",
            summary.typed_right,
            summary.typed,
            100.0 * summary.typed_right as f64 / summary.typed as f64
        );
    }
    println!(
        "  total time        {:.1} s",
        started.elapsed().as_secs_f64()
    );
    println!();
    println!("where to look");
    println!(
        "  QGIS project      {}",
        args.dir.join("tetto.qgs").display()
    );
    println!("  tables            tetto.building, tetto.surface, tetto.roof_solar in {target}");
    let view = match &cluster {
        Some(c) => format!("tetto view --db '{}'", c.url(DEMO_DB)),
        None => "tetto view (same database)".to_string(),
    };
    println!("  in a browser      {view}, then http://127.0.0.1:8080/");
    if let Some(c) = &cluster {
        println!("  psql              psql {}", c.url(DEMO_DB));
        println!("  stop the cluster  {}", c.stop_command());
    }
    Ok(ExitCode::SUCCESS)
}
