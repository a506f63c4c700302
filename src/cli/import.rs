//! `tetto import footprints|points|dtm`: user files into PostGIS. The flags become
//! [`crate::import`] configs; the reports become lines on stdout.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Instant;

use clap::{Args, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};

use super::{runtime, Global};
use crate::db::import::InvalidPolicy;
use crate::db::DbTarget;
use crate::import::{
    self, DtmConfig, DtmSource, DtmStored, FootprintConfig, PointConfig, PointProgress, PointsMode,
};

#[derive(Debug, Subcommand)]
pub(crate) enum ImportCommand {
    /// Import building footprints from GeoJSON or GeoPackage.
    ///
    /// Footprints are matched by ref: new refs are inserted, changed geometries
    /// updated and queued again, unchanged ones left alone. A file lands whole or not
    /// at all.
    Footprints(FootprintArgs),
    /// Import LAS/LAZ points, stored per footprint (or, with --points-mode reference,
    /// left in the files with where each footprint's are).
    ///
    /// Points within --buffer of a footprint are kept with it. Re-importing a file
    /// replaces its points; the footprints concerned are queued again.
    ///
    /// A directory or a --tile-index is a tile set: tiles away from every footprint are
    /// not read, and tiles already imported unchanged are skipped (--force reimports).
    Points(PointArgs),
    /// Import a DTM from GeoTIFF files, or build one from LiDAR ground points.
    ///
    /// Tiles are stored as raster2pgsql stores them (one row per tile in tetto.dtm,
    /// with the file name). Re-importing a file replaces its tiles; the footprints under
    /// them are queued again.
    Dtm(DtmArgs),
}

#[derive(Debug, Args)]
pub(crate) struct DtmArgs {
    /// GeoTIFF files (float32/64, int16, uint16; none, DEFLATE or LZW), or with
    /// --from-points, LAS/LAZ files.
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Build the DTM from ground-class points (a TIN, rasterised); clouds without a
    /// ground class are filtered first (progressive morphological filter).
    #[arg(long)]
    from_points: bool,
    /// Cell size of a DTM built from points, metres.
    #[arg(long, default_value_t = 0.5, value_parser = parse_cell)]
    cell: f64,
    /// EPSG code for files without one.
    #[arg(long)]
    srid: Option<i32>,
    /// Tile size in cells, like raster2pgsql -t.
    #[arg(long, default_value = "256x256", value_parser = parse_tile)]
    tile: (usize, usize),
}

fn parse_cell(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(c) if c.is_finite() && c > 0.0 && c <= 100.0 => Ok(c),
        _ => Err(format!(
            "'{s}': a cell size in metres, above 0 and at most 100"
        )),
    }
}

fn parse_jobs(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(n) if (1..=64).contains(&n) => Ok(n),
        _ => Err(format!("'{s}': files at once, 1 to 64")),
    }
}

fn parse_tile(s: &str) -> Result<(usize, usize), String> {
    let (w, h) = s
        .split_once('x')
        .ok_or_else(|| format!("'{s}': expected WIDTHxHEIGHT, e.g. 256x256"))?;
    let w: usize = w.trim().parse().map_err(|_| format!("'{s}': bad width"))?;
    let h: usize = h.trim().parse().map_err(|_| format!("'{s}': bad height"))?;
    if w == 0 || h == 0 || w > 10_000 || h > 10_000 {
        return Err(format!("'{s}': tile sides must be 1-10000 cells"));
    }
    Ok((w, h))
}

#[derive(Debug, Args)]
pub(crate) struct FootprintArgs {
    /// GeoJSON (.geojson, .json) or GeoPackage (.gpkg) file.
    file: PathBuf,
    /// Property or column holding the source identifier (default: the feature id).
    #[arg(long, value_name = "NAME")]
    ref_field: Option<String>,
    /// Give features without a ref `<file stem>/<index>` (stable only while the file
    /// does not change).
    #[arg(long, conflicts_with = "ref_field")]
    index_as_ref: bool,
    /// GeoPackage layer (default: the first features table).
    #[arg(long)]
    layer: Option<String>,
    /// EPSG code of a file that does not say (GeoJSON without `crs` is EPSG:4326).
    #[arg(long)]
    srid: Option<i32>,
    /// Transform from the file's CRS to the database's (ST_Transform).
    #[arg(long)]
    reproject: bool,
    /// Repair invalid footprints with ST_MakeValid (each one is reported).
    #[arg(long, conflicts_with = "skip_invalid")]
    repair: bool,
    /// Leave invalid footprints out (each one is reported).
    #[arg(long)]
    skip_invalid: bool,
}

#[derive(Debug, Args)]
pub(crate) struct PointArgs {
    /// LAS or LAZ files (LAS 1.2-1.4, point formats 0-10), each read and imported; or
    /// directories, searched recursively for *.las and *.laz as a tile set.
    #[arg(required_unless_present = "tile_index")]
    files: Vec<PathBuf>,
    /// GeoJSON or GeoPackage of tile extents with each tile's file path: only the tiles
    /// touching footprints are opened (e.g. a `pdal tindex` or `gdaltindex` output).
    #[arg(long, value_name = "FILE")]
    tile_index: Option<PathBuf>,
    /// The tile index's property or column holding the file path; relative paths are
    /// relative to the index's directory.
    #[arg(long, value_name = "NAME", default_value = import::DEFAULT_TILE_PATH_FIELD, requires = "tile_index")]
    tile_path_field: String,
    /// Import the files of a tile set even when they were imported unchanged.
    #[arg(long)]
    force: bool,
    /// EPSG code for files without a CRS record.
    #[arg(long)]
    srid: Option<i32>,
    /// Distance around a footprint within which points are kept (walls, eaves), metres.
    #[arg(long, default_value_t = 0.5)]
    buffer: f64,
    /// Files imported at once.
    #[arg(long, default_value_t = 2, value_parser = parse_jobs)]
    jobs: usize,
    /// Also build the DTM from the files' ground points, as `import dtm --from-points`
    /// does, reading each file once for both. The DTM is one raster of every file
    /// read, so a tile set is read whole (as with --force); clouds without a ground
    /// class are read a second time, for the ground filter.
    #[arg(long)]
    dtm: bool,
    /// Cell size of that DTM, metres.
    #[arg(long, default_value_t = 0.5, value_parser = parse_cell, requires = "dtm")]
    dtm_cell: f64,
    /// `stored` packs each footprint's points into the database (14 bytes a point);
    /// `reference` leaves them in the files and stores only which chunks of which file
    /// hold them. Workers then read those chunks from the files, which must stay at
    /// their paths, unchanged, and be seen by every worker (a shared filesystem).
    #[arg(long, value_enum, default_value_t = PointsModeArg::Stored)]
    points_mode: PointsModeArg,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum PointsModeArg {
    Stored,
    Reference,
}

impl From<PointsModeArg> for PointsMode {
    fn from(m: PointsModeArg) -> PointsMode {
        match m {
            PointsModeArg::Stored => PointsMode::Stored,
            PointsModeArg::Reference => PointsMode::Reference,
        }
    }
}

pub(crate) fn run(global: &Global, cmd: ImportCommand) -> anyhow::Result<ExitCode> {
    let target = global.target()?;
    let rt = runtime()?;
    match cmd {
        ImportCommand::Footprints(args) => rt.block_on(import_footprints(&target, args.into())),
        ImportCommand::Points(args) => rt.block_on(import_points(&target, args.into())),
        ImportCommand::Dtm(args) => rt.block_on(import_dtm(&target, args.into())),
    }
}

impl From<FootprintArgs> for FootprintConfig {
    fn from(a: FootprintArgs) -> FootprintConfig {
        FootprintConfig {
            file: a.file,
            ref_field: a.ref_field,
            index_as_ref: a.index_as_ref,
            layer: a.layer,
            srid: a.srid,
            reproject: a.reproject,
            invalid: if a.repair {
                InvalidPolicy::Repair
            } else if a.skip_invalid {
                InvalidPolicy::Skip
            } else {
                InvalidPolicy::Reject
            },
        }
    }
}

impl From<PointArgs> for PointConfig {
    fn from(a: PointArgs) -> PointConfig {
        PointConfig {
            files: a.files,
            tile_index: a.tile_index,
            tile_path_field: a.tile_path_field,
            force: a.force,
            srid: a.srid,
            buffer_m: a.buffer,
            jobs: a.jobs,
            dtm: a.dtm.then_some(import::PointDtm {
                cell_m: a.dtm_cell,
                tile: DTM_TILE,
            }),
            mode: a.points_mode.into(),
        }
    }
}

impl From<DtmArgs> for DtmConfig {
    fn from(a: DtmArgs) -> DtmConfig {
        DtmConfig {
            files: a.files,
            source: if a.from_points {
                DtmSource::Points { cell_m: a.cell }
            } else {
                DtmSource::GeoTiff
            },
            srid: a.srid,
            tile: a.tile,
        }
    }
}

/// Runs the import and prints what it did (also for `tetto demo`).
pub(crate) async fn import_footprints(
    target: &DbTarget,
    cfg: FootprintConfig,
) -> anyhow::Result<ExitCode> {
    let file = cfg.file.display().to_string();
    let report = import::footprints(target, &cfg).await?;
    let s = &report.stored;
    for n in &s.repaired {
        println!(
            "{file}: feature {} ('{}') repaired: {}",
            n.index, n.reference, n.reason
        );
    }
    for n in &s.skipped {
        println!(
            "{file}: feature {} ('{}') skipped: {}",
            n.index, n.reference, n.reason
        );
    }
    println!(
        "{file}: {} footprints: {} new, {} updated, {} unchanged{}{}",
        report.features,
        s.inserted,
        s.updated,
        s.unchanged,
        if s.repaired.is_empty() {
            String::new()
        } else {
            format!(", {} repaired", s.repaired.len())
        },
        if s.skipped.is_empty() {
            String::new()
        } else {
            format!(", {} skipped", s.skipped.len())
        },
    );
    Ok(ExitCode::SUCCESS)
}

/// The point import's progress on stderr: files done of all, points, points per
/// second and the time left (by points).
struct Bar {
    bar: ProgressBar,
    files: AtomicUsize,
    done: AtomicUsize,
}

impl Bar {
    fn show_files(&self) {
        let (done, files) = (
            self.done.load(Ordering::Relaxed),
            self.files.load(Ordering::Relaxed),
        );
        self.bar.set_prefix(format!("{done}/{files}"));
    }
}

impl PointProgress for Bar {
    fn total(&self, points: u64) {
        self.bar.set_length(points);
    }
    fn read(&self, points: u64) {
        self.bar.inc(points);
    }
    fn files(&self, files: usize) {
        self.files.store(files, Ordering::Relaxed);
        self.show_files();
    }
    fn file_done(&self, _file: &std::path::Path) {
        self.done.fetch_add(1, Ordering::Relaxed);
        self.show_files();
    }
}

/// Runs the import and prints what it did (also for `tetto demo`).
pub(crate) async fn import_points(target: &DbTarget, cfg: PointConfig) -> anyhow::Result<ExitCode> {
    let started = Instant::now();
    let bar = ProgressBar::new(0);
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} files {prefix} points {human_pos}/{human_len} {rate} eta {eta} {msg}",
        )
        .map(|style| {
            // indicatif's {per_sec} prints four decimals of points per second.
            style.with_key(
                "rate",
                |state: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                    let _ = write!(w, "{:.2} M points/s", state.per_sec() / 1e6);
                },
            )
        })
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let progress = Arc::new(Bar {
        bar: bar.clone(),
        files: AtomicUsize::new(0),
        done: AtomicUsize::new(0),
    });
    let summary = import::points(target, &cfg, progress).await;
    bar.finish_and_clear();
    let summary = summary?;
    let reports = &summary.files;
    let kept_as = match cfg.mode {
        PointsMode::Stored => "stored",
        PointsMode::Reference => "referenced in the file",
    };
    let (mut read, mut kept) = (0, 0);
    for r in reports {
        read += r.read;
        kept += r.kept;
        if r.read == 0 {
            println!("{}: the file holds no points; nothing imported", r.file);
        } else {
            println!(
                "{}: {} points read, {} {kept_as} for {} footprints",
                r.file, r.read, r.kept, r.footprints
            );
        }
    }
    // Only a tile set (a directory or an index) skips files: a run over named files
    // prints what it always did.
    let tile_set = cfg.tile_index.is_some() || cfg.files.iter().any(|f| f.is_dir());
    if tile_set {
        println!("{} of {} files opened", summary.opened, summary.listed);
    }
    if !summary.skipped_outside.is_empty() {
        println!(
            "{} files away from every footprint (+ {} m), not read",
            summary.skipped_outside.len(),
            cfg.buffer_m
        );
    }
    if !summary.skipped_done.is_empty() {
        println!(
            "{} files already imported, skipped (--force imports them again)",
            summary.skipped_done.len()
        );
    }
    if summary.changed_since > 0 {
        println!(
            "{} footprints were added or changed inside skipped files since their import: they have none of those files' points; --force gives them theirs",
            summary.changed_since
        );
    }
    if let Some(d) = &summary.dtm {
        print_dtm(d, DTM_TILE);
    }
    let secs = started.elapsed().as_secs_f64();
    println!(
        "{} files: {read} points read, {kept} {kept_as}, {:.1} s ({:.2} M points/s)",
        reports.len(),
        secs,
        read as f64 / secs.max(1e-9) / 1e6
    );
    Ok(ExitCode::SUCCESS)
}

/// Runs the import and prints what it did (also for `tetto demo`).
pub(crate) async fn import_dtm(target: &DbTarget, cfg: DtmConfig) -> anyhow::Result<ExitCode> {
    let tile = cfg.tile;
    import::dtm(target, &cfg, |s: &DtmStored| print_dtm(s, tile)).await?;
    Ok(ExitCode::SUCCESS)
}

/// The tiles of a DTM `import points --dtm` builds: `import dtm`'s default.
const DTM_TILE: (usize, usize) = (256, 256);

fn print_dtm(s: &DtmStored, (tw, th): (usize, usize)) {
    if let Some(g) = &s.from_points {
        let how = if g.classified {
            "classified by the ground filter"
        } else {
            "class 2"
        };
        println!(
            "{}: {} ground points ({how}) -> {}x{} cells of {} m",
            s.name, g.ground_points, g.width, g.height, g.cell_m
        );
    }
    println!(
        "{}: {} tiles of {tw}x{th} cells stored in tetto.dtm",
        s.name, s.tiles
    );
}
