//! Summaries of the results, for `tetto demo` and people reading a run.

use tokio_postgres::Client;

use super::DbError;

const BUILDING_SUMMARY: &str = include_str!("../../sql/building_summary.sql");

/// Counts and accuracy figures of `tetto.building`.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    pub footprints: i64,
    pub buildings: i64,
    pub lod22: i64,
    pub lod13: i64,
    pub lod12: i64,
    pub valid: i64,
    pub failed: i64,
    pub rmse_p50: Option<f64>,
    pub rmse_p90: Option<f64>,
    /// Buildings whose footprint carries a `roof_type` attribute, and how many of
    /// those got the same roof type.
    pub typed: i64,
    pub typed_right: i64,
}

/// Reads the summary in one query.
pub async fn summary(client: &Client) -> Result<Summary, DbError> {
    let r = client
        .query_one(BUILDING_SUMMARY, &[])
        .await
        .map_err(DbError::query("summarising the buildings"))?;
    Ok(Summary {
        footprints: r.get(0),
        buildings: r.get(1),
        lod22: r.get(2),
        lod13: r.get(3),
        lod12: r.get(4),
        valid: r.get(5),
        failed: r.get(6),
        rmse_p50: r.get(7),
        rmse_p90: r.get(8),
        typed: r.get(9),
        typed_right: r.get(10),
    })
}
