//! `tetto report OUT.html`: one self-contained HTML file of a run's figures
//! ([`crate::io::report`]), read through the read-only path like `export`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;
use geo::Contains;

use super::eval::{score_reference, ReferenceArgs};
use super::export::{filter_of, FilterArgs};
use super::{runtime, Global};
use crate::db::export::{best_solids, report_buildings, snapshot};
use crate::db::import::database_srid;
use crate::io::report::{self, ReportInput, WorstPicture};

#[derive(Debug, Args)]
pub(crate) struct ReportArgs {
    /// Output file (HTML, figures inline: one file to mail or archive).
    out: PathBuf,
    /// Add the footprint-detection scores (`tetto eval footprints`) against these
    /// reference footprints: GeoJSON or GeoPackage, in the database's CRS.
    #[arg(long, value_name = "FILE")]
    reference: Option<PathBuf>,
    /// The reference's identifier property or column.
    #[arg(long, value_name = "NAME", requires = "reference")]
    ref_field: Option<String>,
    /// The reference's GeoPackage layer.
    #[arg(long, requires = "reference")]
    layer: Option<String>,
    /// EPSG code of a reference file that does not say.
    #[arg(long, requires = "reference")]
    srid: Option<i32>,
    #[command(flatten)]
    filter: FilterArgs,
}

pub(crate) fn run(global: &Global, args: ReportArgs) -> anyhow::Result<ExitCode> {
    if args.reference.is_some() && args.filter.bbox_srid.is_some() {
        anyhow::bail!(
            "--reference is scored in the database's CRS: give --bbox in it, without --bbox-srid"
        );
    }
    let reference = match &args.reference {
        Some(file) => {
            let scored = score_reference(
                global,
                &ReferenceArgs {
                    reference: file.clone(),
                    ref_field: args.ref_field.clone(),
                    layer: args.layer.clone(),
                    srid: args.srid,
                    bbox: args.filter.bbox,
                },
            )?;
            Some(format!("{}\n{}", scored.scope, scored.evaluation))
        }
        None => None,
    };
    let target = global.target()?;
    let (source, buildings, worst) = runtime()?.block_on(async {
        let mut client = target.connect().await?;
        // Read-only for the session, the points read after the snapshot included.
        client
            .batch_execute("SET default_transaction_read_only = on")
            .await
            .context("making the session read-only")?;
        let source = client
            .query_one("SELECT current_database()", &[])
            .await
            .context("naming the database")?
            .get::<_, String>(0);
        let srid = database_srid(&client).await?;
        let filter = filter_of(&args.filter, srid);
        let tx = snapshot(&mut client).await?;
        let buildings = report_buildings(&tx, &filter).await?;
        if buildings.is_empty() {
            anyhow::bail!("no buildings match: nothing to report");
        }
        let worst_ids = report::worst_ids(&buildings);
        let mut solids = best_solids(&tx, &worst_ids).await?;
        tx.commit().await.context("ending the read")?;
        let mut inputs = crate::db::inputs::load(&client, &worst_ids, 0.0).await?;
        // Points imported by reference are read from their files, as a worker reads them.
        let inputs = tokio::task::spawn_blocking(move || {
            let cache = crate::worker::point_files::ChunkCache::new(0);
            crate::worker::point_files::read_referenced(&mut inputs, &cache, None);
            inputs
        })
        .await
        .context("reading the points of the worst buildings")?;
        let mut worst = Vec::with_capacity(worst_ids.len());
        for (id, input) in inputs {
            let Some(solid) = solids.remove(&id) else {
                continue;
            };
            // A building whose points cannot be read is still pictured, without them.
            let points = input
                .map(|i| {
                    i.points
                        .iter()
                        .filter(|p| i.footprint.contains(&geo::Coord { x: p.x, y: p.y }))
                        .map(|p| [p.x, p.y, p.z])
                        .collect()
                })
                .unwrap_or_default();
            worst.push(WorstPicture { id, solid, points });
        }
        anyhow::Ok((source, buildings, worst))
    })?;
    let page = report::html(&ReportInput {
        source,
        buildings,
        worst,
        reference,
    })?;
    let out = &args.out;
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| "report.html".into());
    let tmp = out.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    std::fs::write(&tmp, page.as_bytes()).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, out)
        .with_context(|| format!("renaming {} to {}", tmp.display(), out.display()))?;
    println!("{}: {:.0} KB", out.display(), page.len() as f64 / 1024.0);
    Ok(ExitCode::SUCCESS)
}
