//! LAS/LAZ files into `tetto.footprint_points`, packed per footprint.
//!
//! Every file's header is read first, so a bad header or CRS fails the import before
//! anything is written. Then files go `jobs` at a time, each on its own connection and
//! in its own transaction: a reader thread decodes chunks, assigns each point to the
//! footprints within the buffer (in parallel) and packs them per footprint
//! ([`PointBinner`]); the task streams the packed chunks into COPY
//! ([`import::PointFileWriter`]). The channel between them holds two batches, which
//! bounds the memory.

use std::sync::Arc;

use futures_util::{stream, StreamExt, TryStreamExt};
use rayon::prelude::*;

use super::{ImportError, PointConfig};
use crate::db::import;
use crate::db::points::{PackedChunk, PointBinner};
use crate::db::DbTarget;
use crate::geom::footprint_index::FootprintIndex;
use crate::geom::{wkb, LidarPoint};
use crate::io::las::{self, CrsSource, LasSource, LinearUnit};

/// Points per stored chunk, and the most points held in memory before chunks are
/// flushed, whatever the file size (14 bytes each: about 56 MB).
const CHUNK_POINTS: usize = 65_536;
const MAX_BUFFERED_POINTS: usize = 4_000_000;
/// Points decoded per read.
pub(super) const READ_POINTS: usize = 1_000_000;

/// Told how far a point import has come (a progress bar); `()` ignores it.
pub trait PointProgress: Send + Sync {
    /// Points in all the files, once their headers are read.
    fn total(&self, points: u64);
    /// Points read since the last call.
    fn read(&self, points: u64);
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

/// Imports point files; the reports come in the order the files finish.
pub async fn points(
    target: &DbTarget,
    cfg: &PointConfig,
    progress: Arc<dyn PointProgress>,
) -> Result<Vec<PointFileReport>, ImportError> {
    let db_srid = {
        let client = target.connect().await?;
        import::database_srid(&client).await?
    };
    let mut sources = Vec::new();
    for path in &cfg.files {
        let src = las::open(path)?;
        check_crs(&src, cfg.srid, db_srid)?;
        sources.push(src);
    }
    progress.total(sources.iter().map(|s| s.point_count).sum());
    stream::iter(sources)
        .map(|src| point_file(target, src, cfg.buffer_m, progress.clone()))
        .buffer_unordered(cfg.jobs.max(1))
        .try_collect()
        .await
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

async fn point_file(
    target: &DbTarget,
    src: LasSource,
    buffer: f64,
    progress: Arc<dyn PointProgress>,
) -> Result<PointFileReport, ImportError> {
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
        .map_err(|source| ImportError::StoredFootprint {
            file: file.clone(),
            source,
        })?;
    let index = FootprintIndex::new(footprints, buffer);

    // The reader thread decodes, assigns and packs; this task streams chunks into COPY.
    // The channel's small capacity is what bounds memory.
    let (tx, mut rx) = tokio::sync::mpsc::channel::<Vec<(i64, PackedChunk)>>(2);
    let point_count = src.point_count as i64;
    // The LAS reader is not Send: it is opened again on the thread that reads it.
    let path = src.path.clone();
    drop(src);
    let reader = tokio::task::spawn_blocking(move || -> Result<(u64, [f64; 4]), ImportError> {
        let mut src = las::open(&path)?;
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
        Ok((read, extent))
    });

    let write = |source| ImportError::Write {
        file: file.clone(),
        source,
    };
    let mut writer = import::PointFileWriter::begin(
        &mut client,
        &canonical.display().to_string(),
        size,
        point_count,
    )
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
    let (read, extent) = reader.await.map_err(|source| ImportError::Thread {
        what: "point reader thread",
        source,
    })??;
    write_result.map_err(write)?;
    let extent = if read == 0 {
        [b.min[0], b.min[1], b.max[0], b.max[1]]
    } else {
        extent
    };
    let (footprints, kept) = writer.finish(extent).await.map_err(write)?;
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
