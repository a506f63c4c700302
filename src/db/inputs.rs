//! Loading what a claimed batch needs: footprints, their packed points, where their
//! points are in files imported by reference, and the raw DTM tiles under them, in four
//! queries for the whole batch (`sql/building_inputs_*.sql`), sent together on one
//! connection so they pipeline. Referenced points are read from their files by the
//! worker ([`crate::worker::point_files`]), not here.
//!
//! Footprints arrive as WKB (`ST_AsBinary`) and are decoded by
//! [`crate::geom::wkb::read_multipolygon`]. DTM tiles stay raw (PostGIS raster WKB):
//! decoding them is the terrain module's business.

use std::collections::BTreeMap;
use std::sync::Arc;

use geo::MultiPolygon;
use tokio_postgres::types::{ToSql, Type};
use tokio_postgres::Client;

use super::points::unpack_into;
use super::DbError;
use crate::geom::wkb::read_multipolygon;
use crate::geom::LidarPoint;

const INPUTS_FOOTPRINT: &str = include_str!("../../sql/building_inputs_footprint.sql");
const INPUTS_POINTS: &str = include_str!("../../sql/building_inputs_points.sql");
const INPUTS_DTM: &str = include_str!("../../sql/building_inputs_dtm.sql");
const INPUTS_POINT_COUNTS: &str = include_str!("../../sql/building_inputs_point_counts.sql");
const INPUTS_POINT_REFS: &str = include_str!("../../sql/building_inputs_point_refs.sql");

/// A raw DTM tile as stored (`rast::bytea`, PostGIS raster WKB), shared between the
/// buildings of a batch that lie on it.
#[derive(Debug, Clone, PartialEq)]
pub struct DtmTile {
    pub rid: i32,
    pub wkb: Arc<[u8]>,
}

/// Everything the reconstruction of one footprint reads.
#[derive(Debug, Clone, PartialEq)]
pub struct BuildingInputs {
    pub footprint_id: i64,
    /// The source's identifier.
    pub footprint_ref: String,
    pub footprint: MultiPolygon<f64>,
    /// The footprint's other source attributes.
    pub attrs: serde_json::Value,
    /// All points of the footprint (including its buffer): the stored ones in file and
    /// chunk order, then, once read, those of [`BuildingInputs::point_refs`] in file
    /// order.
    pub points: Vec<LidarPoint>,
    /// Files imported by reference that hold points of the footprint, by file id; the
    /// worker reads them into `points` and empties this.
    pub point_refs: Vec<FilePoints>,
    /// DTM tiles intersecting the footprint grown by the margin.
    pub dtm: Vec<DtmTile>,
}

/// A file imported by reference and the chunks of it that hold one footprint's points
/// (a row of `tetto.footprint_point_ref` with its file's).
#[derive(Debug, Clone, PartialEq)]
pub struct FilePoints {
    pub file_id: i32,
    /// Canonical path at import, where the worker reads the file.
    pub path: String,
    /// What the file was at import: size in bytes, modification time in microseconds
    /// since 1970 (`None`: not known).
    pub size_bytes: i64,
    pub mtime_us: Option<i64>,
    /// Points within this distance of the footprint were kept, m.
    pub buffer_m: f64,
    /// Points per chunk of an uncompressed file; `None`: the LAZ chunk table's chunks.
    pub chunk_points: Option<i32>,
    /// The footprint's points in the file, at import.
    pub npoints: i32,
    /// The chunks holding them, ascending.
    pub chunks: Vec<i32>,
}

/// Why one footprint's inputs could not be read; the job fails permanently with it,
/// unless [`InputError::is_retryable`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InputError {
    #[error("footprint {id}: no longer exists")]
    Missing { id: i64 },
    #[error("footprint {id}: geometry is not readable WKB: {reason}")]
    BadGeometry { id: i64, reason: String },
    #[error("footprint {id}: stored points are corrupt: {reason}")]
    CorruptPoints { id: i64, reason: String },
    /// A file imported by reference could not be opened or read here (not mounted,
    /// no permission): another try, or another worker, may see it.
    #[error("footprint {id}: points file {path}: {reason}")]
    PointFileUnavailable {
        id: i64,
        path: String,
        reason: String,
    },
    /// A file imported by reference is not what was imported, or cannot be decoded.
    #[error("footprint {id}: points file {path}: {reason}")]
    PointFileUnusable {
        id: i64,
        path: String,
        reason: String,
    },
}

impl InputError {
    /// Whether another attempt may read what this one could not.
    pub fn is_retryable(&self) -> bool {
        matches!(self, InputError::PointFileUnavailable { .. })
    }
}

/// Stored points per footprint of `ids` (absent: none), read from the chunk headers
/// without their data.
pub async fn point_counts(client: &Client, ids: &[i64]) -> Result<BTreeMap<i64, i64>, DbError> {
    let ids_vec = ids.to_vec();
    let rows = client
        .query_typed(INPUTS_POINT_COUNTS, &[(&ids_vec, Type::INT8_ARRAY)])
        .await
        .map_err(DbError::query("counting building points"))?;
    Ok(rows.iter().map(|r| (r.get(0), r.get(1))).collect())
}

/// Loads the inputs of `ids`, with DTM tiles within `dtm_margin` (CRS units) of each
/// footprint. Returns one entry per id, in the order given; a footprint that cannot be
/// read is an `Err` for that id only.
pub async fn load(
    client: &Client,
    ids: &[i64],
    dtm_margin: f64,
) -> Result<Vec<(i64, Result<BuildingInputs, InputError>)>, DbError> {
    let ids_vec = ids.to_vec();
    let p1: [(&(dyn ToSql + Sync), Type); 1] = [(&ids_vec, Type::INT8_ARRAY)];
    let p2: [(&(dyn ToSql + Sync), Type); 2] =
        [(&ids_vec, Type::INT8_ARRAY), (&dtm_margin, Type::FLOAT8)];
    let (fps, pts, refs, dtm) = tokio::try_join!(
        client.query_typed(INPUTS_FOOTPRINT, &p1),
        client.query_typed(INPUTS_POINTS, &p1),
        client.query_typed(INPUTS_POINT_REFS, &p1),
        client.query_typed(INPUTS_DTM, &p2),
    )
    .map_err(DbError::query("loading building inputs"))?;
    let mut point_refs: BTreeMap<i64, Vec<FilePoints>> = BTreeMap::new();
    for r in &refs {
        point_refs.entry(r.get(0)).or_default().push(FilePoints {
            file_id: r.get(1),
            path: r.get(2),
            size_bytes: r.get(3),
            mtime_us: r.get(4),
            buffer_m: r.get(5),
            chunk_points: r.get(6),
            npoints: r.get(7),
            chunks: r.get(8),
        });
    }

    let mut points: BTreeMap<i64, Result<Vec<LidarPoint>, InputError>> = BTreeMap::new();
    for r in &pts {
        let id: i64 = r.get(0);
        let origin = [r.get(1), r.get(2), r.get(3)];
        let npoints: i32 = r.get(4);
        let data: &[u8] = r.get(5);
        let entry = points.entry(id).or_insert_with(|| Ok(Vec::new()));
        if let Ok(out) = entry {
            if let Err(e) = unpack_into(origin, npoints.max(0) as usize, data, out) {
                *entry = Err(InputError::CorruptPoints {
                    id,
                    reason: e.to_string(),
                });
            }
        }
    }
    let mut tiles: BTreeMap<i64, Vec<DtmTile>> = BTreeMap::new();
    for r in &dtm {
        let tile = DtmTile {
            rid: r.get(0),
            wkb: Arc::from(r.get::<_, &[u8]>(1)),
        };
        for id in r.get::<_, Vec<i64>>(2) {
            tiles.entry(id).or_default().push(tile.clone());
        }
    }
    let mut footprints: BTreeMap<i64, Result<BuildingInputs, InputError>> = BTreeMap::new();
    for r in &fps {
        let id: i64 = r.get(0);
        let built = read_multipolygon(r.get(2))
            .map(|(mp, _srid)| mp)
            .map_err(|e| InputError::BadGeometry {
                id,
                reason: e.to_string(),
            })
            .and_then(|footprint| {
                let pts = points.remove(&id).unwrap_or_else(|| Ok(Vec::new()))?;
                Ok(BuildingInputs {
                    footprint_id: id,
                    footprint_ref: r.get(1),
                    footprint,
                    attrs: r.get(3),
                    points: pts,
                    point_refs: point_refs.remove(&id).unwrap_or_default(),
                    dtm: tiles.remove(&id).unwrap_or_default(),
                })
            });
        footprints.insert(id, built);
    }
    Ok(ids
        .iter()
        .map(|&id| {
            let r = footprints
                .remove(&id)
                .unwrap_or(Err(InputError::Missing { id }));
            (id, r)
        })
        .collect())
}
