//! `tetto detect footprints`: flags into an [`import::DetectConfig`], the report into
//! lines on stdout.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

use clap::{Args, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};

use super::{runtime, Global};
use crate::detect::change::{ChangeKind, DetectMode};
use crate::detect::DetectParams;
use crate::import::{self, DetectConfig, DetectProgress, DetectReport};

#[derive(Debug, Subcommand)]
pub(crate) enum DetectCommand {
    /// Detect buildings in LAS/LAZ points and write them as footprints (source
    /// 'lidar'), queued like any other.
    ///
    /// The building returns are the files' class 6; files without it (or all, with
    /// --own-classes) are classified by tetto first. The clouds are read together. Each run also records every outline it traced
    /// (tetto.footprint_detected, scored by `tetto eval footprints`) and where the
    /// register and the points disagree (tetto.footprint_change: new, demolished,
    /// rebuilt), replacing what an earlier run saw over the same area. A run is one
    /// transaction; running it again on the same points changes nothing.
    Footprints(FootprintArgs),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Mode {
    /// Add the buildings no imported footprint covers by more than half.
    AddMissing,
    /// Replace every footprint lying wholly in the scanned area by the detected ones.
    Replace,
    /// Write nothing; print what would change.
    Report,
}

#[derive(Debug, Args)]
pub(crate) struct FootprintArgs {
    /// LAS or LAZ files (LAS 1.2-1.4), read together.
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Only buildings whose centroid lies in this box, in the database's CRS.
    #[arg(long, value_name = "XMIN,YMIN,XMAX,YMAX", value_parser = super::parse_bbox, allow_hyphen_values = true)]
    bbox: Option<[f64; 4]>,
    /// Smallest building kept, m2.
    #[arg(long, default_value_t = 10.0, value_parser = positive_area)]
    min_area: f64,
    /// What to do with the register.
    #[arg(long, value_enum, default_value_t = Mode::AddMissing)]
    mode: Mode,
    /// EPSG code for files without a CRS record.
    #[arg(long)]
    srid: Option<i32>,
    /// Ignore the files' classes and find ground, buildings and vegetation with
    /// tetto's own classification (as for files without a building class, which get
    /// it anyway).
    #[arg(long)]
    own_classes: bool,
}

fn positive_area(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("'{s}': a building area in m2, above 0")),
    }
}

pub(crate) fn run(global: &Global, cmd: DetectCommand) -> anyhow::Result<ExitCode> {
    let DetectCommand::Footprints(args) = cmd;
    let target = global.target()?;
    let cfg = DetectConfig {
        files: args.files,
        bbox: args.bbox,
        srid: args.srid,
        mode: match args.mode {
            Mode::AddMissing => DetectMode::AddMissing,
            Mode::Replace => DetectMode::Replace,
            Mode::Report => DetectMode::Report,
        },
        params: DetectParams {
            min_area_m2: args.min_area,
            ..DetectParams::default()
        },
        own_classes: args.own_classes,
    };
    let started = Instant::now();
    let bar = ProgressBar::new(0);
    bar.set_style(
        ProgressStyle::with_template("{spinner} points {human_pos}/{human_len} eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let progress = Arc::new(Bar(bar.clone()));
    let report = runtime()?.block_on(import::detect(&target, &cfg, progress));
    bar.finish_and_clear();
    print_report(&report?, cfg.mode, started.elapsed().as_secs_f64());
    Ok(ExitCode::SUCCESS)
}

struct Bar(ProgressBar);

impl DetectProgress for Bar {
    fn total(&self, points: u64) {
        self.0.set_length(points);
    }
    fn read(&self, points: u64) {
        self.0.inc(points);
    }
}

fn print_report(r: &DetectReport, mode: DetectMode, secs: f64) {
    println!(
        "{} points read ({} building returns, spacing {:.2} m): {} buildings detected, {:.1} s ({:.2} M points/s)",
        r.points_read,
        r.building_points,
        r.spacing_m,
        r.detected,
        secs,
        r.points_read as f64 / secs.max(1e-9) / 1e6
    );
    if let Some(c) = &r.classified {
        println!(
            "no building class used: tetto's own classification found {} ground, {} building and {} vegetation returns",
            c.ground, c.building, c.vegetation
        );
    }
    if !r.ground {
        println!(
            "no ground returns (a cloud of the buildings alone): buildings are not split where their heights step"
        );
    }
    let count = |k: ChangeKind| r.changes.iter().filter(|c| c.kind == k).count();
    println!(
        "against the register: {} new, {} demolished (no building return inside), {} rebuilt (outline more than 1 m off)",
        count(ChangeKind::New),
        count(ChangeKind::Demolished),
        count(ChangeKind::Rebuilt)
    );
    match (&r.stored, mode) {
        (None, _) | (_, DetectMode::Report) => {
            println!(
                "report only, nothing written: --mode add-missing would add {} footprints",
                r.to_write
            );
            for c in &r.changes {
                let rmse = c
                    .outline_rmse_m
                    .map_or(String::new(), |e| format!(", outline {e:.2} m off"));
                println!(
                    "  {:<10} {} at {:.1} {:.1}: {:.0} m2, {} building returns{rmse}",
                    c.kind.as_str(),
                    c.reference,
                    c.at.0,
                    c.at.1,
                    c.area_m2,
                    c.building_points
                );
            }
        }
        (Some(s), _) => println!(
            "footprints: {} new, {} updated, {} unchanged, {} deleted; the changes are in tetto.footprint_change",
            s.inserted, s.updated, s.unchanged, s.deleted
        ),
    }
}
