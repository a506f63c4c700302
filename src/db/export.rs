//! Reading buildings back for exports: one streamed query in a read-only transaction,
//! rows turned into [`ExportBuilding`]s one at a time so memory stays bounded.

use futures_util::{pin_mut, TryStreamExt};
use tokio_postgres::types::ToSql;
use tokio_postgres::Client;

use super::DbError;
use crate::geom::model::{kind_by_normal, ExportBuilding};
use crate::geom::{wkb, Face, Solid, SurfaceKind};

const BUILDING_EXPORT: &str = include_str!("../../sql/building_export.sql");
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
    let sql = BUILDING_EXPORT.replace("{where}", filter.where_sql.as_deref().unwrap_or("true"));
    let (b, srid) = match filter.bbox {
        Some((b, s)) => (b.map(Some), Some(s)),
        None => ([None; 4], None),
    };
    let params: [&(dyn ToSql + Sync); 5] = [&b[0], &b[1], &b[2], &b[3], &srid];
    let rows = tx
        .query_raw(&sql, params)
        .await
        .map_err(|e| match e.as_db_error() {
            Some(d) if filter.where_sql.is_some() => ExportError::BadWhere(d.message().to_string()),
            _ => ExportError::Db(DbError::Query {
                context: "reading buildings".into(),
                source: e,
            }),
        })?;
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
