//! `tetto export 3dtiles DIR`: the buildings as 3D Tiles 1.1 for web viewers.
//!
//! The placements (footprint centroids) are read first and split into a quadtree
//! ([`tiles3d::quadtree`]); then each leaf's buildings are read, with PostGIS
//! transforming them to ECEF, and written as one `.glb`, so memory holds one tile at a
//! time. Everything is read in one read-only snapshot, and written into a hidden
//! directory beside `DIR` that replaces `DIR` only when the tileset is whole: an
//! interrupted export leaves the last one standing.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Context;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};

use super::export::{filter_of, FilterArgs};
use super::{runtime, Global};
use crate::db::export::{snapshot, tile_buildings, tile_placements, ExportFilter};
use crate::db::import::database_srid;
use crate::io::tiles3d::{self, LeafTile};

#[derive(Debug, Args)]
pub(crate) struct Tiles3dArgs {
    /// Output directory: tileset.json and content/*.glb. An earlier tileset there is
    /// replaced; any other non-empty directory is refused.
    dir: PathBuf,
    /// LoD to write: 1.2, 1.3 or 2.2 (default: each building's best).
    #[arg(long, value_parser = ["1.2", "1.3", "2.2"])]
    lod: Option<String>,
    /// Most buildings in one tile.
    #[arg(long, default_value_t = 250, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    max_per_tile: u32,
    #[command(flatten)]
    filter: FilterArgs,
}

pub(crate) fn run(global: &Global, args: Tiles3dArgs) -> anyhow::Result<ExitCode> {
    let dir = &args.dir;
    if dir.is_file() {
        anyhow::bail!("{}: is a file, not a directory", dir.display());
    }
    if dir.is_dir() && !dir.join("tileset.json").is_file() && !is_empty_dir(dir)? {
        anyhow::bail!(
            "{}: exists and holds no tileset.json; not replacing it (remove it or name another)",
            dir.display()
        );
    }
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| "3dtiles".into());
    let tmp = dir.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    std::fs::create_dir_all(tmp.join("content"))
        .with_context(|| format!("creating {}", tmp.display()))?;
    let started = Instant::now();
    let written = write_tileset(global, &args, &tmp);
    let summary = match written {
        Ok(s) => s,
        Err(e) => {
            let _ = std::fs::remove_dir_all(&tmp);
            return Err(e.context(dir.display().to_string()));
        }
    };
    replace_dir(&tmp, dir)?;
    let secs = started.elapsed().as_secs_f64();
    println!(
        "{}: {} buildings in {} tiles ({} triangles), {:.1} s, {:.0} buildings/s{}",
        dir.join("tileset.json").display(),
        summary.buildings,
        summary.tiles,
        summary.triangles,
        secs,
        summary.buildings as f64 / secs.max(1e-9),
        match summary.without_lod {
            0 => String::new(),
            n => format!(
                "; {n} buildings without LoD {} left out",
                args.lod.as_deref().unwrap_or("")
            ),
        }
    );
    Ok(ExitCode::SUCCESS)
}

/// What a tileset holds.
pub(crate) struct Summary {
    pub(crate) buildings: usize,
    pub(crate) tiles: usize,
    pub(crate) triangles: usize,
    pub(crate) without_lod: u64,
}

fn write_tileset(global: &Global, args: &Tiles3dArgs, tmp: &Path) -> anyhow::Result<Summary> {
    let target = global.target()?;
    runtime()?.block_on(async {
        let mut client = target.connect().await?;
        let srid = database_srid(&client).await?;
        let filter = filter_of(&args.filter, srid);
        let bar = ProgressBar::new(0);
        bar.set_style(
            ProgressStyle::with_template("{bar:30} tiles {pos}/{len} eta {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        let mut write = |uri: &str, bytes: &[u8]| -> anyhow::Result<()> {
            bar.inc(1);
            std::fs::write(tmp.join(uri), bytes).with_context(|| format!("writing {uri}"))
        };
        let (tileset, summary) = build_tileset(
            &mut client,
            &filter,
            args.lod.as_deref(),
            args.max_per_tile as usize,
            &mut write,
            &|leaves| bar.set_length(leaves as u64),
        )
        .await?;
        bar.finish_and_clear();
        let path = tmp.join("tileset.json");
        std::fs::write(&path, serde_json::to_vec_pretty(&tileset)?)
            .with_context(|| format!("writing {}", path.display()))?;
        Ok(summary)
    })
}

/// The tileset of the buildings `filter` selects, read in one snapshot: returns
/// `tileset.json` and hands each leaf's `.glb` to `write(uri, bytes)` as it is made
/// (`leaves(n)` is told the number of leaves first), so one tile is in memory at a time.
pub(crate) async fn build_tileset(
    client: &mut tokio_postgres::Client,
    filter: &ExportFilter,
    lod: Option<&str>,
    max_per_tile: usize,
    write: &mut (dyn FnMut(&str, &[u8]) -> anyhow::Result<()> + Send),
    leaves: &(dyn Fn(usize) + Sync),
) -> anyhow::Result<(serde_json::Value, Summary)> {
    let tx = snapshot(client).await?;
    let (placed, without_lod) = tile_placements(&tx, filter, lod).await?;
    if placed.is_empty() {
        anyhow::bail!("no buildings match: nothing exported");
    }
    let tree = tiles3d::quadtree(placed, max_per_tile);
    let tree_leaves = tree.leaves();
    leaves(tree_leaves.len());
    let mut written = std::collections::HashMap::new();
    let mut summary = Summary {
        buildings: 0,
        tiles: 0,
        triangles: 0,
        without_lod,
    };
    for leaf in tree_leaves {
        let buildings = tile_buildings(&tx, &leaf.ids, lod).await?;
        if buildings.is_empty() {
            continue;
        }
        let content = tiles3d::glb(&buildings)?;
        let uri = format!("content/t{}.glb", leaf.key);
        write(&uri, &content.bytes)?;
        summary.buildings += content.buildings;
        summary.triangles += content.triangles;
        summary.tiles += 1;
        written.insert(
            leaf.key.clone(),
            LeafTile {
                uri,
                center: content.center,
                region: content.region,
                bbox: content.bbox,
            },
        );
    }
    tx.commit().await.context("ending the export")?;
    let tileset = tiles3d::tileset(&tree, &|key| written.get(key).cloned())
        .context("no building could be written")?;
    Ok((tileset, summary))
}

fn is_empty_dir(dir: &Path) -> anyhow::Result<bool> {
    Ok(std::fs::read_dir(dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .next()
        .is_none())
}

/// Puts the finished `tmp` in place of `dir`, the old tileset moved aside first and
/// removed after, so that `dir` is always one whole tileset or none.
fn replace_dir(tmp: &Path, dir: &Path) -> anyhow::Result<()> {
    let old = tmp.with_extension("old");
    let had_old = dir.exists();
    if had_old {
        std::fs::rename(dir, &old)
            .with_context(|| format!("moving the earlier {} aside", dir.display()))?;
    }
    std::fs::rename(tmp, dir)
        .with_context(|| format!("renaming {} to {}", tmp.display(), dir.display()))?;
    if had_old {
        std::fs::remove_dir_all(&old)
            .with_context(|| format!("removing the earlier tileset {}", old.display()))?;
    }
    Ok(())
}
