//! The command line: one file per subcommand, each turning flags into configuration and
//! calling the library. Errors are `anyhow` here and only here.

mod bench;
mod bench_chaos;
mod bench_city;
mod bench_scale;
mod db;
mod demo;
mod detect;
mod eval;
mod export;
mod export_3dtiles;
mod import;
mod qgis;
mod report;
mod reprocess;
mod status;
mod synth;
mod view;
mod work;

use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};

use crate::db::DbTarget;

/// tetto: LoD2 building models from footprints, LiDAR and a DTM in PostGIS.
///
/// The database is taken from --db, else DATABASE_URL, else the libpq PG* variables,
/// like psql.
#[derive(Debug, Parser)]
#[command(name = "tetto", version, about, long_about)]
pub struct Cli {
    /// Database URL or connection string (postgres://user@host:port/db).
    #[arg(long, global = true, value_name = "URL")]
    db: Option<String>,

    /// Log format on stderr.
    #[arg(long, global = true, value_enum, default_value_t = LogFormat::Human)]
    log_format: LogFormat,

    /// More detail in the logs (-v debug, -vv trace); RUST_LOG overrides.
    #[arg(short, long, global = true, action = clap::ArgAction::Count)]
    verbose: u8,

    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum LogFormat {
    Human,
    Json,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Set up and manage the database schema.
    #[command(subcommand)]
    Db(db::DbCommand),
    /// Run the whole pipeline on a generated town in a private PostGIS and summarise it.
    ///
    /// Without --db or DATABASE_URL a private cluster is started under --dir and left
    /// running for QGIS; running the demo again rebuilds it from scratch.
    Demo(demo::DemoArgs),
    /// Generate a synthetic town with exact truth (LAZ, GeoJSON footprints, GeoTIFF DTM).
    Synth(synth::SynthArgs),
    /// Write the results as CityJSON, CityJSONSeq, OBJ or 3D Tiles.
    #[command(subcommand)]
    Export(export::ExportCommand),
    /// Write a run report: one HTML file with the counts per LoD and fallback reason,
    /// RMSE and time histograms, RMSE against point density, a map coloured by RMSE
    /// and the twenty worst buildings pictured over their points.
    Report(report::ReportArgs),
    /// Serve a web page over the database: the buildings in 3D (CesiumJS, offline),
    /// coloured by surface kind, roof type, RMSE, LoD or height; click for attributes,
    /// search by ref. Reload after the workers store new results to see them.
    View(view::ViewArgs),
    /// Load footprints, points or a DTM into the database.
    #[command(subcommand)]
    Import(import::ImportCommand),
    /// Reconstruct queued buildings: claim, reconstruct, store, until stopped.
    Work(work::WorkArgs),
    /// Show the queue: jobs per state, rate, ETA and the commonest errors.
    Status(status::StatusArgs),
    /// Queue footprints again (by id, area, failed or all), optionally with new parameters.
    Reprocess(reprocess::ReprocessArgs),
    /// Find buildings in LiDAR points and add them as footprints (or report changes).
    #[command(subcommand)]
    Detect(detect::DetectCommand),
    /// Score results against a reference.
    #[command(subcommand)]
    Eval(eval::EvalCommand),
    /// Measure throughput (not a test).
    #[command(subcommand)]
    Bench(bench::BenchCommand),
    /// Write a QGIS project (.qgs) that opens the results from this database.
    ///
    /// Layers: buildings (3D solids), surfaces (roofs by slope), roofs by azimuth and
    /// footprints, refreshed on NOTIFY qgis. The project holds host, port, database and
    /// user, never the password (QGIS asks, or uses PGPASSWORD or ~/.pgpass).
    QgisProject(qgis::QgisProjectArgs),
}

/// Parses the command line and runs the command.
pub fn run() -> anyhow::Result<ExitCode> {
    let cli = Cli::parse();
    init_tracing(cli.log_format, cli.verbose);
    let global = Global { db: cli.db };
    match cli.command {
        Command::Db(cmd) => db::run(&global, cmd),
        Command::Import(cmd) => import::run(&global, cmd),
        Command::Demo(args) => demo::run(&global, args),
        Command::Export(cmd) => export::run(&global, cmd),
        Command::Report(args) => report::run(&global, args),
        Command::View(args) => view::run(&global, args),
        Command::Synth(args) => synth::run(args),
        Command::Work(args) => work::run(&global, args),
        Command::Status(args) => status::run(&global, args),
        Command::Reprocess(args) => reprocess::run(&global, args),
        Command::Detect(cmd) => detect::run(&global, cmd),
        Command::Eval(cmd) => eval::run(&global, cmd),
        Command::Bench(cmd) => bench::run(&global, cmd),
        Command::QgisProject(args) => qgis::run(&global, args),
    }
}

/// Options every subcommand may use.
#[derive(Debug, Clone)]
pub(crate) struct Global {
    pub(crate) db: Option<String>,
}

impl Global {
    pub(crate) fn target(&self) -> anyhow::Result<DbTarget> {
        Ok(DbTarget::resolve(self.db.as_deref())?)
    }

    /// Whether the user named a database (`--db` or `DATABASE_URL`).
    pub(crate) fn db_given(&self) -> bool {
        self.db.is_some() || std::env::var_os("DATABASE_URL").is_some()
    }
}

/// A `--bbox` value: four numbers `xmin,ymin,xmax,ymax`, min below max (a clap value
/// parser).
pub(crate) fn parse_bbox(s: &str) -> Result<[f64; 4], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|p| {
            p.trim()
                .parse::<f64>()
                .map_err(|_| format!("'{p}' is not a number"))
        })
        .collect::<Result<_, _>>()?;
    match v.as_slice() {
        [a, b, c, d] if a < c && b < d && v.iter().all(|x| x.is_finite()) => Ok([*a, *b, *c, *d]),
        [_, _, _, _] => Err("expected xmin < xmax and ymin < ymax".into()),
        _ => Err(format!("expected 4 numbers, got {}", v.len())),
    }
}

/// A multi-threaded runtime for the async edge.
pub(crate) fn runtime() -> anyhow::Result<tokio::runtime::Runtime> {
    Ok(tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()?)
}

fn init_tracing(format: LogFormat, verbose: u8) {
    use tracing_subscriber::EnvFilter;
    let default = match verbose {
        0 => "info",
        1 => "debug",
        _ => "trace",
    };
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| {
        EnvFilter::new(format!("{default},refinery_core=warn,tokio_postgres=warn"))
    });
    // Colour codes only for a person at a terminal: `| tee log` and CI logs get text.
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .with_writer(std::io::stderr);
    let _ = match format {
        LogFormat::Human => builder.with_target(false).try_init(),
        LogFormat::Json => builder.json().try_init(),
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bbox_is_four_ordered_finite_numbers() {
        assert_eq!(parse_bbox("-1,2.5,3,4"), Ok([-1.0, 2.5, 3.0, 4.0]));
        assert!(parse_bbox("1,2,3").is_err());
        assert!(parse_bbox("3,2,1,4").is_err());
        assert!(parse_bbox("a,2,3,4").is_err());
        assert!(parse_bbox("0,0,inf,1").is_err());
    }
}
