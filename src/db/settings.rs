//! What clients need to know about a tetto database: its SRID with the definition
//! PostGIS has for it, and the extent of the data. Callers: `cli::qgis`.

use tokio_postgres::Client;

use super::DbError;

const SETTINGS_PRESENT: &str = include_str!("../../sql/settings_present.sql");
const SETTINGS_SRID_DEFINITION: &str = include_str!("../../sql/settings_srid_definition.sql");
const BUILDING_EXTENT: &str = include_str!("../../sql/building_extent.sql");
const FOOTPRINT_EXTENT: &str = include_str!("../../sql/footprint_extent.sql");

/// The database's SRID as `spatial_ref_sys` defines it.
#[derive(Debug, Clone, PartialEq)]
pub struct SridDefinition {
    pub srid: i32,
    /// `EPSG` when `spatial_ref_sys` has no row.
    pub auth_name: String,
    pub auth_srid: i32,
    /// Empty when unknown.
    pub proj4: String,
    /// Empty when unknown.
    pub wkt: String,
    /// Whether `spatial_ref_sys` has the SRID.
    pub known: bool,
}

/// The SRID of `tetto.settings` with its definition; [`DbError::NotMigrated`] when the
/// schema is missing.
pub async fn srid_definition(client: &Client) -> Result<SridDefinition, DbError> {
    let present: bool = client
        .query_one(SETTINGS_PRESENT, &[])
        .await
        .map_err(DbError::query("reading the schema"))?
        .get(0);
    if !present {
        return Err(DbError::NotMigrated);
    }
    let row = client
        .query_one(SETTINGS_SRID_DEFINITION, &[])
        .await
        .map_err(DbError::query("reading the SRID"))?;
    Ok(SridDefinition {
        srid: row.get(0),
        auth_name: row.get(1),
        auth_srid: row.get(2),
        proj4: row.get(3),
        wkt: row.get(4),
        known: row.get(5),
    })
}

/// `[xmin, ymin, xmax, ymax]` of the buildings, else of the footprints; `None` when
/// both tables are empty.
pub async fn data_extent(client: &Client) -> Result<Option<[f64; 4]>, DbError> {
    for (table, sql) in [
        ("building", BUILDING_EXTENT),
        ("footprint", FOOTPRINT_EXTENT),
    ] {
        let rows = client
            .query(sql, &[])
            .await
            .map_err(DbError::query(format!(
                "reading the extent of tetto.{table}"
            )))?;
        if let Some(r) = rows.first() {
            return Ok(Some([r.get(0), r.get(1), r.get(2), r.get(3)]));
        }
    }
    Ok(None)
}
