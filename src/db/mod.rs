//! The database edge: connection, migrations, the queue statements, loading inputs and
//! storing models. The only module that knows SQL; it returns domain types.
//!
//! Statements live in `sql/`, one per file, and are included at build time.

pub mod bench;
pub mod cluster;
pub mod connect;
pub mod detect;
pub mod export;
pub mod grants;
pub mod import;
pub mod inputs;
pub mod migrate;
pub mod points;
pub mod queue;
pub mod report;
pub mod scratch;
pub mod settings;
pub mod store;
pub mod tls;

pub use crate::error::chain as error_chain;
pub use connect::DbTarget;

/// Errors at the database edge. Messages name the object and never a password.
#[derive(Debug, thiserror::Error)]
pub enum DbError {
    #[error("invalid database address: {0}")]
    BadTarget(String),
    // The driver's text is in the message, not a source: `{:#}` would print it twice.
    #[error("cannot connect to {target}: {}", error_chain(cause))]
    Connect {
        target: String,
        cause: tokio_postgres::Error,
    },
    #[error("PostGIS is not installed on the server ({detail}); on Debian/Ubuntu: apt-get install postgresql-{major}-postgis-3")]
    PostgisMissing { major: String, detail: String },
    #[error("the database is set up for SRID {existing}, not {requested}")]
    SridMismatch { existing: i32, requested: i32 },
    #[error("the tetto schema is missing: run `tetto db migrate --srid N` first")]
    NotMigrated,
    #[error("migration failed: {0}")]
    Migration(String),
    // As in `Connect`: the driver's Display is only "db error"; the server's message
    // is its source, and worker logs print Display alone.
    #[error("{context}: {}", error_chain(cause))]
    Query {
        context: String,
        cause: tokio_postgres::Error,
    },
}

impl DbError {
    /// Wraps a driver error with what was being done.
    pub fn query(context: impl Into<String>) -> impl FnOnce(tokio_postgres::Error) -> DbError {
        let context = context.into();
        move |cause| DbError::Query { context, cause }
    }

    /// True when retrying later may succeed (connection lost, server shutting down,
    /// serialization failure, deadlock), false for errors in the request itself.
    pub fn is_transient(&self) -> bool {
        match self {
            DbError::Connect { .. } => true,
            DbError::Query { cause, .. } => is_transient_pg(cause),
            _ => false,
        }
    }
}

/// Whether a driver error is worth a retry.
pub fn is_transient_pg(e: &tokio_postgres::Error) -> bool {
    if e.is_closed() {
        return true;
    }
    match e.code() {
        None => true, // I/O error: the connection went away
        Some(code) => {
            let c = code.code();
            // 08 connection exception, 40 transaction rollback (serialization, deadlock),
            // 53 insufficient resources, 57P admin shutdown / crash shutdown / cannot connect now
            c.starts_with("08")
                || c.starts_with("40")
                || c.starts_with("53")
                || c.starts_with("57P")
        }
    }
}
