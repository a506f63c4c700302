//! `tetto qgis-project OUT.qgs`: a QGIS project opening the results from the database
//! this command connects to.
//!
//! Reads the SRID (`tetto.settings`), its definition (`spatial_ref_sys`) and the extent
//! of the results (else of the footprints) through [`crate::db::settings`], then hands
//! them to [`crate::io::qgis_project`]. The project names host, port, database and
//! user, never the password.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{bail, Context};
use clap::Args;
use tokio_postgres::config::{Host, SslMode};

use super::{runtime, Global};
use crate::db::{settings, DbTarget};
use crate::io::qgis_project::{project_xml, Crs, Extent, PgSource, QgisProject};

#[derive(Debug, Args)]
pub(crate) struct QgisProjectArgs {
    /// The project file to write (.qgs).
    out: PathBuf,
    /// Project title (default: "tetto: DBNAME").
    #[arg(long)]
    title: Option<String>,
}

pub(crate) fn run(global: &Global, args: QgisProjectArgs) -> anyhow::Result<ExitCode> {
    let target = global.target()?;
    runtime()?.block_on(write_project(&target, &args.out, args.title))?;
    Ok(ExitCode::SUCCESS)
}

/// Writes the project for the database at `target` to `out`.
pub(crate) async fn write_project(
    target: &DbTarget,
    out: &std::path::Path,
    title: Option<String>,
) -> anyhow::Result<()> {
    let project = read_project(target, title).await?;
    std::fs::write(out, project_xml(&project))
        .with_context(|| format!("writing {}", out.display()))?;
    tracing::info!(
        path = %out.display(),
        srid = project.crs.srid,
        db = %target,
        "QGIS project written"
    );
    Ok(())
}

async fn read_project(target: &DbTarget, title: Option<String>) -> anyhow::Result<QgisProject> {
    let client = target.connect().await?;
    let def = settings::srid_definition(&client)
        .await
        .map_err(|e| anyhow::anyhow!("{target}: {e}"))?;
    let srid = def.srid;
    if !def.known {
        bail!("{target}: SRID {srid} of tetto.settings is not in spatial_ref_sys");
    }
    let description =
        wkt_name(&def.wkt).unwrap_or_else(|| format!("{}:{}", def.auth_name, def.auth_srid));
    let crs = Crs {
        srid,
        auth_name: def.auth_name,
        auth_srid: def.auth_srid,
        proj4: def.proj4,
        wkt: def.wkt,
        description,
    };
    let extent = settings::data_extent(&client)
        .await
        .with_context(|| format!("reading {target}"))?
        .map(|[xmin, ymin, xmax, ymax]| {
            pad(Extent {
                xmin,
                ymin,
                xmax,
                ymax,
            })
        });
    Ok(QgisProject {
        title: title.unwrap_or_else(|| format!("tetto: {}", target.dbname())),
        source: pg_source(target),
        crs,
        extent,
    })
}

/// The connection keywords QGIS needs, from the target; the password stays behind.
fn pg_source(target: &DbTarget) -> PgSource {
    let config = target.config();
    let host = config.get_hosts().first().map(|h| match h {
        Host::Tcp(s) => s.clone(),
        #[cfg(unix)]
        Host::Unix(p) => p.display().to_string(),
    });
    let sslmode = match config.get_ssl_mode() {
        SslMode::Disable => Some("disable".to_string()),
        SslMode::Require => Some("require".to_string()),
        _ => None,
    };
    PgSource {
        host,
        port: config.get_ports().first().copied().unwrap_or(5432),
        dbname: target.dbname().to_string(),
        user: config.get_user().map(str::to_string),
        sslmode,
    }
}

/// The name in a WKT definition: `PROJCS["Amersfoort / RD New",...` gives the quoted
/// string.
fn wkt_name(wkt: &str) -> Option<String> {
    let start = wkt.find('"')? + 1;
    let len = wkt[start..].find('"')?;
    Some(wkt[start..start + len].to_string()).filter(|s| !s.is_empty())
}

/// Five percent margin around the data, at least 10 units, so a single building does
/// not fill the window edge to edge.
fn pad(e: Extent) -> Extent {
    let m = (0.05 * (e.xmax - e.xmin).max(e.ymax - e.ymin)).max(10.0);
    Extent {
        xmin: e.xmin - m,
        ymin: e.ymin - m,
        xmax: e.xmax + m,
        ymax: e.ymax + m,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_source_keeps_host_port_db_user_and_drops_the_password() {
        let t = DbTarget::parse("postgres://alice:s3cret@db.example:6543/city?sslmode=disable")
            .unwrap();
        let s = pg_source(&t);
        assert_eq!(
            s,
            PgSource {
                host: Some("db.example".to_string()),
                port: 6543,
                dbname: "city".to_string(),
                user: Some("alice".to_string()),
                sslmode: Some("disable".to_string()),
            }
        );
    }

    #[test]
    fn wkt_name_is_the_first_quoted_string() {
        assert_eq!(
            wkt_name("PROJCS[\"Amersfoort / RD New\",GEOGCS[\"Amersfoort\"]]").as_deref(),
            Some("Amersfoort / RD New")
        );
        assert_eq!(wkt_name(""), None);
    }

    #[test]
    fn a_single_building_gets_a_margin_of_at_least_ten_metres() {
        let e = pad(Extent {
            xmin: 0.0,
            ymin: 0.0,
            xmax: 8.0,
            ymax: 6.0,
        });
        assert_eq!((e.xmin, e.ymax), (-10.0, 16.0));
    }
}
