//! `tetto status`: how far the queue is — jobs per state, rate, ETA, commonest errors.

use std::io::Write;
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;

use super::{runtime, Global};

#[derive(Debug, Args)]
pub(crate) struct StatusArgs {
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
    /// How many distinct failure reasons to show (footprint ids taken out, so one cause
    /// is one line with its count).
    #[arg(long, value_name = "N", default_value_t = 5)]
    errors: usize,
}

pub(crate) fn run(global: &Global, args: StatusArgs) -> anyhow::Result<ExitCode> {
    let target = global.target()?;
    runtime()?.block_on(async {
        let client = target.connect().await?;
        let s = crate::db::queue::status(&client, args.errors)
            .await
            .with_context(|| format!("reading the queue on {target}"))?;
        let mut out = std::io::stdout().lock();
        if args.json {
            let mut v = serde_json::to_value(&s)?;
            v["rate_per_s"] = serde_json::json!(s.rate_per_s());
            v["eta_s"] = serde_json::json!(s.eta().map(|d| d.as_secs_f64()));
            writeln!(out, "{v}")?;
        } else {
            writeln!(
                out,
                "pending {} ({} ready)  running {}  done {}  failed {}",
                s.pending, s.ready, s.running, s.done, s.failed
            )?;
            let eta = s
                .eta()
                .map_or("-".to_string(), |d| format!("{:.0} s", d.as_secs_f64()));
            writeln!(
                out,
                "rate {:.1}/s over the last minute, ETA {eta}",
                s.rate_per_s()
            )?;
            for (err, n) in &s.top_errors {
                writeln!(out, "{n:>8}  {err}")?;
            }
        }
        Ok(ExitCode::SUCCESS)
    })
}
