//! `tetto db migrate`: the PostGIS extensions, the `tetto` schema and its refinery
//! migrations, with the SRID chosen once and kept in `tetto.settings`.
//!
//! refinery takes no lock of its own, so two processes migrating at once would collide:
//! the whole run holds a session advisory lock. Migration files carry a `{{srid}}`
//! placeholder, replaced before refinery sees them; re-running with the stored SRID
//! gives identical text, so refinery's checksums agree.

use refinery::{Migration, Runner};
use tokio_postgres::Client;

use super::DbError;

/// The migrations in order. A unit test checks that every file in `migrations/` is here.
const MIGRATIONS: &[(&str, &str)] = &[
    (
        "V1__schema",
        include_str!("../../migrations/V1__schema.sql"),
    ),
    (
        "V2__queue_triggers",
        include_str!("../../migrations/V2__queue_triggers.sql"),
    ),
    (
        "V3__building_column_comments",
        include_str!("../../migrations/V3__building_column_comments.sql"),
    ),
    (
        "V4__uncompressed_bulk_columns",
        include_str!("../../migrations/V4__uncompressed_bulk_columns.sql"),
    ),
    (
        "V5__building_open_area",
        include_str!("../../migrations/V5__building_open_area.sql"),
    ),
    (
        "V6__job_params",
        include_str!("../../migrations/V6__job_params.sql"),
    ),
    (
        "V7__building_density_params",
        include_str!("../../migrations/V7__building_density_params.sql"),
    ),
    (
        "V8__point_file_resume",
        include_str!("../../migrations/V8__point_file_resume.sql"),
    ),
    (
        "V9__footprint_detection",
        include_str!("../../migrations/V9__footprint_detection.sql"),
    ),
    (
        "V10__queue_at_scale",
        include_str!("../../migrations/V10__queue_at_scale.sql"),
    ),
    (
        "V11__job_lock_order",
        include_str!("../../migrations/V11__job_lock_order.sql"),
    ),
    (
        "V12__point_references",
        include_str!("../../migrations/V12__point_references.sql"),
    ),
];

/// `pg_advisory_lock` key for migrations (any constant shared by all tetto processes).
const MIGRATE_LOCK: i64 = 0x7e77_0001;

/// What `migrate` did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MigrateReport {
    pub srid: i32,
    pub applied: Vec<String>,
}

/// Brings the database to the current schema. `srid` is required the first time and
/// must match the stored one afterwards.
pub async fn migrate(client: &mut Client, srid: Option<i32>) -> Result<MigrateReport, DbError> {
    client
        .query_one("SELECT pg_advisory_lock($1)", &[&MIGRATE_LOCK])
        .await
        .map_err(DbError::query("taking the migration lock"))?;
    let result = migrate_locked(client, srid).await;
    // Unlock even after a failure; the session ends soon anyway if this fails too.
    let _ = client
        .query_one("SELECT pg_advisory_unlock($1)", &[&MIGRATE_LOCK])
        .await;
    result
}

async fn migrate_locked(client: &mut Client, srid: Option<i32>) -> Result<MigrateReport, DbError> {
    create_extensions(client).await?;
    client
        .batch_execute("CREATE SCHEMA IF NOT EXISTS tetto")
        .await
        .map_err(DbError::query("creating schema tetto"))?;
    let existing = stored_srid(client).await?;
    let srid = match (existing, srid) {
        (Some(e), Some(r)) if e != r => {
            return Err(DbError::SridMismatch {
                existing: e,
                requested: r,
            })
        }
        (Some(e), _) => e,
        (None, Some(r)) => {
            check_srid_known(client, r).await?;
            r
        }
        (None, None) => {
            return Err(DbError::Migration(
                "a new database needs --srid N (the EPSG code of the footprints and points)".into(),
            ))
        }
    };
    let migrations = MIGRATIONS
        .iter()
        .map(|(name, sql)| {
            Migration::unapplied(name, &sql.replace("{{srid}}", &srid.to_string()))
                .map_err(|e| DbError::Migration(format!("{name}: {e}")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut runner = Runner::new(&migrations);
    runner.set_migration_table_name("tetto.schema_history");
    let report = runner
        .run_async(client)
        .await
        .map_err(|e| DbError::Migration(crate::error::chain(&e)))?;
    Ok(MigrateReport {
        srid,
        applied: report
            .applied_migrations()
            .iter()
            .map(|m| m.to_string())
            .collect(),
    })
}

async fn create_extensions(client: &Client) -> Result<(), DbError> {
    for ext in ["postgis", "postgis_raster"] {
        let sql = format!("CREATE EXTENSION IF NOT EXISTS {ext}");
        if let Err(e) = client.batch_execute(&sql).await {
            let detail = e
                .as_db_error()
                .map(|d| d.message().to_string())
                .unwrap_or_else(|| e.to_string());
            if detail.contains("control file") || detail.contains("is not available") {
                let major = server_major(client).await.unwrap_or_else(|| "15".into());
                return Err(DbError::PostgisMissing { major, detail });
            }
            return Err(DbError::Query {
                context: format!("creating extension {ext}"),
                cause: e,
            });
        }
    }
    Ok(())
}

async fn server_major(client: &Client) -> Option<String> {
    let row = client
        .query_one("SHOW server_version_num", &[])
        .await
        .ok()?;
    let v: String = row.get(0);
    v.parse::<u32>().ok().map(|n| (n / 10000).to_string())
}

/// The SRID stored by an earlier migration, if any.
pub async fn stored_srid(client: &Client) -> Result<Option<i32>, DbError> {
    let exists: bool = client
        .query_one("SELECT to_regclass('tetto.settings') IS NOT NULL", &[])
        .await
        .map_err(DbError::query("reading tetto.settings"))?
        .get(0);
    if !exists {
        return Ok(None);
    }
    let row = client
        .query_opt("SELECT srid FROM tetto.settings", &[])
        .await
        .map_err(DbError::query("reading tetto.settings"))?;
    Ok(row.map(|r| r.get(0)))
}

async fn check_srid_known(client: &Client, srid: i32) -> Result<(), DbError> {
    let known: bool = client
        .query_one(
            "SELECT EXISTS (SELECT 1 FROM spatial_ref_sys WHERE srid = $1)",
            &[&srid],
        )
        .await
        .map_err(DbError::query("checking the SRID"))?
        .get(0);
    if known {
        Ok(())
    } else {
        Err(DbError::Migration(format!(
            "SRID {srid} is not in spatial_ref_sys"
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_migration_file_is_listed_in_order() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/migrations");
        let mut files: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .map(|e| {
                e.file_name()
                    .to_string_lossy()
                    .trim_end_matches(".sql")
                    .to_string()
            })
            .collect();
        files.sort_by_key(|f| {
            f.trim_start_matches('V')
                .split("__")
                .next()
                .and_then(|n| n.parse::<u32>().ok())
                .unwrap_or(u32::MAX)
        });
        let listed: Vec<&str> = MIGRATIONS.iter().map(|(n, _)| *n).collect();
        assert_eq!(files, listed);
    }
}
