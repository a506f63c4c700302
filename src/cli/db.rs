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
}

pub(crate) fn run(global: &Global, cmd: DbCommand) -> anyhow::Result<ExitCode> {
    match cmd {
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
