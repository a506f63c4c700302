//! Loading user data: footprint files (staged by binary COPY, checked by PostGIS, merged
//! by ref) and LiDAR points (packed per footprint, binary COPY). Each file is one
//! transaction: it lands whole or not at all.

use bytes::Bytes;
use futures_util::pin_mut;
use tokio_postgres::binary_copy::BinaryCopyInWriter;
use tokio_postgres::types::{ToSql, Type};
use tokio_postgres::{Client, Transaction};

use super::points::{PackedChunk, PointRef, PointsMode};
use super::DbError;

const STAGE_CREATE: &str = include_str!("../../sql/footprint_stage_create.sql");
const STAGE_COPY: &str = include_str!("../../sql/footprint_stage_copy.sql");
const STAGE_PARSE: &str = include_str!("../../sql/footprint_stage_parse.sql");
const STAGE_DUPLICATES: &str = include_str!("../../sql/footprint_stage_duplicates.sql");
const STAGE_INVALID: &str = include_str!("../../sql/footprint_stage_invalid.sql");
const STAGE_REPAIR: &str = include_str!("../../sql/footprint_stage_repair.sql");
const STAGE_DROP: &str = include_str!("../../sql/footprint_stage_drop.sql");
const FOOTPRINT_MERGE: &str = include_str!("../../sql/footprint_merge.sql");
const FOOTPRINT_IN_BOX: &str = include_str!("../../sql/footprint_in_box.sql");
const POINT_FILE_UPSERT: &str = include_str!("../../sql/point_file_upsert.sql");
const POINT_FILE_CLEAR: &str = include_str!("../../sql/point_file_clear.sql");
const POINT_FILE_CLEAR_REFS: &str = include_str!("../../sql/point_file_clear_refs.sql");
const POINT_FILE_FINISH: &str = include_str!("../../sql/point_file_finish.sql");
const POINT_FILE_DONE: &str = include_str!("../../sql/point_file_done.sql");
const FOOTPRINT_TOUCHES_BOXES: &str = include_str!("../../sql/footprint_touches_boxes.sql");
const POINTS_COPY: &str = include_str!("../../sql/footprint_points_copy.sql");
const POINT_REFS_COPY: &str = include_str!("../../sql/footprint_point_ref_copy.sql");
const DTM_CLEAR_FILE: &str = include_str!("../../sql/dtm_clear_file.sql");
const DTM_INSERT_TILES: &str = include_str!("../../sql/dtm_insert_tiles.sql");

/// Why an import was refused. Nothing was written.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    #[error("feature {index} ('{reference}'): invalid geometry: {reason}{}", more_note(*.more))]
    Invalid {
        index: usize,
        reference: String,
        reason: String,
        more: usize,
    },
    #[error("ref '{reference}' occurs more than once (features {indexes:?}); refs must be unique")]
    DuplicateRef {
        reference: String,
        indexes: Vec<i32>,
    },
    #[error("the file is in EPSG:{file}, the database in EPSG:{database}; reproject it first or pass --reproject")]
    CrsMismatch { file: i32, database: i32 },
    #[error(transparent)]
    Db(#[from] DbError),
}

fn more_note(more: usize) -> String {
    match more {
        0 => String::new(),
        n => format!(" (and {n} more invalid; --repair or --skip-invalid to go on)"),
    }
}

/// One footprint as read from a file, geometry already encoded as (2D) WKB.
#[derive(Debug, Clone)]
pub struct FootprintRecord {
    /// Position in the file, 0-based, for messages.
    pub index: usize,
    pub reference: String,
    pub wkb: Vec<u8>,
    pub attrs: serde_json::Value,
}

/// What to do with footprints PostGIS finds invalid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InvalidPolicy {
    /// Refuse the whole file, naming the first invalid feature.
    #[default]
    Reject,
    /// Repair with ST_MakeValid (reported); drop what has no area left (reported).
    Repair,
    /// Leave invalid ones out (reported).
    Skip,
}

/// A feature that was repaired or skipped, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureNote {
    pub index: usize,
    pub reference: String,
    pub reason: String,
}

/// What a footprint import did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FootprintImport {
    pub inserted: u64,
    pub updated: u64,
    pub unchanged: u64,
    pub repaired: Vec<FeatureNote>,
    pub skipped: Vec<FeatureNote>,
}

/// The SRID of the tetto schema; [`DbError::NotMigrated`] when there is none.
pub async fn database_srid(client: &Client) -> Result<i32, DbError> {
    super::migrate::stored_srid(client)
        .await?
        .ok_or(DbError::NotMigrated)
}

/// Imports footprints in one transaction. `file_srid` is the CRS of the WKB; unless
/// `reproject`, it must be the database's.
pub async fn import_footprints(
    client: &mut Client,
    records: &[FootprintRecord],
    file_srid: i32,
    reproject: bool,
    policy: InvalidPolicy,
) -> Result<FootprintImport, ImportError> {
    let db_srid = database_srid(client).await?;
    if file_srid != db_srid && !reproject {
        return Err(ImportError::CrsMismatch {
            file: file_srid,
            database: db_srid,
        });
    }
    let tx = client
        .transaction()
        .await
        .map_err(DbError::query("starting the import"))?;
    tx.batch_execute(STAGE_CREATE)
        .await
        .map_err(DbError::query("creating the staging table"))?;
    copy_stage(&tx, records).await?;
    tx.execute(STAGE_PARSE, &[&file_srid, &db_srid])
        .await
        .map_err(DbError::query("decoding footprint geometries"))?;

    if let Some(row) = tx
        .query(STAGE_DUPLICATES, &[])
        .await
        .map_err(DbError::query("checking refs"))?
        .first()
    {
        return Err(ImportError::DuplicateRef {
            reference: row.get(0),
            indexes: row.get(1),
        });
    }

    let mut report = FootprintImport::default();
    let invalid: Vec<FeatureNote> = tx
        .query(STAGE_INVALID, &[])
        .await
        .map_err(DbError::query("validating footprints"))?
        .iter()
        .map(|r| FeatureNote {
            index: r.get::<_, i32>(0) as usize,
            reference: r.get(1),
            reason: r.get(2),
        })
        .collect();
    if !invalid.is_empty() {
        let idxs: Vec<i32> = invalid.iter().map(|n| n.index as i32).collect();
        match policy {
            InvalidPolicy::Reject => {
                let first = &invalid[0];
                return Err(ImportError::Invalid {
                    index: first.index,
                    reference: first.reference.clone(),
                    reason: first.reason.clone(),
                    more: invalid.len() - 1,
                });
            }
            InvalidPolicy::Skip => {
                tx.execute(STAGE_DROP, &[&idxs])
                    .await
                    .map_err(DbError::query("dropping invalid footprints"))?;
                report.skipped = invalid;
            }
            InvalidPolicy::Repair => {
                let rows = tx
                    .query(STAGE_REPAIR, &[&idxs])
                    .await
                    .map_err(DbError::query("repairing footprints"))?;
                let unusable: Vec<i32> = rows
                    .iter()
                    .filter(|r| !r.get::<_, bool>(2))
                    .map(|r| r.get(0))
                    .collect();
                if !unusable.is_empty() {
                    tx.execute(STAGE_DROP, &[&unusable])
                        .await
                        .map_err(DbError::query("dropping unrepairable footprints"))?;
                }
                for note in invalid {
                    if unusable.contains(&(note.index as i32)) {
                        report.skipped.push(FeatureNote {
                            reason: format!(
                                "{}; nothing with an area left after repair",
                                note.reason
                            ),
                            ..note
                        });
                    } else {
                        report.repaired.push(note);
                    }
                }
            }
        }
    }

    let merged = tx
        .query(FOOTPRINT_MERGE, &[])
        .await
        .map_err(DbError::query("merging footprints"))?;
    report.inserted = merged.iter().filter(|r| r.get::<_, bool>(0)).count() as u64;
    report.updated = merged.len() as u64 - report.inserted;
    let kept = records.len() as u64 - report.skipped.len() as u64;
    report.unchanged = kept - report.inserted - report.updated;
    tx.commit()
        .await
        .map_err(DbError::query("committing the footprint import"))?;
    Ok(report)
}

async fn copy_stage(tx: &Transaction<'_>, records: &[FootprintRecord]) -> Result<(), DbError> {
    let sink = tx
        .copy_in(STAGE_COPY)
        .await
        .map_err(DbError::query("staging footprints"))?;
    let writer = BinaryCopyInWriter::new(sink, &[Type::INT4, Type::TEXT, Type::BYTEA, Type::JSONB]);
    pin_mut!(writer);
    for r in records {
        let idx = r.index as i32;
        let row: [&(dyn ToSql + Sync); 4] = [&idx, &r.reference, &r.wkb, &r.attrs];
        writer
            .as_mut()
            .write(&row)
            .await
            .map_err(DbError::query("staging footprints"))?;
    }
    writer
        .finish()
        .await
        .map_err(DbError::query("staging footprints"))?;
    Ok(())
}

/// Footprints whose bounding box meets `[xmin, ymin, xmax, ymax]`: `(id, WKB)`.
pub async fn footprints_in_box(
    client: &Client,
    bbox: [f64; 4],
) -> Result<Vec<(i64, Vec<u8>)>, DbError> {
    let rows = client
        .query(FOOTPRINT_IN_BOX, &[&bbox[0], &bbox[1], &bbox[2], &bbox[3]])
        .await
        .map_err(DbError::query("loading footprints"))?;
    Ok(rows.iter().map(|r| (r.get(0), r.get(1))).collect())
}

/// Which of `boxes` (`[xmin, ymin, xmax, ymax]` in EPSG `srid`), grown by `buffer`
/// metres once in the database's CRS, meet a footprint's bounding box: their positions
/// in `boxes`, ascending. One statement for all of them.
pub async fn boxes_touching_footprints(
    client: &Client,
    boxes: &[[f64; 4]],
    srid: i32,
    buffer: f64,
) -> Result<Vec<usize>, DbError> {
    let column = |k: usize| boxes.iter().map(|b| b[k]).collect::<Vec<f64>>();
    let (xmin, ymin, xmax, ymax) = (column(0), column(1), column(2), column(3));
    let rows = client
        .query(
            FOOTPRINT_TOUCHES_BOXES,
            &[&xmin, &ymin, &xmax, &ymax, &srid, &buffer],
        )
        .await
        .map_err(DbError::query("finding the tiles under footprints"))?;
    Ok(rows
        .iter()
        .map(|r| r.get::<_, i64>(0) as usize - 1)
        .collect())
}

/// A point file as the resume check sees it: canonical path, size in bytes,
/// modification time in microseconds since 1970.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileStamp {
    pub path: String,
    pub size_bytes: i64,
    pub mtime_us: i64,
}

/// Which of `files` were imported as they are now, with the same `buffer` and `mode`:
/// their paths, with the number of footprints added or changed within each since.
pub async fn point_files_done(
    client: &Client,
    files: &[FileStamp],
    buffer: f64,
    mode: PointsMode,
) -> Result<Vec<(String, i64)>, DbError> {
    let paths: Vec<&str> = files.iter().map(|f| f.path.as_str()).collect();
    let sizes: Vec<i64> = files.iter().map(|f| f.size_bytes).collect();
    let mtimes: Vec<i64> = files.iter().map(|f| f.mtime_us).collect();
    let rows = client
        .query(
            POINT_FILE_DONE,
            &[&paths, &sizes, &mtimes, &buffer, &mode.as_str()],
        )
        .await
        .map_err(DbError::query("looking up point files already imported"))?;
    Ok(rows.iter().map(|r| (r.get(0), r.get(1))).collect())
}

/// A point file as `tetto.point_file` records it, for [`PointFileWriter::begin`].
#[derive(Debug, Clone, PartialEq)]
pub struct PointFileRecord<'a> {
    /// The canonical path: the file's identity, and where workers read a file imported
    /// by reference.
    pub path: &'a str,
    pub size_bytes: i64,
    /// Modification time in microseconds since 1970; `None` when the filesystem does
    /// not say.
    pub mtime_us: Option<i64>,
    /// Distance around footprints within which points were kept, m.
    pub buffer_m: f64,
    /// Points in the file.
    pub point_count: i64,
    pub mode: PointsMode,
    /// Points per chunk of an uncompressed file imported by reference.
    pub chunk_points: Option<i32>,
}

/// A point file's import in progress: one transaction, the file's old points and
/// references cleared, then chunks ([`PointsMode::Stored`]) or references
/// ([`PointsMode::Reference`]) streamed in by binary COPY. Dropped without
/// [`PointFileWriter::finish`], the transaction rolls back and the database is as
/// before.
pub struct PointFileWriter<'c> {
    tx: Transaction<'c>,
    file_id: i32,
    mode: PointsMode,
    sink: std::pin::Pin<Box<BinaryCopyInWriter>>,
    /// Stored: the next chunk number of each footprint.
    chunks: std::collections::HashMap<i64, i32>,
    /// Reference: footprints recorded (one row each).
    referenced: usize,
    kept: u64,
}

impl<'c> PointFileWriter<'c> {
    /// Starts the import of `file`, recording what a later resumed import compares:
    /// size, modification time, buffer and mode.
    pub async fn begin(
        client: &'c mut Client,
        file: &PointFileRecord<'_>,
    ) -> Result<PointFileWriter<'c>, DbError> {
        let tx = client
            .transaction()
            .await
            .map_err(DbError::query("starting the point import"))?;
        let file_id: i32 = tx
            .query_one(
                POINT_FILE_UPSERT,
                &[
                    &file.path,
                    &file.size_bytes,
                    &file.point_count,
                    &file.mtime_us,
                    &file.buffer_m,
                    &file.mode.as_str(),
                    &file.chunk_points,
                ],
            )
            .await
            .map_err(DbError::query("registering the point file"))?
            .get(0);
        for clear in [POINT_FILE_CLEAR, POINT_FILE_CLEAR_REFS] {
            tx.execute(clear, &[&file_id])
                .await
                .map_err(DbError::query("clearing the file's earlier points"))?;
        }
        let (copy, types): (&str, &[Type]) = match file.mode {
            PointsMode::Stored => (
                POINTS_COPY,
                &[
                    Type::INT8,
                    Type::INT4,
                    Type::INT4,
                    Type::INT4,
                    Type::FLOAT8,
                    Type::FLOAT8,
                    Type::FLOAT8,
                    Type::BYTEA,
                ],
            ),
            PointsMode::Reference => (
                POINT_REFS_COPY,
                &[
                    Type::INT8,
                    Type::INT4,
                    Type::INT4,
                    Type::FLOAT8,
                    Type::FLOAT8,
                    Type::FLOAT8,
                    Type::FLOAT8,
                    Type::FLOAT8,
                    Type::FLOAT8,
                    Type::INT4_ARRAY,
                ],
            ),
        };
        let sink = tx
            .copy_in::<_, Bytes>(copy)
            .await
            .map_err(DbError::query("loading points"))?;
        let writer = BinaryCopyInWriter::new(sink, types);
        Ok(PointFileWriter {
            tx,
            file_id,
            mode: file.mode,
            sink: Box::pin(writer),
            chunks: Default::default(),
            referenced: 0,
            kept: 0,
        })
    }

    /// Appends one chunk of a footprint's points (a stored import).
    pub async fn write(&mut self, footprint_id: i64, chunk: &PackedChunk) -> Result<(), DbError> {
        debug_assert_eq!(self.mode, PointsMode::Stored);
        let seq = self.chunks.entry(footprint_id).or_insert(0);
        let this = *seq;
        *seq += 1;
        let n = chunk.npoints as i32;
        let row: [&(dyn ToSql + Sync); 8] = [
            &footprint_id,
            &self.file_id,
            &this,
            &n,
            &chunk.origin[0],
            &chunk.origin[1],
            &chunk.origin[2],
            &chunk.data,
        ];
        self.sink
            .as_mut()
            .write(&row)
            .await
            .map_err(DbError::query("loading points"))?;
        self.kept += chunk.npoints as u64;
        Ok(())
    }

    /// Records where a footprint's points are in the file (an import by reference).
    pub async fn write_ref(&mut self, footprint_id: i64, r: &PointRef) -> Result<(), DbError> {
        debug_assert_eq!(self.mode, PointsMode::Reference);
        // A footprint with more points than an i32 holds is refused by the worker
        // anyway (MAX_BUILDING_POINTS); saturate rather than wrap.
        let n = i32::try_from(r.npoints).unwrap_or(i32::MAX);
        let row: [&(dyn ToSql + Sync); 10] = [
            &footprint_id,
            &self.file_id,
            &n,
            &r.min[0],
            &r.min[1],
            &r.min[2],
            &r.max[0],
            &r.max[1],
            &r.max[2],
            &r.chunks,
        ];
        self.sink
            .as_mut()
            .write(&row)
            .await
            .map_err(DbError::query("loading point references"))?;
        self.referenced += 1;
        self.kept += r.npoints;
        Ok(())
    }

    /// Ends the COPY, records the file's extent and commits. Returns the number of
    /// footprints that received points and the points stored (or referenced).
    pub async fn finish(mut self, extent: [f64; 4]) -> Result<(usize, u64), DbError> {
        self.sink
            .as_mut()
            .finish()
            .await
            .map_err(DbError::query("loading points"))?;
        let kept = self.kept as i64;
        self.tx
            .execute(
                POINT_FILE_FINISH,
                &[
                    &self.file_id,
                    &kept,
                    &extent[0],
                    &extent[1],
                    &extent[2],
                    &extent[3],
                ],
            )
            .await
            .map_err(DbError::query("recording the point file"))?;
        self.tx
            .commit()
            .await
            .map_err(DbError::query("committing the point import"))?;
        Ok((self.chunks.len() + self.referenced, self.kept))
    }
}

/// Replaces the DTM tiles of `filename` with `tiles` (PostGIS raster WKB), in one
/// transaction. Returns the number of tiles stored.
pub async fn import_dtm_tiles(
    client: &mut Client,
    filename: &str,
    tiles: &[Vec<u8>],
) -> Result<usize, DbError> {
    // Tiles go in batches so that one statement's parameters stay a few tens of MB.
    const BATCH: usize = 64;
    let tx = client
        .transaction()
        .await
        .map_err(DbError::query("starting the DTM import"))?;
    tx.execute(DTM_CLEAR_FILE, &[&filename])
        .await
        .map_err(DbError::query("clearing the file's earlier tiles"))?;
    for batch in tiles.chunks(BATCH) {
        tx.execute(DTM_INSERT_TILES, &[&batch, &filename])
            .await
            .map_err(DbError::query("storing DTM tiles"))?;
    }
    tx.commit()
        .await
        .map_err(DbError::query("committing the DTM import"))?;
    Ok(tiles.len())
}
