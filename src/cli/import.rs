//! `tetto import footprints|points|dtm`: user files into PostGIS.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{bail, Context};
use clap::{Args, Subcommand};
use futures_util::{stream, StreamExt, TryStreamExt};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

use super::{runtime, Global};
use crate::db::import::{self, FootprintRecord, InvalidPolicy};
use crate::db::points::{PackedChunk, PointBinner};
use crate::db::DbTarget;
use crate::geom::footprint_index::FootprintIndex;
use crate::geom::{wkb, LidarPoint};
use crate::io;

#[derive(Debug, Subcommand)]
pub(crate) enum ImportCommand {
    /// Import building footprints from GeoJSON or GeoPackage.
    ///
    /// Footprints are matched by ref: new refs are inserted, changed geometries
    /// updated and queued again, unchanged ones left alone. A file lands whole or not
    /// at all.
    Footprints(FootprintArgs),
    /// Import LAS/LAZ points, stored per footprint.
    ///
    /// Points within --buffer of a footprint are kept with it. Re-importing a file
    /// replaces its points; the footprints concerned are queued again.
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
    pub(crate) files: Vec<PathBuf>,
    /// Build the DTM from ground-class points (a TIN, rasterised); clouds without a
    /// ground class are filtered first (progressive morphological filter).
    #[arg(long)]
    pub(crate) from_points: bool,
    /// Cell size of a DTM built from points, metres.
    #[arg(long, default_value_t = 0.5)]
    pub(crate) cell: f64,
    /// EPSG code for files without one.
    #[arg(long)]
    pub(crate) srid: Option<i32>,
    /// Tile size in cells, like raster2pgsql -t.
    #[arg(long, default_value = "256x256", value_parser = parse_tile)]
    pub(crate) tile: (usize, usize),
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
    pub(crate) file: PathBuf,
    /// Property or column holding the source identifier (default: the feature id).
    #[arg(long, value_name = "NAME")]
    pub(crate) ref_field: Option<String>,
    /// Give features without a ref `<file stem>/<index>` (stable only while the file
    /// does not change).
    #[arg(long, conflicts_with = "ref_field")]
    pub(crate) index_as_ref: bool,
    /// GeoPackage layer (default: the first features table).
    #[arg(long)]
    pub(crate) layer: Option<String>,
    /// EPSG code of a file that does not say (GeoJSON without `crs` is EPSG:4326).
    #[arg(long)]
    pub(crate) srid: Option<i32>,
    /// Transform from the file's CRS to the database's (ST_Transform).
    #[arg(long)]
    pub(crate) reproject: bool,
    /// Repair invalid footprints with ST_MakeValid (each one is reported).
    #[arg(long, conflicts_with = "skip_invalid")]
    pub(crate) repair: bool,
    /// Leave invalid footprints out (each one is reported).
    #[arg(long)]
    pub(crate) skip_invalid: bool,
}

#[derive(Debug, Args)]
pub(crate) struct PointArgs {
    /// LAS or LAZ files (LAS 1.2-1.4, point formats 0-10).
    #[arg(required = true)]
    pub(crate) files: Vec<PathBuf>,
    /// EPSG code for files without a CRS record.
    #[arg(long)]
    pub(crate) srid: Option<i32>,
    /// Distance around a footprint within which points are kept (walls, eaves), metres.
    #[arg(long, default_value_t = 0.5)]
    pub(crate) buffer: f64,
    /// Files imported at once.
    #[arg(long, default_value_t = 2)]
    pub(crate) jobs: usize,
}

pub(crate) fn run(global: &Global, cmd: ImportCommand) -> anyhow::Result<ExitCode> {
    let target = global.target()?;
    let rt = runtime()?;
    match cmd {
        ImportCommand::Footprints(args) => rt.block_on(import_footprints(&target, args)),
        ImportCommand::Points(args) => rt.block_on(import_points(&target, args)),
        ImportCommand::Dtm(args) => rt.block_on(import_dtm(&target, args)),
    }
}

pub(crate) async fn import_footprints(
    target: &DbTarget,
    args: FootprintArgs,
) -> anyhow::Result<ExitCode> {
    let file = args.file.display().to_string();
    let opts = io::footprints::ReadOptions {
        ref_field: args.ref_field.clone(),
        layer: args.layer.clone(),
        index_as_ref: args.index_as_ref,
    };
    let path = args.file.clone();
    let read = tokio::task::spawn_blocking(move || io::footprints::read(&path, &opts))
        .await
        .context("reading footprints")??;
    let file_srid = match (args.srid, read.epsg) {
        (Some(s), _) => s,
        (None, Some(e)) => e as i32,
        (None, None) => bail!("{file}: the file does not say its CRS; pass --srid N"),
    };
    let records: Vec<FootprintRecord> = read
        .features
        .iter()
        .map(|f| FootprintRecord {
            index: f.index,
            reference: f.reference.clone(),
            wkb: wkb::multipolygon_to_ewkb(&f.geom, None),
            attrs: serde_json::Value::Object(f.attrs.clone()),
        })
        .collect();
    let policy = if args.repair {
        InvalidPolicy::Repair
    } else if args.skip_invalid {
        InvalidPolicy::Skip
    } else {
        InvalidPolicy::Reject
    };
    let mut client = target.connect().await?;
    let report =
        import::import_footprints(&mut client, &records, file_srid, args.reproject, policy)
            .await
            .with_context(|| file.clone())?;
    for n in &report.repaired {
        println!(
            "{file}: feature {} ('{}') repaired: {}",
            n.index, n.reference, n.reason
        );
    }
    for n in &report.skipped {
        println!(
            "{file}: feature {} ('{}') skipped: {}",
            n.index, n.reference, n.reason
        );
    }
    println!(
        "{file}: {} footprints: {} new, {} updated, {} unchanged{}{}",
        records.len(),
        report.inserted,
        report.updated,
        report.unchanged,
        if report.repaired.is_empty() {
            String::new()
        } else {
            format!(", {} repaired", report.repaired.len())
        },
        if report.skipped.is_empty() {
            String::new()
        } else {
            format!(", {} skipped", report.skipped.len())
        },
    );
    Ok(ExitCode::SUCCESS)
}

/// What one point file import did.
struct PointFileReport {
    file: String,
    read: u64,
    kept: u64,
    footprints: usize,
}

pub(crate) async fn import_points(target: &DbTarget, args: PointArgs) -> anyhow::Result<ExitCode> {
    let started = Instant::now();
    let db_srid = {
        let client = target.connect().await?;
        import::database_srid(&client).await?
    };
    // Open every file first: a bad header fails the command before anything is written.
    let mut sources = Vec::new();
    for path in &args.files {
        let src = io::las::open(path)?;
        check_crs(&src, args.srid, db_srid)?;
        sources.push(src);
    }
    let total: u64 = sources.iter().map(|s| s.point_count).sum();
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} points {human_pos}/{human_len} {per_sec} eta {eta} {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let buffer = args.buffer;
    let reports: Vec<PointFileReport> = stream::iter(sources)
        .map(|src| import_point_file(target, src, buffer, bar.clone()))
        .buffer_unordered(args.jobs.max(1))
        .try_collect()
        .await?;
    bar.finish_and_clear();
    let (mut read, mut kept) = (0, 0);
    for r in &reports {
        read += r.read;
        kept += r.kept;
        if r.read == 0 {
            println!("{}: the file holds no points; nothing imported", r.file);
        } else {
            println!(
                "{}: {} points read, {} stored for {} footprints",
                r.file, r.read, r.kept, r.footprints
            );
        }
    }
    let secs = started.elapsed().as_secs_f64();
    println!(
        "{} files: {read} points read, {kept} stored, {:.1} s ({:.2} M points/s)",
        reports.len(),
        secs,
        read as f64 / secs.max(1e-9) / 1e6
    );
    Ok(ExitCode::SUCCESS)
}

/// The file's CRS must be the database's; `--srid` speaks for files without one. Files
/// in feet are refused whatever is said: tetto's heights and buffers are metres.
fn check_crs(src: &io::las::LasSource, srid: Option<i32>, db_srid: i32) -> anyhow::Result<()> {
    let file = src.path.display();
    let feet = match src.crs.units {
        io::las::LinearUnit::Foot => Some("feet"),
        io::las::LinearUnit::UsFoot => Some("US survey feet"),
        _ => None,
    };
    if let Some(unit) = feet {
        bail!(
            "{file}: coordinates are in {unit}; tetto needs metres: reproject the file first (e.g. pdal translate with filters.reprojection out_srs=EPSG:{db_srid})"
        );
    }
    let epsg = match (src.crs.epsg, srid) {
        (Some(e), Some(s)) if e as i32 != s => {
            bail!("{file}: the file says EPSG:{e} but --srid {s} was given; drop --srid or fix the file")
        }
        (Some(e), _) => e as i32,
        (None, Some(s)) => s,
        (None, None) => {
            let what = match src.crs.source {
                io::las::CrsSource::None => "the file has no CRS record",
                _ => "the file's CRS record names no EPSG code",
            };
            bail!("{file}: {what}; pass --srid N to say which (the database is EPSG:{db_srid})")
        }
    };
    if epsg != db_srid {
        bail!(
            "{file}: the file is in EPSG:{epsg}, the database in EPSG:{db_srid}; reproject the file first (e.g. pdal translate with filters.reprojection out_srs=EPSG:{db_srid})"
        );
    }
    if src.crs.both_present_and_disagree {
        tracing::warn!(file = %file, epsg, geotiff = ?src.crs.geotiff_epsg, "WKT and GeoTIFF CRS records disagree; using the WKT one");
    }
    Ok(())
}

/// Points per stored chunk, and the most points held in memory before chunks are
/// flushed, whatever the file size (14 bytes each: about 56 MB).
const CHUNK_POINTS: usize = 65_536;
const MAX_BUFFERED_POINTS: usize = 4_000_000;
const READ_POINTS: usize = 1_000_000;

async fn import_point_file(
    target: &DbTarget,
    src: io::las::LasSource,
    buffer: f64,
    bar: ProgressBar,
) -> anyhow::Result<PointFileReport> {
    let file = src.path.display().to_string();
    let canonical = std::fs::canonicalize(&src.path).unwrap_or_else(|_| src.path.clone());
    let size = std::fs::metadata(&src.path)
        .map(|m| m.len() as i64)
        .unwrap_or(0);
    let b = src.bounds;
    let mut client = target.connect().await?;
    let footprints = import::footprints_in_box(
        &client,
        [
            b.min[0] - buffer,
            b.min[1] - buffer,
            b.max[0] + buffer,
            b.max[1] + buffer,
        ],
    )
    .await?;
    let footprints = footprints
        .into_iter()
        .map(|(id, bytes)| Ok((id, wkb::read_multipolygon(&bytes)?.0)))
        .collect::<Result<Vec<_>, wkb::WkbError>>()
        .with_context(|| format!("{file}: decoding footprints"))?;
    let index = FootprintIndex::new(footprints, buffer);

    // The reader thread decodes, assigns and packs; this task streams chunks into COPY.
    // The channel's small capacity is what bounds memory.
    let (tx, mut rx) = tokio::sync::mpsc::channel::<Vec<(i64, PackedChunk)>>(2);
    let point_count = src.point_count as i64;
    // The LAS reader is not Send: it is opened again on the thread that reads it.
    let path = src.path.clone();
    drop(src);
    let reader = tokio::task::spawn_blocking(move || -> anyhow::Result<(u64, [f64; 4])> {
        let mut src = io::las::open(&path)?;
        let mut binner = PointBinner::new(CHUNK_POINTS, MAX_BUFFERED_POINTS);
        let mut extent = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        let mut owners: Vec<(usize, i64)> = Vec::new();
        let mut read = 0u64;
        while let Some(points) = src.next_chunk(READ_POINTS)? {
            read += points.len() as u64;
            assign(&index, points, &mut owners);
            let mut out = Vec::new();
            for &(i, id) in &owners {
                binner.push(id, &points[i], &mut out);
            }
            for p in points {
                extent = [
                    extent[0].min(p.x),
                    extent[1].min(p.y),
                    extent[2].max(p.x),
                    extent[3].max(p.y),
                ];
            }
            bar.inc(points.len() as u64);
            if !out.is_empty() && tx.blocking_send(out).is_err() {
                break; // the writer failed; its error is the one to report
            }
        }
        let mut out = Vec::new();
        binner.flush(&mut out);
        if !out.is_empty() {
            let _ = tx.blocking_send(out);
        }
        Ok((read, extent))
    });

    let mut writer = import::PointFileWriter::begin(
        &mut client,
        &canonical.display().to_string(),
        size,
        point_count,
    )
    .await
    .with_context(|| file.clone())?;
    let mut write_result = Ok(());
    while let Some(batch) = rx.recv().await {
        for (id, chunk) in &batch {
            if let Err(e) = writer.write(*id, chunk).await {
                write_result = Err(e);
                break;
            }
        }
        if write_result.is_err() {
            break;
        }
    }
    drop(rx);
    let (read, extent) = reader.await.context("point reader thread")??;
    write_result.with_context(|| file.clone())?;
    let extent = if read == 0 {
        [b.min[0], b.min[1], b.max[0], b.max[1]]
    } else {
        extent
    };
    let (footprints, kept) = writer.finish(extent).await.with_context(|| file.clone())?;
    Ok(PointFileReport {
        file,
        read,
        kept,
        footprints,
    })
}

/// `(point index, footprint id)` for every point and footprint it belongs to, in point
/// order, computed in parallel.
fn assign(index: &FootprintIndex, points: &[LidarPoint], owners: &mut Vec<(usize, i64)>) {
    const PART: usize = 16_384;
    let parts: Vec<Vec<(usize, i64)>> = points
        .par_chunks(PART)
        .enumerate()
        .map(|(k, part)| {
            let mut v = Vec::new();
            for (j, p) in part.iter().enumerate() {
                index.for_each_owner(p.x, p.y, |id| v.push((k * PART + j, id)));
            }
            v
        })
        .collect();
    owners.clear();
    owners.extend(parts.into_iter().flatten());
}

pub(crate) async fn import_dtm(target: &DbTarget, args: DtmArgs) -> anyhow::Result<ExitCode> {
    let mut client = target.connect().await?;
    let db_srid = import::database_srid(&client).await?;
    let (tw, th) = args.tile;
    if args.from_points {
        let name = format!(
            "points:{}",
            args.files
                .iter()
                .map(|f| f.display().to_string())
                .collect::<Vec<_>>()
                .join(",")
        );
        let files = args.files.clone();
        let srid = args.srid;
        let cell = args.cell;
        let (raster, epsg, ground, classified) =
            tokio::task::spawn_blocking(move || dtm_from_point_files(&files, srid, db_srid, cell))
                .await
                .context("DTM builder thread")??;
        let how = if classified {
            "classified by the ground filter"
        } else {
            "class 2"
        };
        println!(
            "{name}: {ground} ground points ({how}) -> {}x{} cells of {cell} m",
            raster.width, raster.height
        );
        let tiles = encode_tiles(&name, &raster, epsg, db_srid, (tw, th))?;
        store_dtm_tiles(&mut client, &name, &tiles, (tw, th)).await?;
        return Ok(ExitCode::SUCCESS);
    }
    // One file at a time, so memory does not grow with the number of files; the next
    // file is read and encoded while this one is stored.
    let (tx, mut rx) = tokio::sync::mpsc::channel::<anyhow::Result<(String, Vec<Vec<u8>>)>>(1);
    let files = args.files.clone();
    let srid = args.srid;
    let reader = tokio::task::spawn_blocking(move || {
        for path in files {
            let encoded = (|| {
                let tif = io::geotiff::read(&path)?;
                let epsg = match (tif.epsg, srid) {
                    (Some(e), _) => e as i32,
                    (None, Some(s)) => s,
                    (None, None) => bail!(
                        "{}: the GeoTIFF has no EPSG code; pass --srid N",
                        path.display()
                    ),
                };
                let name = path
                    .file_name()
                    .map(|n| n.to_string_lossy().to_string())
                    .unwrap_or_else(|| path.display().to_string());
                let tiles = encode_tiles(&name, &tif.raster, epsg, db_srid, (tw, th))?;
                Ok((name, tiles))
            })();
            let failed = encoded.is_err();
            if tx.blocking_send(encoded).is_err() || failed {
                return;
            }
        }
    });
    while let Some(file) = rx.recv().await {
        let (name, tiles) = file?;
        store_dtm_tiles(&mut client, &name, &tiles, (tw, th)).await?;
    }
    reader.await.context("GeoTIFF reader thread")?;
    Ok(ExitCode::SUCCESS)
}

/// Cuts a DTM into tiles of `tile` cells and encodes them as PostGIS raster WKB.
fn encode_tiles(
    name: &str,
    raster: &crate::geom::Raster,
    epsg: i32,
    db_srid: i32,
    (tw, th): (usize, usize),
) -> anyhow::Result<Vec<Vec<u8>>> {
    if epsg != db_srid {
        bail!("{name}: the DTM is in EPSG:{epsg}, the database in EPSG:{db_srid}; reproject it first (gdalwarp -t_srs EPSG:{db_srid})");
    }
    io::pgraster::tiles(raster, tw, th)
        .iter()
        .map(|t| io::pgraster::encode(t, epsg))
        .collect::<Result<Vec<_>, _>>()
        .with_context(|| name.to_string())
}

async fn store_dtm_tiles(
    client: &mut tokio_postgres::Client,
    name: &str,
    tiles: &[Vec<u8>],
    (tw, th): (usize, usize),
) -> anyhow::Result<()> {
    let n = import::import_dtm_tiles(client, name, tiles)
        .await
        .with_context(|| name.to_string())?;
    println!("{name}: {n} tiles of {tw}x{th} cells stored in tetto.dtm");
    Ok(())
}

/// Reads every point of `files`, keeps the ground (classifying it first when no point
/// is class 2) and rasterises its TIN. Returns the raster, its EPSG code, the number of
/// ground points and whether the ground filter ran.
fn dtm_from_point_files(
    files: &[PathBuf],
    srid: Option<i32>,
    db_srid: i32,
    cell: f64,
) -> anyhow::Result<(crate::geom::Raster, i32, usize, bool)> {
    let mut points: Vec<LidarPoint> = Vec::new();
    for path in files {
        let mut src = io::las::open(path)?;
        check_crs(&src, srid, db_srid)?;
        while let Some(chunk) = src.next_chunk(READ_POINTS)? {
            points.extend(chunk.iter().filter(|p| {
                p.class != crate::geom::class::LOW_NOISE
                    && p.class != crate::geom::class::HIGH_NOISE
            }));
        }
    }
    let mut classified = false;
    if !points.iter().any(|p| p.class == crate::geom::class::GROUND) {
        crate::terrain::classify_ground(
            &mut points,
            &crate::terrain::GroundFilterConfig::default(),
        )?;
        classified = true;
    }
    points.retain(|p| p.class == crate::geom::class::GROUND);
    let opts = crate::terrain::DtmOptions {
        extent: None,
        outside_hull: crate::terrain::OutsideHull::Nodata,
    };
    let raster = crate::terrain::dtm_from_points(&points, cell, &opts)?;
    Ok((raster, db_srid, points.len(), classified))
}
