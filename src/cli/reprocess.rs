//! `tetto reprocess`: queue footprints again, optionally with new parameters. Bad
//! parameters are refused before anything is queued (here, and again by the database).

use std::process::ExitCode;

use anyhow::Context;
use clap::Args;

use indicatif::{ProgressBar, ProgressStyle};

use super::{runtime, Global};
use crate::db::queue::{self, ReprocessError, Selection};

#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("which").required(true).args(["ids", "bbox", "failed", "all"])))]
pub(crate) struct ReprocessArgs {
    /// Footprint ids, comma separated. If any of them has no footprint, nothing is
    /// queued and the missing ids are named.
    #[arg(long, value_delimiter = ',', value_name = "ID,...")]
    ids: Vec<i64>,
    /// Every footprint intersecting this box, in the database's SRID.
    #[arg(long, value_name = "MINX,MINY,MAXX,MAXY", value_parser = super::parse_bbox, allow_hyphen_values = true)]
    bbox: Option<[f64; 4]>,
    /// Every failed footprint.
    #[arg(long)]
    failed: bool,
    /// Every footprint, in batches of 10,000 that commit one by one, so that workers
    /// running meanwhile never wait long. Interrupted, the batches before stay queued;
    /// running it again finishes the rest.
    #[arg(long)]
    all: bool,
    /// New job parameters for the queued jobs: a JSON object overriding defaults, e.g.
    /// '{"base_mode":"flat-min","recon":{"plane_epsilon_m":0.15}}'. `base_mode` is
    /// terrain, flat-min or flat-percentile; `recon` takes the fields of the
    /// reconstruction parameters (docs/DESIGN.md section 4). An unknown key or a bad
    /// value is refused, naming the key, and nothing is queued. Without it each job keeps
    /// its own parameters.
    #[arg(long, value_name = "JSON")]
    params: Option<String>,
}

pub(crate) fn run(global: &Global, args: ReprocessArgs) -> anyhow::Result<ExitCode> {
    let what = if !args.ids.is_empty() {
        Selection::Ids(args.ids.clone())
    } else if let Some(bbox) = args.bbox {
        Selection::Bbox(bbox)
    } else if args.failed {
        Selection::Failed
    } else if args.all {
        Selection::All
    } else {
        anyhow::bail!("say which footprints: --ids, --bbox, --failed or --all");
    };
    let params: Option<serde_json::Value> = args
        .params
        .as_deref()
        .map(serde_json::from_str)
        .transpose()
        .context("--params is not valid JSON")?;
    if let Some(p) = &params {
        crate::params::check(p)?;
    }
    let target = global.target()?;
    runtime()?.block_on(async {
        let client = target.connect().await?;
        let queued = if what == Selection::All {
            let bar = ProgressBar::new_spinner();
            bar.set_style(
                ProgressStyle::with_template("{spinner} {human_pos} footprints queued, {per_sec}")
                    .unwrap_or_else(|_| ProgressStyle::default_spinner()),
            );
            let n = queue::reprocess_all_in_batches(
                &client,
                params.as_ref(),
                queue::REPROCESS_BATCH,
                |n| bar.set_position(n.max(0) as u64),
            )
            .await;
            bar.finish_and_clear();
            n
        } else {
            queue::reprocess(&client, &what, params.as_ref()).await
        };
        let n = match queued {
            Ok(n) => n,
            // The database's reason is the whole story (ids that do not exist).
            Err(ReprocessError::Refused(why)) => anyhow::bail!(why),
            Err(ReprocessError::Db(e)) => {
                return Err(e).with_context(|| format!("reprocessing on {target}"))
            }
        };
        tracing::info!(queued = n, "footprints queued");
        println!("{n}");
        Ok(ExitCode::SUCCESS)
    })
}
