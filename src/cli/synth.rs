//! `tetto synth OUT/`: a generated town with exact truth, as files a user would have.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;

use crate::synth::{self, TownParams};

#[derive(Debug, Args)]
pub(crate) struct SynthArgs {
    /// Output directory: points.laz, footprints.geojson, dtm*.tif, truth.json.
    out: PathBuf,
    /// Buildings in the town.
    #[arg(long, default_value_t = 120)]
    buildings: usize,
    /// Seed (same seed, same files).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// LiDAR density, points per m2.
    #[arg(long, default_value_t = 8.0)]
    density: f64,
    /// Gaussian noise of the points, metres.
    #[arg(long, default_value_t = 0.04)]
    noise: f64,
}

pub(crate) fn run(args: SynthArgs) -> anyhow::Result<ExitCode> {
    let params = TownParams {
        seed: args.seed,
        buildings: args.buildings,
        density_pts_m2: args.density,
        noise_m: args.noise,
        ..TownParams::default()
    };
    // Streaming: memory stays bounded for city-sized towns.
    let files = synth::write_town_streaming(&params, &args.out)
        .with_context(|| format!("writing the town to {}", args.out.display()))?;
    println!(
        "{}: {} buildings, {} points (EPSG:{}); import with: tetto db migrate --srid {} && tetto import footprints {} --ref-field ref && tetto import dtm {} && tetto import points {}",
        args.out.display(),
        args.buildings,
        files.point_count,
        params.epsg,
        params.epsg,
        files.footprints.display(),
        files.dtm.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(" "),
        files.points.display()
    );
    Ok(ExitCode::SUCCESS)
}
