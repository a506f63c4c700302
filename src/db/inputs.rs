//! Loading what a claimed batch needs: footprints, their packed points and the raw DTM
//! tiles under them, in three queries for the whole batch (`sql/building_inputs_*.sql`),
//! sent together on one connection so they pipeline.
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
    /// All stored points of the footprint (including its buffer), in file and chunk order.
    pub points: Vec<LidarPoint>,
    /// DTM tiles intersecting the footprint grown by the margin.
    pub dtm: Vec<DtmTile>,
}

/// Why one footprint's inputs could not be read; the job fails permanently with it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InputError {
    #[error("footprint {id}: no longer exists")]
    Missing { id: i64 },
    #[error("footprint {id}: geometry is not readable WKB: {reason}")]
    BadGeometry { id: i64, reason: String },
    #[error("footprint {id}: stored points are corrupt: {reason}")]
    CorruptPoints { id: i64, reason: String },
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
    let (fps, pts, dtm) = tokio::try_join!(
        client.query_typed(INPUTS_FOOTPRINT, &p1),
        client.query_typed(INPUTS_POINTS, &p1),
        client.query_typed(INPUTS_DTM, &p2),
    )
    .map_err(DbError::query("loading building inputs"))?;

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
