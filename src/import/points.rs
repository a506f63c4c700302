//! LAS/LAZ files into `tetto.footprint_points`, packed per footprint.
//!
//! Every file's header is read first, so a bad header or CRS fails the import before
//! anything is written. Files of a tile set (directories, a tile index) are first
//! sorted out: those imported already are skipped without being opened, index tiles
//! away from every footprint are never opened, and directory files whose header
//! extent is away from every footprint are not read. Then files go `jobs` at a time, each on its own connection and
//! in its own transaction: a reader thread decodes chunks, assigns each point to the
//! footprints within the buffer (in parallel) and packs them per footprint
//! ([`PointBinner`]); the task streams the packed chunks into COPY
//! ([`import::PointFileWriter`]). The channel between them holds two batches, which
//! bounds the memory.

use std::collections::{BTreeMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use futures_util::{stream, StreamExt, TryStreamExt};
use rayon::prelude::*;

use super::dtm::{self, DtmStored};
use super::{tiles, ImportError, PointConfig};
use crate::db::import::{self, FileStamp, PointFileRecord};
use crate::db::points::{PackedChunk, PointBinner, PointRef, PointsMode, RefBuilder};
use crate::db::DbTarget;
use crate::geom::footprint_index::FootprintIndex;
use crate::geom::{class, wkb, LidarPoint};
use crate::io::las::{self, Bounds3, CrsSource, LasError, LasSource, LinearUnit};

/// Points per stored chunk, and the most points held in memory before chunks are
/// flushed, whatever the file size (14 bytes each: about 56 MB).
const CHUNK_POINTS: usize = 65_536;
const MAX_BUFFERED_POINTS: usize = 4_000_000;
/// Points decoded per read.
pub(super) const READ_POINTS: usize = 1_000_000;
/// Points per chunk of an uncompressed LAS file imported by reference (LAZ files have
/// their own chunks); what a worker decodes to read one footprint's points from it.
const LAS_CHUNK_POINTS: u64 = 50_000;

/// Told how far a point import has come (a progress bar); `()` ignores it.
pub trait PointProgress: Send + Sync {
    /// Points in all the files to import, once their headers are read.
    fn total(&self, points: u64);
    /// Points read since the last call.
    fn read(&self, points: u64);
    /// Files to import, once those skipped are known (called before `total`).
    fn files(&self, _files: usize) {}
    /// One file imported (committed).
    fn file_done(&self, _file: &Path) {}
}

impl PointProgress for () {
    fn total(&self, _points: u64) {}
    fn read(&self, _points: u64) {}
}

/// What one point file import did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PointFileReport {
    pub file: String,
    /// Points in the file.
    pub read: u64,
    /// Points stored (a point near two footprints counts twice).
    pub kept: u64,
    /// Footprints that got points.
    pub footprints: usize,
}

/// What a point import did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PointImport {
    /// The files imported, in the order they finished.
    pub files: Vec<PointFileReport>,
    /// Files asked for: named, found in the directories, listed in the tile index
    /// (each once).
    pub listed: usize,
    /// Files opened at all (a header read). A file named or found in a directory is
    /// opened for its header; a tile of the index only when it touches a footprint.
    pub opened: usize,
    /// Files of the tile set not read because they touch no footprint (+ buffer).
    pub skipped_outside: Vec<PathBuf>,
    /// Files of the tile set skipped because they were imported as they are now.
    pub skipped_done: Vec<PathBuf>,
    /// Footprints added or changed, since their import, within the skipped files:
    /// they have none of those files' points until `--force`.
    pub changed_since: u64,
    /// The DTM built from the files' ground points, when asked for.
    pub dtm: Option<DtmStored>,
}

/// A file to import, as its header says.
struct Header {
    path: PathBuf,
    point_count: u64,
    bounds: Bounds3,
    compressed: bool,
}

/// A file of a tile set (found in a directory or listed in the index) and what is
/// known of it before it is opened.
struct TileFile {
    path: PathBuf,
    canonical: String,
    size: i64,
    mtime_us: Option<i64>,
    /// Extent from the tile index, already checked against the footprints.
    indexed: bool,
}

/// Imports point files; see [`PointConfig`] for what is read and what skipped.
pub async fn points(
    target: &DbTarget,
    cfg: &PointConfig,
    progress: Arc<dyn PointProgress>,
) -> Result<PointImport, ImportError> {
    let mut client = target.connect().await?;
    let db_srid = import::database_srid(&client).await?;
    let mut report = PointImport::default();

    // What was asked for: named files stay as given (read whatever they hold, as
    // always); directories and the index make the tile set.
    let mut named = Vec::new();
    let mut found = Vec::new();
    for path in &cfg.files {
        if path.is_dir() {
            found.extend(tiles::walk(path)?);
        } else {
            named.push(path.clone());
        }
    }
    let mut seen: HashSet<String> = named.iter().map(|p| canonical(p)).collect();
    let mut set = Vec::new();
    for path in found {
        let canonical = canonical(&path);
        if !seen.insert(canonical.clone()) {
            continue;
        }
        let (size, mtime_us) = tiles::stamp(&path)?.ok_or_else(|| {
            // Found a moment ago: it went away during the walk.
            LasError::NotFound { path: path.clone() }
        })?;
        set.push(TileFile {
            path,
            canonical,
            size,
            mtime_us,
            indexed: false,
        });
    }
    if let Some(index_path) = &cfg.tile_index {
        let index_name = index_path.display().to_string();
        let index = tiles::read_index(index_path, &cfg.tile_path_field)?;
        let boxes: Vec<[f64; 4]> = index.tiles.iter().map(|t| t.bbox).collect();
        // An index without a CRS is taken to be in the database's.
        let srid = index.epsg.map_or(db_srid, |e| e as i32);
        let touching = import::boxes_touching_footprints(&client, &boxes, srid, cfg.buffer_m)
            .await
            .map_err(|source| ImportError::TileIndexDb {
                index: index_name.clone(),
                source,
            })?;
        let touching: HashSet<usize> = touching.into_iter().collect();
        let mut missing = Vec::new();
        for (i, tile) in index.tiles.into_iter().enumerate() {
            if !touching.contains(&i) {
                report.listed += 1;
                report.skipped_outside.push(tile.path);
                continue;
            }
            if tile.location.contains("://") {
                return Err(ImportError::TileUrl {
                    index: index_name,
                    feature: tile.feature,
                    location: tile.location,
                });
            }
            let Some((size, mtime_us)) = tiles::stamp(&tile.path)? else {
                missing.push(tile);
                continue;
            };
            let canonical = canonical(&tile.path);
            if !seen.insert(canonical.clone()) {
                continue;
            }
            set.push(TileFile {
                path: tile.path,
                canonical,
                size,
                mtime_us,
                indexed: true,
            });
        }
        if let Some(first) = missing.first() {
            return Err(ImportError::TilesMissing {
                index: index_name,
                missing: missing.len(),
                touching: touching.len(),
                feature: first.feature,
                location: first.location.clone(),
                path: first.path.display().to_string(),
            });
        }
    }
    report.listed += named.len() + set.len();

    // Resume: what was imported as it is now is not opened again. Not when a DTM is
    // built from the files: it is one raster of every file read.
    if !cfg.force && cfg.dtm.is_none() && !set.is_empty() {
        let stamps: Vec<FileStamp> = set
            .iter()
            .filter_map(|f| {
                Some(FileStamp {
                    path: f.canonical.clone(),
                    size_bytes: f.size,
                    mtime_us: f.mtime_us?,
                })
            })
            .collect();
        let done = import::point_files_done(&client, &stamps, cfg.buffer_m, cfg.mode).await?;
        report.changed_since = done.iter().map(|(_, n)| *n as u64).sum();
        let done: HashSet<String> = done.into_iter().map(|(p, _)| p).collect();
        let (skipped, rest): (Vec<TileFile>, Vec<TileFile>) =
            set.into_iter().partition(|f| done.contains(&f.canonical));
        report.skipped_done = skipped.into_iter().map(|f| f.path).collect();
        set = rest;
    }

    // Every header is read, and every CRS checked, before anything is written.
    let mut headers = Vec::new();
    for path in named.iter().chain(set.iter().map(|f| &f.path)) {
        let src = las::open(path)?;
        check_crs(&src, cfg.srid, db_srid)?;
        if cfg.mode == PointsMode::Reference && src.chunk_layout(LAS_CHUNK_POINTS).is_none() {
            return Err(ImportError::NotChunked {
                file: src.path.display().to_string(),
            });
        }
        headers.push(Header {
            path: src.path.clone(),
            point_count: src.point_count,
            bounds: src.bounds,
            compressed: src.compressed,
        });
    }
    report.opened = headers.len();

    // Files of the tile set found in directories: their header's extent against the
    // footprints (the index's tiles were checked on the index's extents).
    let walked: Vec<usize> = (0..set.len()).filter(|&k| !set[k].indexed).collect();
    if !walked.is_empty() {
        let boxes: Vec<[f64; 4]> = walked
            .iter()
            .map(|&k| {
                let b = headers[named.len() + k].bounds;
                [b.min[0], b.min[1], b.max[0], b.max[1]]
            })
            .collect();
        let touching: HashSet<usize> =
            import::boxes_touching_footprints(&client, &boxes, db_srid, cfg.buffer_m)
                .await?
                .into_iter()
                .collect();
        let away: HashSet<usize> = walked
            .iter()
            .enumerate()
            .filter(|(j, _)| !touching.contains(j))
            .map(|(_, &k)| named.len() + k)
            .collect();
        let mut kept = Vec::with_capacity(headers.len());
        for (i, h) in headers.into_iter().enumerate() {
            if away.contains(&i) {
                report.skipped_outside.push(h.path);
            } else {
                kept.push(h);
            }
        }
        headers = kept;
    }

    progress.files(headers.len());
    progress.total(headers.iter().map(|h| h.point_count).sum());
    let paths: Vec<PathBuf> = headers.iter().map(|h| h.path.clone()).collect();
    let keep_ground = cfg.dtm.is_some();
    let mut done: Vec<(usize, PointFileReport, Vec<LidarPoint>)> = stream::iter(headers)
        .enumerate()
        .map(|(k, h)| {
            let progress = progress.clone();
            async move {
                let path = h.path.clone();
                let (r, ground) = point_file(
                    target,
                    h,
                    cfg.buffer_m,
                    cfg.mode,
                    keep_ground,
                    progress.clone(),
                )
                .await?;
                progress.file_done(&path);
                Ok::<_, ImportError>((k, r, ground))
            }
        })
        .buffer_unordered(cfg.jobs.max(1))
        .try_collect()
        .await?;
    let mut ground_by_file = Vec::with_capacity(done.len());
    for (k, r, ground) in done.drain(..) {
        report.files.push(r);
        ground_by_file.push((k, ground));
    }
    if let Some(d) = cfg.dtm {
        // In the order the files were given, as `import dtm --from-points` reads them:
        // the TIN of points in another order could differ where cells are co-circular.
        ground_by_file.sort_by_key(|(k, _)| *k);
        let ground: Vec<LidarPoint> = ground_by_file.into_iter().flat_map(|(_, g)| g).collect();
        let srid = cfg.srid;
        let built = tokio::task::spawn_blocking(move || {
            if ground.is_empty() {
                // No ground class: the ground filter needs every point, a second pass.
                dtm::dtm_from_point_files(&paths, srid, db_srid, d.cell_m)
            } else {
                dtm::ground_raster(ground, &paths, d.cell_m)
            }
        })
        .await
        .map_err(|source| ImportError::Thread {
            what: "DTM builder thread",
            source,
        })??;
        let name = dtm::points_dtm_name(&cfg.files);
        report.dtm =
            Some(dtm::store_point_raster(&mut client, name, built, db_srid, d.tile).await?);
    }
    Ok(report)
}

/// The path a file is known by in `tetto.point_file`: canonical when it can be.
fn canonical(path: &Path) -> String {
    std::fs::canonicalize(path)
        .unwrap_or_else(|_| path.to_path_buf())
        .display()
        .to_string()
}

/// The file's CRS must be the database's; `srid` speaks for files without one. Files
/// in feet are refused whatever is said: tetto's heights and buffers are metres.
pub(super) fn check_crs(
    src: &LasSource,
    srid: Option<i32>,
    db_srid: i32,
) -> Result<(), ImportError> {
    let file = src.path.display().to_string();
    let feet = match src.crs.units {
        LinearUnit::Foot => Some("feet"),
        LinearUnit::UsFoot => Some("US survey feet"),
        _ => None,
    };
    if let Some(unit) = feet {
        return Err(ImportError::Feet {
            file,
            unit,
            database: db_srid,
        });
    }
    let epsg = match (src.crs.epsg, srid) {
        (Some(e), Some(s)) if e as i32 != s => {
            return Err(ImportError::SridContradicted {
                file,
                epsg: e,
                given: s,
            })
        }
        (Some(e), _) => e as i32,
        (None, Some(s)) => s,
        (None, None) => {
            let what = match src.crs.source {
                CrsSource::None => "the file has no CRS record",
                _ => "the file's CRS record names no EPSG code",
            };
            return Err(ImportError::NoEpsg {
                file,
                what,
                database: db_srid,
            });
        }
    };
    if epsg != db_srid {
        return Err(ImportError::PointCrsMismatch {
            file,
            epsg,
            database: db_srid,
        });
    }
    if src.crs.both_present_and_disagree {
        tracing::warn!(file = %file, epsg, geotiff = ?src.crs.geotiff_epsg, "WKT and GeoTIFF CRS records disagree; using the WKT one");
    }
    Ok(())
}

/// Imports one file; returns what it did and, when `keep_ground`, its ground-class
/// points in file order.
async fn point_file(
    target: &DbTarget,
    src: Header,
    buffer: f64,
    mode: PointsMode,
    keep_ground: bool,
    progress: Arc<dyn PointProgress>,
) -> Result<(PointFileReport, Vec<LidarPoint>), ImportError> {
    let file = src.path.display().to_string();
    let canonical = canonical(&src.path);
    // The file was opened a moment ago; a stat failing now only loses the resume stamp.
    let (size, mtime_us) = tiles::stamp(&src.path).ok().flatten().unwrap_or((0, None));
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
        .map_err(|source| ImportError::StoredFootprint {
            file: file.clone(),
            source,
        })?;
    let index = FootprintIndex::new(footprints, buffer);

    // The reader thread decodes, assigns and packs; this task streams chunks into COPY.
    // The channel's small capacity is what bounds memory.
    let (tx, mut rx) = tokio::sync::mpsc::channel::<Vec<(i64, PackedChunk)>>(2);
    let point_count = src.point_count as i64;
    let compressed = src.compressed;
    // The LAS reader is not Send: it is opened again on the thread that reads it.
    let path = src.path;
    type Read = (u64, [f64; 4], Vec<LidarPoint>, BTreeMap<i64, PointRef>);
    let reader = tokio::task::spawn_blocking(move || -> Result<Read, ImportError> {
        let mut src = las::open(&path)?;
        // Stored: points packed per footprint. Reference: per footprint, the chunks
        // of the file its points are in (checked to exist with the header).
        let layout = match mode {
            PointsMode::Stored => None,
            PointsMode::Reference => {
                Some(
                    src.chunk_layout(LAS_CHUNK_POINTS)
                        .ok_or_else(|| ImportError::NotChunked {
                            file: path.display().to_string(),
                        })?,
                )
            }
        };
        let mut refs = RefBuilder::default();
        let mut binner = PointBinner::new(CHUNK_POINTS, MAX_BUFFERED_POINTS);
        let mut extent = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        let mut owners: Vec<(usize, i64)> = Vec::new();
        let mut read = 0u64;
        let mut ground = Vec::new();
        while let Some(points) = src.next_chunk(READ_POINTS)? {
            let first = read;
            read += points.len() as u64;
            if keep_ground {
                ground.extend(points.iter().filter(|p| p.class == class::GROUND));
            }
            assign(&index, points, &mut owners);
            let mut out = Vec::new();
            match &layout {
                None => {
                    for &(i, id) in &owners {
                        binner.push(id, &points[i], &mut out);
                    }
                }
                Some(layout) => {
                    for &(i, id) in &owners {
                        // The layout covers every point the header declares, and the
                        // reader stops there.
                        let chunk = layout.chunk_of(first + i as u64).unwrap_or(0);
                        refs.push(id, &points[i], chunk as i32);
                    }
                }
            }
            for p in points {
                extent = [
                    extent[0].min(p.x),
                    extent[1].min(p.y),
                    extent[2].max(p.x),
                    extent[3].max(p.y),
                ];
            }
            progress.read(points.len() as u64);
            if !out.is_empty() && tx.blocking_send(out).is_err() {
                break; // the writer failed; its error is the one to report
            }
        }
        let mut out = Vec::new();
        binner.flush(&mut out);
        if !out.is_empty() {
            let _ = tx.blocking_send(out);
        }
        Ok((read, extent, ground, refs.finish()))
    });

    let write = |source| ImportError::Write {
        file: file.clone(),
        source,
    };
    let chunk_points =
        (mode == PointsMode::Reference && !compressed).then_some(LAS_CHUNK_POINTS as i32);
    let record = PointFileRecord {
        path: &canonical,
        size_bytes: size,
        mtime_us,
        buffer_m: buffer,
        point_count,
        mode,
        chunk_points,
    };
    let mut writer = import::PointFileWriter::begin(&mut client, &record)
        .await
        .map_err(write)?;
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
    let (read, extent, ground, refs) = reader.await.map_err(|source| ImportError::Thread {
        what: "point reader thread",
        source,
    })??;
    write_result.map_err(write)?;
    for (id, r) in &refs {
        writer.write_ref(*id, r).await.map_err(write)?;
    }
    let extent = if read == 0 {
        [b.min[0], b.min[1], b.max[0], b.max[1]]
    } else {
        extent
    };
    let (footprints, kept) = writer.finish(extent).await.map_err(write)?;
    Ok((
        PointFileReport {
            file,
            read,
            kept,
            footprints,
        },
        ground,
    ))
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
