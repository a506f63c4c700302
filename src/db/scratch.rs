//! Scratch databases for `tetto demo` and the benches: created and dropped on a server
//! the caller administers.

use tokio_postgres::Client;

use super::grants::quote_identifier;
use super::DbError;

const DATABASE_CREATE: &str = include_str!("../../sql/database_create.sql");
const DATABASE_DROP: &str = include_str!("../../sql/database_drop.sql");

/// Creates the empty database `name` (a plain identifier).
pub async fn database_create(admin: &Client, name: &str) -> Result<(), DbError> {
    let sql = DATABASE_CREATE.replace("{name}", &quote_identifier("database", name)?);
    admin
        .batch_execute(&sql)
        .await
        .map_err(DbError::query(format!("creating database {name}")))
}

/// Drops the database `name` if it exists, closing its sessions.
pub async fn database_drop(admin: &Client, name: &str) -> Result<(), DbError> {
    let sql = DATABASE_DROP.replace("{name}", &quote_identifier("database", name)?);
    admin
        .batch_execute(&sql)
        .await
        .map_err(DbError::query(format!("dropping database {name}")))
}
