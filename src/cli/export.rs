//! `tetto export cityjson|cityjsonseq|obj`: results to files other tools read.
//!
//! Buildings are streamed from the database one at a time. The output is written to a
//! temporary file beside the target and renamed at the end, so a failed export leaves
//! no half-written file.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use clap::{Args, Subcommand};

use super::{runtime, Global};
use crate::db::export::{for_each_building, ExportFilter};
use crate::db::import::database_srid;
use crate::io::cityjson::{CityJsonSeqWriter, CityJsonWriter};
use crate::io::obj::{ObjOptions, ObjWriter};

#[derive(Debug, Subcommand)]
pub(crate) enum ExportCommand {
    /// CityJSON 2.0: one Building per footprint with LoD0 and every LoD produced,
    /// semantic surfaces and the building attributes.
    Cityjson(ExportArgs),
    /// CityJSONSeq (.city.jsonl): a header line, then one CityJSONFeature per building.
    Cityjsonseq(ExportArgs),
    /// Wavefront OBJ: one object per building, groups per surface kind.
    Obj(ObjArgs),
    /// 3D Tiles 1.1 in a directory: tileset.json and one glTF binary (.glb) per tile,
    /// surfaces coloured by kind, buildings with feature IDs and their attributes
    /// (EXT_mesh_features, EXT_structural_metadata), for CesiumJS and other viewers.
    #[command(name = "3dtiles")]
    Tiles3d(super::export_3dtiles::Tiles3dArgs),
}

#[derive(Debug, Args)]
pub(crate) struct ExportArgs {
    /// Output file.
    out: PathBuf,
    #[command(flatten)]
    filter: FilterArgs,
}

#[derive(Debug, Args)]
pub(crate) struct ObjArgs {
    /// Output file.
    out: PathBuf,
    /// LoD to write: 1.2, 1.3 or 2.2 (default: each building's best).
    #[arg(long)]
    lod: Option<String>,
    #[command(flatten)]
    filter: FilterArgs,
}

#[derive(Debug, Args)]
pub(crate) struct FilterArgs {
    /// Only buildings meeting this box: xmin,ymin,xmax,ymax.
    #[arg(long, value_name = "XMIN,YMIN,XMAX,YMAX", value_parser = super::parse_bbox, allow_hyphen_values = true)]
    pub(crate) bbox: Option<[f64; 4]>,
    /// EPSG code of --bbox (default: the database's).
    #[arg(long, requires = "bbox")]
    pub(crate) bbox_srid: Option<i32>,
    /// Only buildings for which this SQL expression is true, over tetto.building
    /// (alias b) and tetto.footprint (alias f), e.g. "b.lod = '2.2'". Runs read-only.
    #[arg(long = "where", value_name = "SQL")]
    where_sql: Option<String>,
}

/// The export filter of the flags, `--bbox` in the database's SRID unless named.
pub(crate) fn filter_of(args: &FilterArgs, srid: i32) -> ExportFilter {
    ExportFilter {
        bbox: args.bbox.map(|b| (b, args.bbox_srid.unwrap_or(srid))),
        where_sql: args.where_sql.clone(),
    }
}

/// The exports that write one file.
enum FileFormat {
    Cityjson,
    Cityjsonseq,
    Obj { lod: Option<String> },
}

pub(crate) fn run(global: &Global, cmd: ExportCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        ExportCommand::Cityjson(a) => run_file(global, FileFormat::Cityjson, &a.out, &a.filter),
        ExportCommand::Cityjsonseq(a) => {
            run_file(global, FileFormat::Cityjsonseq, &a.out, &a.filter)
        }
        ExportCommand::Obj(a) => {
            run_file(global, FileFormat::Obj { lod: a.lod }, &a.out, &a.filter)
        }
        ExportCommand::Tiles3d(a) => super::export_3dtiles::run(global, a),
    }
}

fn run_file(
    global: &Global,
    format: FileFormat,
    out: &Path,
    filter_args: &FilterArgs,
) -> anyhow::Result<ExitCode> {
    let target = global.target()?;
    runtime()?.block_on(async {
        let mut client = target.connect().await?;
        let srid = database_srid(&client).await?;
        let filter = filter_of(filter_args, srid);
        let tmp = temp_path(out);
        let file = BufWriter::new(
            File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?,
        );
        let result: anyhow::Result<u64> = async {
            let n = match &format {
                FileFormat::Cityjson => {
                    let mut w = CityJsonWriter::new(file, Some(srid as u32), 0.001)?;
                    let n = for_each_building(&mut client, &filter, |b| Ok(w.add(&b)?)).await?;
                    w.finish()?;
                    n
                }
                FileFormat::Cityjsonseq => {
                    let mut w = CityJsonSeqWriter::new(file, Some(srid as u32), 0.001)?;
                    let n = for_each_building(&mut client, &filter, |b| Ok(w.add(&b)?)).await?;
                    w.finish()?;
                    n
                }
                FileFormat::Obj { lod } => {
                    let opts = ObjOptions {
                        lod: lod.clone(),
                        origin: [0.0; 3],
                    };
                    let mut w = ObjWriter::new(file, opts)?;
                    let n = for_each_building(&mut client, &filter, |b| Ok(w.add(&b)?)).await?;
                    let (_, stats) = w.finish()?;
                    println!(
                        "{}: {} faces ({} f lines, {} faces with holes triangulated), {} buildings without LoD {}",
                        out.display(),
                        stats.faces,
                        stats.f_lines,
                        stats.triangulated,
                        stats.skipped,
                        lod.as_deref().unwrap_or("best")
                    );
                    n
                }
            };
            if n == 0 {
                anyhow::bail!("no buildings match: nothing exported");
            }
            Ok(n)
        }
        .await;
        let n = match result {
            Ok(n) => n,
            Err(e) => {
                let _ = std::fs::remove_file(&tmp);
                return Err(e.context(out.display().to_string()));
            }
        };
        std::fs::rename(&tmp, out)
            .with_context(|| format!("renaming {} to {}", tmp.display(), out.display()))?;
        println!("{}: {n} buildings", out.display());
        Ok(ExitCode::SUCCESS)
    })
}

fn temp_path(out: &Path) -> PathBuf {
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| "export".into());
    out.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}
