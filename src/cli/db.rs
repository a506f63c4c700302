//! `tetto db ...`: schema setup.

use std::process::ExitCode;

use anyhow::Context;
use clap::Subcommand;

use super::{runtime, Global};

#[derive(Debug, Subcommand)]
pub(crate) enum DbCommand {
    /// Create the PostGIS extensions and the tetto schema, or bring it up to date.
    ///
    /// Safe to run again and from several processes at once.
    Migrate {
        /// EPSG code of all geometries (footprints, points, DTM); required the first
        /// time, checked afterwards.
        #[arg(long)]
        srid: Option<i32>,
    },
    /// Let ROLE run workers: read inputs, claim and finish jobs, write results; nothing
    /// more (no DDL, no writes to the inputs). Creates the role (LOGIN) if missing.
    GrantWorker {
        /// Role name (letters, digits, underscores).
        role: String,
    },
    /// Let ROLE read every table and view of the tetto schema, and nothing else (for
    /// QGIS users). Creates the role (LOGIN) if missing.
    GrantReader {
        /// Role name (letters, digits, underscores).
        role: String,
    },
}

pub(crate) fn run(global: &Global, cmd: DbCommand) -> anyhow::Result<ExitCode> {
    let grant = |role: String, which: crate::db::grants::Grant| -> anyhow::Result<ExitCode> {
        let target = global.target()?;
        runtime()?.block_on(async {
            let mut client = target.connect().await?;
            crate::db::grants::grant(&mut client, &role, which)
                .await
                .with_context(|| format!("granting on {target}"))?;
            println!("{role}: {which:?} grants in place");
            Ok(ExitCode::SUCCESS)
        })
    };
    match cmd {
        DbCommand::GrantWorker { role } => grant(role, crate::db::grants::Grant::Worker),
        DbCommand::GrantReader { role } => grant(role, crate::db::grants::Grant::Reader),
        DbCommand::Migrate { srid } => {
            let target = global.target()?;
            runtime()?.block_on(async {
                let mut client = target.connect().await?;
                let report = crate::db::migrate::migrate(&mut client, srid)
                    .await
                    .with_context(|| format!("migrating {target}"))?;
                if report.applied.is_empty() {
                    tracing::info!(srid = report.srid, "schema tetto is up to date");
                } else {
                    tracing::info!(srid = report.srid, applied = ?report.applied, "schema tetto migrated");
                }
                Ok(ExitCode::SUCCESS)
            })
        }
    }
}
