//! `tetto reprocess`: queue footprints again, optionally with new parameters.

use std::process::ExitCode;

use anyhow::Context;
use clap::Args;

use super::{runtime, Global};
use crate::db::queue::Selection;

#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("which").required(true).args(["ids", "bbox", "failed", "all"])))]
pub(crate) struct ReprocessArgs {
    /// Footprint ids, comma separated.
    #[arg(long, value_delimiter = ',', value_name = "ID,...")]
    ids: Vec<i64>,
    /// Every footprint intersecting this box, in the database's SRID.
    #[arg(long, value_name = "MINX,MINY,MAXX,MAXY", allow_hyphen_values = true)]
    bbox: Option<String>,
    /// Every failed footprint.
    #[arg(long)]
    failed: bool,
    /// Every footprint.
    #[arg(long)]
    all: bool,
    /// New reconstruction parameters (a JSON object) for the queued jobs.
    #[arg(long, value_name = "JSON")]
    params: Option<String>,
}

pub(crate) fn run(global: &Global, args: ReprocessArgs) -> anyhow::Result<ExitCode> {
    let what = if !args.ids.is_empty() {
        Selection::Ids(args.ids.clone())
    } else if let Some(bbox) = &args.bbox {
        Selection::Bbox(parse_bbox(bbox)?)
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
        anyhow::ensure!(p.is_object(), "--params must be a JSON object");
    }
    let target = global.target()?;
    runtime()?.block_on(async {
        let client = target.connect().await?;
        let n = crate::db::queue::reprocess(&client, &what, params.as_ref())
            .await
            .with_context(|| format!("reprocessing on {target}"))?;
        tracing::info!(queued = n, "footprints queued");
        println!("{n}");
        Ok(ExitCode::SUCCESS)
    })
}

fn parse_bbox(s: &str) -> anyhow::Result<[f64; 4]> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .with_context(|| format!("--bbox '{s}' is not four numbers"))?;
    let [a, b, c, d] = v[..] else {
        anyhow::bail!("--bbox '{s}' wants four numbers: minx,miny,maxx,maxy");
    };
    anyhow::ensure!(a < c && b < d, "--bbox '{s}': min must be below max");
    Ok([a, b, c, d])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bbox_is_four_ordered_numbers() {
        assert_eq!(parse_bbox("-1,2.5,3,4").unwrap(), [-1.0, 2.5, 3.0, 4.0]);
        assert!(parse_bbox("1,2,3").is_err());
        assert!(parse_bbox("3,2,1,4").is_err());
        assert!(parse_bbox("a,2,3,4").is_err());
    }
}
