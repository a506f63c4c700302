//! The command line: one file per subcommand, each turning flags into configuration.

use std::process::ExitCode;

use clap::Parser;

/// tetto: LoD2 building models from footprints, LiDAR and a DTM in PostGIS.
#[derive(Debug, Parser)]
#[command(name = "tetto", version, about, long_about = None)]
pub struct Cli {}

/// Parses the command line and runs the command.
pub fn run() -> anyhow::Result<ExitCode> {
    let _cli = Cli::parse();
    Ok(ExitCode::SUCCESS)
}
