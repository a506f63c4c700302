//! Reading buildings back for exports: one streamed query in a read-only transaction,
//! rows turned into [`ExportBuilding`]s one at a time so memory stays bounded.

use futures_util::{pin_mut, TryStreamExt};
use tokio_postgres::types::ToSql;
use tokio_postgres::{Client, IsolationLevel, Row, RowStream, Transaction};

use super::DbError;
use crate::geom::model::{kind_by_normal, ExportBuilding};
use crate::geom::triangulate::face_vertices;
use crate::geom::{wkb, Face, Solid, SurfaceKind};
use crate::io::report::ReportBuilding;
use crate::io::tiles3d::{Extent4979, TileBuilding};

const BUILDING_EXPORT: &str = include_str!("../../sql/building_export.sql");
const BUILDING_EXPORT_FILTER: &str = include_str!("../../sql/building_export_filter.sql");
const BUILDING_TILE_PLACES: &str = include_str!("../../sql/building_tile_places.sql");
const BUILDING_TILE_CONTENT: &str = include_str!("../../sql/building_tile_content.sql");
const REPORT_BUILDINGS: &str = include_str!("../../sql/report_buildings.sql");
const REPORT_SOLIDS: &str = include_str!("../../sql/report_solids.sql");
const SPATIAL_REF_SYS_HAS: &str = include_str!("../../sql/spatial_ref_sys_has.sql");

/// Which buildings to export.
#[derive(Debug, Clone, Default)]
pub struct ExportFilter {
    /// `[xmin, ymin, xmax, ymax]` and its SRID.
    pub bbox: Option<([f64; 4], i32)>,
    /// An SQL boolean expression over `tetto.building` columns (alias `b`) and
    /// `tetto.footprint` (alias `f`), run read-only.
    pub where_sql: Option<String>,
}

/// Why an export could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error("--bbox-srid {0} is not a known SRID (spatial_ref_sys)")]
    UnknownSrid(i32),
    #[error("--where: {0}")]
    BadWhere(String),
    #[error("building {id}: stored geometry is unreadable: {source}")]
    Geometry {
        id: i64,
        #[source]
        source: wkb::WkbError,
    },
    #[error("writing building {id}: {message}")]
    Write { id: i64, message: String },
    #[error(transparent)]
    Db(#[from] DbError),
}

/// Streams the matching buildings through `f`, in footprint id order. Returns the
/// number of buildings passed.
pub async fn for_each_building(
    client: &mut Client,
    filter: &ExportFilter,
    mut f: impl FnMut(ExportBuilding) -> Result<(), Box<dyn std::error::Error + Send + Sync>>,
) -> Result<u64, ExportError> {
    let tx = client
        .build_transaction()
        .read_only(true)
        .start()
        .await
        .map_err(DbError::query("starting the export"))?;
    let rows = query_filtered(&tx, BUILDING_EXPORT, filter, &[]).await?;
    pin_mut!(rows);
    let mut n = 0;
    while let Some(row) = rows
        .try_next()
        .await
        .map_err(DbError::query("reading buildings"))?
    {
        let id: i64 = row.get(0);
        let geometry = |source| ExportError::Geometry { id, source };
        let footprint_wkb: Vec<u8> = row.get(2);
        let (footprint, _) = wkb::read_multipolygon(&footprint_wkb).map_err(geometry)?;
        let mut lods = Vec::new();
        for (col, lod) in [(4, "1.2"), (5, "1.3"), (6, "2.2")] {
            if let Some(bytes) = row.get::<_, Option<Vec<u8>>>(col) {
                lods.push((lod.to_string(), solid_from_wkb(&bytes).map_err(geometry)?));
            }
        }
        let attributes = match row.get::<_, serde_json::Value>(7) {
            serde_json::Value::Object(m) => m,
            _ => Default::default(),
        };
        let building = ExportBuilding {
            id,
            reference: row.get(1),
            footprint,
            ground_z: row.get::<_, Option<f64>>(3).unwrap_or(0.0),
            lods,
            attributes,
            face_attributes: Vec::new(),
        };
        f(building).map_err(|e| ExportError::Write {
            id,
            message: e.to_string(),
        })?;
        n += 1;
    }
    tx.commit()
        .await
        .map_err(DbError::query("ending the export"))?;
    Ok(n)
}

/// A read-only transaction on one snapshot, for an export that reads in several
/// statements (3D Tiles: the placements, then tile by tile).
pub async fn snapshot(client: &mut Client) -> Result<Transaction<'_>, ExportError> {
    Ok(client
        .build_transaction()
        .read_only(true)
        .isolation_level(IsolationLevel::RepeatableRead)
        .start()
        .await
        .map_err(DbError::query("starting the export"))?)
}

async fn check_bbox_srid(tx: &Transaction<'_>, filter: &ExportFilter) -> Result<(), ExportError> {
    if let Some((_, srid)) = filter.bbox {
        let known: bool = tx
            .query_one(SPATIAL_REF_SYS_HAS, &[&srid])
            .await
            .map_err(DbError::query("checking the bbox SRID"))?
            .get(0);
        if !known {
            return Err(ExportError::UnknownSrid(srid));
        }
    }
    Ok(())
}

/// `template` run with the export filter in place of its `{filter}`
/// (building_export_filter.sql): `$1..$5` the box, then `extra` from `$6`.
async fn query_filtered(
    tx: &Transaction<'_>,
    template: &str,
    filter: &ExportFilter,
    extra: &[&(dyn ToSql + Sync)],
) -> Result<RowStream, ExportError> {
    check_bbox_srid(tx, filter).await?;
    // Comment lines are dropped first: they name the placeholders too.
    let code = |sql: &str| -> String {
        sql.lines()
            .filter(|l| !l.trim_start().starts_with("--"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    let condition = code(BUILDING_EXPORT_FILTER)
        .replace("{where}", filter.where_sql.as_deref().unwrap_or("true"));
    let sql = code(template).replace("{filter}", &condition);
    let (b, srid) = bbox_params(filter);
    let mut params: Vec<&(dyn ToSql + Sync)> = vec![&b[0], &b[1], &b[2], &b[3], &srid];
    params.extend_from_slice(extra);
    tx.query_raw(&sql, params)
        .await
        .map_err(|e| filter_error(filter, e))
}

/// A filtered statement's rows, all of them.
async fn rows_filtered(
    tx: &Transaction<'_>,
    template: &str,
    filter: &ExportFilter,
    extra: &[&(dyn ToSql + Sync)],
) -> Result<Vec<Row>, ExportError> {
    Ok(query_filtered(tx, template, filter, extra)
        .await?
        .try_collect()
        .await
        .map_err(DbError::query("reading buildings"))?)
}

type BboxParams = ([Option<f64>; 4], Option<i32>);

fn bbox_params(filter: &ExportFilter) -> BboxParams {
    match filter.bbox {
        Some((b, s)) => (b.map(Some), Some(s)),
        None => ([None; 4], None),
    }
}

/// A query error of a filtered statement: the user's `--where` when there is one.
fn filter_error(filter: &ExportFilter, e: tokio_postgres::Error) -> ExportError {
    match e.as_db_error() {
        Some(d) if filter.where_sql.is_some() => ExportError::BadWhere(d.message().to_string()),
        _ => ExportError::Db(DbError::Query {
            context: "reading buildings".into(),
            cause: e,
        }),
    }
}

/// Where the matching buildings go in a 3D Tiles quadtree: `(footprint id, centroid)`
/// of those that have `lod` (`None`: each building's best), and how many do not.
pub async fn tile_placements(
    tx: &Transaction<'_>,
    filter: &ExportFilter,
    lod: Option<&str>,
) -> Result<(Vec<(i64, [f64; 2])>, u64), ExportError> {
    let rows = rows_filtered(tx, BUILDING_TILE_PLACES, filter, &[&lod]).await?;
    let mut placed = Vec::with_capacity(rows.len());
    let mut without_lod = 0;
    for row in rows {
        if row.get::<_, bool>(3) {
            placed.push((row.get(0), [row.get(1), row.get(2)]));
        } else {
            without_lod += 1;
        }
    }
    Ok((placed, without_lod))
}

/// The buildings of one tile, with their solids in the database CRS and in ECEF.
pub async fn tile_buildings(
    tx: &Transaction<'_>,
    ids: &[i64],
    lod: Option<&str>,
) -> Result<Vec<TileBuilding>, ExportError> {
    let rows = tx
        .query(BUILDING_TILE_CONTENT, &[&ids, &lod])
        .await
        .map_err(DbError::query("reading a tile's buildings"))?;
    rows.into_iter()
        .map(|row| {
            let id: i64 = row.get(0);
            let geometry = |source| ExportError::Geometry { id, source };
            let solid = solid_from_wkb(&row.get::<_, Vec<u8>>(8)).map_err(geometry)?;
            // The same polygons read the same way, so their vertices line up with the
            // solid's face by face (the kinds it derives in ECEF are not used).
            let ecef = solid_from_wkb(&row.get::<_, Vec<u8>>(9))
                .map_err(geometry)?
                .faces
                .iter()
                .map(|f| face_vertices(f).map(|p| [p.x, p.y, p.z]).collect())
                .collect();
            Ok(TileBuilding {
                id,
                reference: row.get(1),
                lod: row.get(2),
                roof_type: row.get(3),
                lod_reason: row.get(4),
                rmse: row.get(5),
                h_max: row.get(6),
                height: row.get(7),
                solid,
                ecef,
                extent: Extent4979 {
                    lon: [row.get(10), row.get(12)],
                    lat: [row.get(11), row.get(13)],
                    height: [row.get(14), row.get(15)],
                },
            })
        })
        .collect()
}

/// The matching buildings as the run report shows them.
pub async fn report_buildings(
    tx: &Transaction<'_>,
    filter: &ExportFilter,
) -> Result<Vec<ReportBuilding>, ExportError> {
    let rows = rows_filtered(tx, REPORT_BUILDINGS, filter, &[]).await?;
    rows.into_iter()
        .map(|row| {
            let id: i64 = row.get(0);
            let (footprint, _) = wkb::read_multipolygon(&row.get::<_, Vec<u8>>(9))
                .map_err(|source| ExportError::Geometry { id, source })?;
            Ok(ReportBuilding {
                id,
                reference: row.get(1),
                lod: row.get(2),
                lod_reason: row.get(3),
                roof_type: row.get(4),
                rmse: row.get(5),
                elapsed_ms: row.get(6),
                point_density: row.get(7),
                valid: row.get(8),
                footprint,
            })
        })
        .collect()
}

/// The best solids of `ids`, by id.
pub async fn best_solids(
    tx: &Transaction<'_>,
    ids: &[i64],
) -> Result<std::collections::BTreeMap<i64, Solid>, ExportError> {
    let rows = tx
        .query(REPORT_SOLIDS, &[&ids])
        .await
        .map_err(DbError::query("reading solids"))?;
    rows.into_iter()
        .map(|row| {
            let id: i64 = row.get(0);
            let solid = solid_from_wkb(&row.get::<_, Vec<u8>>(1))
                .map_err(|source| ExportError::Geometry { id, source })?;
            Ok((id, solid))
        })
        .collect()
}

/// A stored MultiPolygonZ as a solid. The semantics follow from the faces' outward
/// normals, as they do for every 2.5D solid tetto writes: facing up is roof, facing
/// down is ground, vertical is wall.
pub fn solid_from_wkb(bytes: &[u8]) -> Result<Solid, wkb::WkbError> {
    let polygons = wkb::read_polygons_z(bytes)?;
    let faces = polygons
        .into_iter()
        .filter_map(|mut rings| {
            for r in rings.iter_mut() {
                if r.len() > 1 && r.first() == r.last() {
                    r.pop();
                }
            }
            let mut it = rings.into_iter();
            let mut face = Face {
                kind: SurfaceKind::Wall,
                exterior: it.next()?,
                interiors: it.collect(),
            };
            face.kind = kind_by_normal(&face);
            Some(face)
        })
        .collect();
    Ok(Solid { faces })
}
