//! Footprints detected in the points (`tetto detect footprints`): reading the register
//! over a scanned area, and writing a detection run (footprints, outlines, changes,
//! extents) in one transaction, so that a failed run leaves the last one standing.

use std::collections::HashMap;

use tokio_postgres::types::Type;
use tokio_postgres::Client;

use super::DbError;

const REGISTER: &str = include_str!("../../sql/detect_register.sql");
const CLEAR: &str = include_str!("../../sql/detect_clear.sql");
const EXTENT_INSERT: &str = include_str!("../../sql/detect_extent_insert.sql");
const FOOTPRINT_DELETE: &str = include_str!("../../sql/detect_footprint_delete.sql");
const FOOTPRINT_UPSERT: &str = include_str!("../../sql/detect_footprint_upsert.sql");
const FOOTPRINT_IDS: &str = include_str!("../../sql/detect_footprint_ids.sql");
const OUTLINE_IDS: &str = include_str!("../../sql/detect_outline_ids.sql");
const OUTLINE_INSERT: &str = include_str!("../../sql/detect_outline_insert.sql");
const CHANGE_INSERT: &str = include_str!("../../sql/detect_change_insert.sql");
const OUTLINES: &str = include_str!("../../sql/detect_outlines.sql");
const EXTENTS: &str = include_str!("../../sql/detect_extents.sql");

/// `pg_advisory_xact_lock` key: detection runs write one at a time, so that two over
/// the same area cannot both add its new buildings.
const DETECT_LOCK: i64 = 0x7e77_0014;

/// A footprint of the register over the scanned area, as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct RegisterRow {
    pub id: i64,
    pub reference: String,
    /// 2D WKB, database CRS.
    pub wkb: Vec<u8>,
    /// `file` or `lidar`.
    pub source: String,
    /// Wholly inside the area.
    pub inside: bool,
}

/// The footprints meeting `area_wkb` (a (Multi)Polygon as WKB, database CRS).
pub async fn register(client: &Client, area_wkb: &[u8]) -> Result<Vec<RegisterRow>, DbError> {
    let rows = client
        .query(REGISTER, &[&area_wkb])
        .await
        .map_err(DbError::query(
            "reading the footprints over the scanned area",
        ))?;
    Ok(rows
        .iter()
        .map(|r| RegisterRow {
            id: r.get(0),
            reference: r.get(1),
            wkb: r.get(2),
            source: r.get(3),
            inside: r.get(4),
        })
        .collect())
}

/// A footprint a detection writes (source 'lidar').
#[derive(Debug, Clone, PartialEq)]
pub struct DetectedFootprintRecord {
    pub reference: String,
    /// 2D WKB polygon, database CRS.
    pub wkb: Vec<u8>,
    pub confidence: f64,
    pub attrs: serde_json::Value,
}

/// One traced outline.
#[derive(Debug, Clone, PartialEq)]
pub struct OutlineRecord {
    /// 2D WKB polygon, database CRS.
    pub wkb: Vec<u8>,
    pub confidence: f64,
    pub points: i32,
    pub top_z: f64,
    pub regularized: bool,
    pub covered: f64,
    /// The ref of the footprint written from it, if any.
    pub written_as: Option<String>,
    /// The imported footprint it mostly lies under.
    pub under: Option<i64>,
}

/// One row of `tetto.footprint_change`.
#[derive(Debug, Clone, PartialEq)]
pub struct ChangeRecord {
    pub kind: &'static str,
    /// 2D WKB, database CRS.
    pub wkb: Vec<u8>,
    pub footprint_id: Option<i64>,
    /// The ref of the footprint written for it (new).
    pub written_as: Option<String>,
    /// Index into [`DetectionWrite::outlines`].
    pub outline: Option<usize>,
    pub building_points: i32,
    pub outline_rmse_m: Option<f64>,
}

/// Everything a detection run writes.
#[derive(Debug, Clone, PartialEq)]
pub struct DetectionWrite {
    /// The scanned area, WKB: what an earlier run saw here is replaced.
    pub area_wkb: Vec<u8>,
    /// Per cloud: its scanned polygon (WKB) and file.
    pub extents: Vec<(Vec<u8>, String)>,
    /// Footprint ids to delete.
    pub delete: Vec<i64>,
    pub footprints: Vec<DetectedFootprintRecord>,
    pub outlines: Vec<OutlineRecord>,
    pub changes: Vec<ChangeRecord>,
}

/// What [`store`] did to `tetto.footprint`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DetectionStored {
    pub inserted: u64,
    pub updated: u64,
    pub unchanged: u64,
    pub deleted: u64,
    /// Outlines of an earlier run over the area, replaced.
    pub forgotten: u64,
}

/// Writes a detection run in one transaction.
pub async fn store(client: &mut Client, w: &DetectionWrite) -> Result<DetectionStored, DbError> {
    let tx = client
        .transaction()
        .await
        .map_err(DbError::query("starting the detection's transaction"))?;
    tx.execute("SELECT pg_advisory_xact_lock($1)", &[&DETECT_LOCK])
        .await
        .map_err(DbError::query("waiting for another detection run"))?;
    let forgotten: i64 = tx
        .query_one(CLEAR, &[&w.area_wkb])
        .await
        .map_err(DbError::query(
            "clearing the earlier detection over the area",
        ))?
        .get(0);
    let (ext_wkb, ext_file): (Vec<&[u8]>, Vec<&str>) = w
        .extents
        .iter()
        .map(|(g, f)| (g.as_slice(), f.as_str()))
        .unzip();
    tx.execute(EXTENT_INSERT, &[&ext_wkb, &ext_file])
        .await
        .map_err(DbError::query("storing the scanned extents"))?;
    let deleted: i64 = tx
        .query_one(FOOTPRINT_DELETE, &[&w.delete])
        .await
        .map_err(DbError::query("deleting replaced footprints"))?
        .get(0);

    let f = &w.footprints;
    let refs: Vec<&str> = f.iter().map(|x| x.reference.as_str()).collect();
    let upserted = tx
        .query(
            FOOTPRINT_UPSERT,
            &[
                &refs,
                &f.iter().map(|x| x.wkb.as_slice()).collect::<Vec<_>>(),
                &f.iter().map(|x| x.confidence).collect::<Vec<_>>(),
                &f.iter().map(|x| &x.attrs).collect::<Vec<_>>(),
            ],
        )
        .await
        .map_err(DbError::query("writing detected footprints"))?;
    let inserted = upserted.iter().filter(|r| r.get::<_, bool>(2)).count() as u64;
    let updated = upserted.len() as u64 - inserted;
    let ids: HashMap<String, i64> = tx
        .query(FOOTPRINT_IDS, &[&refs])
        .await
        .map_err(DbError::query("reading detected footprint ids"))?
        .iter()
        .map(|r| (r.get(0), r.get(1)))
        .collect();
    let id_of = |r: &Option<String>| r.as_ref().and_then(|r| ids.get(r).copied());

    let n = i32::try_from(w.outlines.len()).unwrap_or(i32::MAX);
    let outline_ids: Vec<i64> = tx
        .query_typed(OUTLINE_IDS, &[(&n, Type::INT4)])
        .await
        .map_err(DbError::query("drawing outline ids"))?
        .iter()
        .map(|r| r.get(0))
        .collect();
    let o = &w.outlines;
    let footprint_of: Vec<Option<i64>> =
        o.iter().map(|x| id_of(&x.written_as).or(x.under)).collect();
    tx.execute(
        OUTLINE_INSERT,
        &[
            &outline_ids,
            &o.iter().map(|x| x.wkb.as_slice()).collect::<Vec<_>>(),
            &o.iter().map(|x| x.confidence).collect::<Vec<_>>(),
            &o.iter().map(|x| x.points).collect::<Vec<_>>(),
            &o.iter().map(|x| x.top_z).collect::<Vec<_>>(),
            &o.iter().map(|x| x.regularized).collect::<Vec<_>>(),
            &o.iter().map(|x| x.covered).collect::<Vec<_>>(),
            &footprint_of,
        ],
    )
    .await
    .map_err(DbError::query("storing the detected outlines"))?;

    let c = &w.changes;
    tx.execute(
        CHANGE_INSERT,
        &[
            &c.iter().map(|x| x.kind).collect::<Vec<_>>(),
            &c.iter().map(|x| x.wkb.as_slice()).collect::<Vec<_>>(),
            &c.iter()
                .map(|x| x.footprint_id.or(id_of(&x.written_as)))
                .collect::<Vec<_>>(),
            &c.iter()
                .map(|x| x.outline.map(|k| outline_ids[k]))
                .collect::<Vec<_>>(),
            &c.iter().map(|x| x.building_points).collect::<Vec<_>>(),
            &c.iter().map(|x| x.outline_rmse_m).collect::<Vec<_>>(),
        ],
    )
    .await
    .map_err(DbError::query("storing the footprint changes"))?;
    tx.commit()
        .await
        .map_err(DbError::query("committing the detection"))?;
    Ok(DetectionStored {
        inserted,
        updated,
        unchanged: f.len() as u64 - inserted - updated,
        deleted: deleted as u64,
        forgotten: forgotten as u64,
    })
}

/// One stored outline, for scoring.
#[derive(Debug, Clone, PartialEq)]
pub struct OutlineRow {
    pub id: i64,
    /// 2D WKB, database CRS.
    pub wkb: Vec<u8>,
    pub confidence: f64,
}

/// The stored outlines meeting `bbox` (database CRS), or all.
pub async fn outlines(client: &Client, bbox: Option<[f64; 4]>) -> Result<Vec<OutlineRow>, DbError> {
    let b: [Option<f64>; 4] = bbox.map_or([None; 4], |b| b.map(Some));
    let rows = client
        .query(OUTLINES, &[&b[0], &b[1], &b[2], &b[3]])
        .await
        .map_err(DbError::query("reading the detected outlines"))?;
    Ok(rows
        .iter()
        .map(|r| OutlineRow {
            id: r.get(0),
            wkb: r.get(1),
            confidence: r.get(2),
        })
        .collect())
}

/// The scanned extents, WKB.
pub async fn extents(client: &Client) -> Result<Vec<Vec<u8>>, DbError> {
    let rows = client
        .query(EXTENTS, &[])
        .await
        .map_err(DbError::query("reading the scanned extents"))?;
    Ok(rows.iter().map(|r| r.get(0)).collect())
}
