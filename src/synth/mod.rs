//! Synthetic towns with exact truth: footprints, LiDAR points and a DTM, for tests, benchmarks and the demo.
//!
//! A town is drawn from a seed ([`TownParams`]): buildings made of rectangular wings
//! (flat, shed, gable, hip and pyramid roofs; L, T and U shapes with cross gables;
//! multi-level flat blocks; terraces of 3 to 5 units sharing party walls; courtyard
//! blocks whose footprint has a hole, and a few whose yard or passage the footprint
//! includes as open ground), with chimneys and dormers, laid out on a
//! street grid, axis-aligned or rotated, on flat, sloping or undulating terrain.
//! The same seed gives the same town, bit for bit, whatever the thread count.
//!
//! That is the legacy stock ([`Stock::Legacy`], the default). The real stock
//! ([`Stock::Real`], module `real`) draws buildings as towns have them, in the 3D
//! BAG's shares: most of several wings whose roof types and heights differ (flat
//! and shed annexes below the main eave, lean-to sheds, L, T and X junctions, flat
//! blocks at several levels), with dormers, chimneys and roof boxes.
//!
//! The truth is exact: [`SynthBuilding::roof_height`] is the roof the points were
//! sampled from (chimneys, dormers and roof boxes excluded; [`SynthBuilding::surface_height`]
//! includes them), and [`Town::terrain_height`] is the terrain the ground points and
//! the DTM cells sample; in the open part of a footprint ([`SynthBuilding::open`]) the
//! truth is the terrain.
//!
//! Two ways to use it:
//! - [`generate_town`] builds a [`Town`] in memory (for tests and the demo), and
//!   [`write_town`] writes it;
//! - [`write_town_streaming`] writes the same files without ever holding the points:
//!   lots are sampled in parallel in batches and written in order, so a
//!   10,000-building town needs memory for its footprints only. Both write the same
//!   points for the same parameters.
//!
//! Files: `points.laz`, `footprints.geojson`, `truth.json` and the DTM, `dtm.tif`
//! (see [`TownFiles`]). A streamed town whose DTM grid exceeds 2048 cells a side gets
//! tiles `dtm_RRR_CCC.tif` on the same grid instead (row 0 in the north), so the
//! raster is never whole in memory either.

mod model;
mod plan;
mod real;
mod sample;
pub mod score;
mod terrain;
mod write;

use std::path::{Path, PathBuf};

use rayon::prelude::*;

use crate::geom::{LidarPoint, Raster};

pub use model::{
    BuildingKind, Detail, DetailKind, Gap, OrientedRect, RoofClass, RoofType, SynthBuilding, Tree,
    Wing, WingRoof,
};
pub use terrain::{Terrain, TerrainKind, TERRAIN_BASE_M};
pub use write::{LazSink, TownFiles};

use sample::{Sample, Source};

/// Lots sampled together before their points are written, when streaming.
const STREAM_BATCH_LOTS: usize = 64;
/// Streamed DTMs larger than this many cells a side are written as tiles.
const DTM_TILE_CELLS: usize = 2048;

/// What town to generate. Values outside the supported ranges are clamped into them
/// (and NaN takes the default), so every parameter set gives a town.
#[derive(Debug, Clone, PartialEq)]
pub struct TownParams {
    pub seed: u64,
    /// Number of buildings (terrace units count one each).
    pub buildings: usize,
    /// Pulses per square metre, 0.5 to 100 (2 to 20 is what real surveys have).
    pub density_pts_m2: f64,
    /// Standard deviation of the gaussian noise on z, metres, 0 to 1.
    pub noise_m: f64,
    pub terrain: TerrainKind,
    /// Trees overhanging roofs (class 5, multiple returns) on about 30% of lots.
    pub trees: bool,
    /// A disc without returns on about 15% of roofs.
    pub gaps: bool,
    /// A few points on outer walls (class 6 or 1, per building).
    pub wall_points: bool,
    /// South-west corner of the town, CRS units.
    pub origin: (f64, f64),
    pub epsg: u32,
    /// DTM cell size, metres, 0.1 to 100.
    pub dtm_cell_m: f64,
    /// Which building stock the town is drawn from.
    pub stock: Stock,
}

/// The building stock a town is drawn from.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub enum Stock {
    /// The original mix (every roof type and shape, wings of one building meeting at
    /// one eave height, lower annexes tucked under the main roof). The default, so
    /// every town drawn before the real stock existed stays the same, bit for bit.
    #[default]
    Legacy,
    /// Buildings as Dutch and French towns have them, in their real shares: most of
    /// several parts whose roof types and heights differ (see the `real` module).
    Real,
}

impl Stock {
    /// `legacy` or `real`.
    pub fn as_str(self) -> &'static str {
        match self {
            Stock::Legacy => "legacy",
            Stock::Real => "real",
        }
    }

    /// The stock named by [`Stock::as_str`], if any.
    pub fn parse(name: &str) -> Option<Stock> {
        match name {
            "legacy" => Some(Stock::Legacy),
            "real" => Some(Stock::Real),
            _ => None,
        }
    }
}

impl Default for TownParams {
    fn default() -> Self {
        TownParams {
            seed: 1,
            buildings: 20,
            density_pts_m2: 8.0,
            noise_m: 0.04,
            terrain: TerrainKind::default(),
            trees: true,
            gaps: true,
            wall_points: true,
            origin: (85000.0, 447000.0),
            epsg: 28992,
            dtm_cell_m: 0.5,
            stock: Stock::default(),
        }
    }
}

impl TownParams {
    /// These parameters with every value inside its supported range.
    pub fn sanitized(&self) -> TownParams {
        let d = TownParams::default();
        let clamp = |v: f64, lo: f64, hi: f64, default: f64| {
            if v.is_nan() {
                default
            } else {
                v.clamp(lo, hi)
            }
        };
        let finite = |v: f64, default: f64| if v.is_finite() { v } else { default };
        let terrain = match self.terrain {
            TerrainKind::Flat => TerrainKind::Flat,
            TerrainKind::Slope {
                grade,
                direction_deg,
            } => TerrainKind::Slope {
                grade: clamp(grade, -0.15, 0.15, 0.02),
                direction_deg: finite(direction_deg, 0.0),
            },
            TerrainKind::Undulating {
                amplitude_m,
                wavelength_m,
            } => TerrainKind::Undulating {
                amplitude_m: clamp(amplitude_m, 0.0, 5.0, 0.6),
                wavelength_m: clamp(wavelength_m, 20.0, 1e6, 250.0),
            },
        };
        TownParams {
            seed: self.seed,
            buildings: self.buildings,
            density_pts_m2: clamp(self.density_pts_m2, 0.5, 100.0, d.density_pts_m2),
            noise_m: clamp(self.noise_m, 0.0, 1.0, d.noise_m),
            terrain,
            trees: self.trees,
            gaps: self.gaps,
            wall_points: self.wall_points,
            origin: (
                finite(self.origin.0, d.origin.0),
                finite(self.origin.1, d.origin.1),
            ),
            epsg: self.epsg,
            dtm_cell_m: clamp(self.dtm_cell_m, 0.1, 100.0, d.dtm_cell_m),
            stock: self.stock,
        }
    }
}

/// Returns sampled from one building, by what they hit.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PointCounts {
    /// Roof returns (class 6), chimneys, dormers and roof boxes excluded.
    pub roof: u64,
    /// Returns from chimneys, dormers and roof boxes (class 6).
    pub detail: u64,
    /// Wall returns (class 6 or 1).
    pub wall: u64,
}

/// A generated town in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct Town {
    pub buildings: Vec<SynthBuilding>,
    /// All returns, lot by lot.
    pub points: Vec<LidarPoint>,
    /// The terrain sampled at cell centres over the whole town.
    pub dtm: Raster,
    pub epsg: u32,
    /// The parameters the town was drawn from (sanitized).
    pub params: TownParams,
    pub terrain: Terrain,
    pub trees: Vec<Tree>,
    /// Per building, in the order of `buildings`.
    pub point_counts: Vec<PointCounts>,
}

impl Town {
    /// The exact terrain height at `(x, y)`.
    pub fn terrain_height(&self, x: f64, y: f64) -> f64 {
        self.terrain.height(x, y)
    }
}

/// Errors writing town files.
#[derive(Debug, thiserror::Error)]
pub enum SynthError {
    #[error("town file '{path}': {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("town file '{path}': {source}")]
    Las {
        path: PathBuf,
        #[source]
        source: las::Error,
    },
    #[error("town file '{path}': {source}")]
    Json {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },
    #[error("epsg {0}: does not fit a GeoTIFF key (at most 65535)")]
    Epsg(u32),
    #[error("town DTM: {0}")]
    Dtm(#[from] crate::io::geotiff::GeoTiffError),
}

/// Generates a whole town in memory. Deterministic for the parameters.
pub fn generate_town(p: &TownParams) -> Town {
    let plan = plan::plan_town(&p.sanitized());
    let samples: Vec<Vec<Sample>> = plan
        .lots
        .par_iter()
        .map(|lot| sample::sample_lot(&plan, lot))
        .collect();
    let mut counts = vec![PointCounts::default(); plan.buildings.len()];
    let total = samples.iter().map(Vec::len).sum();
    let mut points = Vec::with_capacity(total);
    for s in samples.iter().flatten() {
        count(&mut counts, s.source);
        points.push(s.point);
    }
    let dtm = plan.terrain.raster(plan.extent, plan.params.dtm_cell_m);
    Town {
        buildings: plan.buildings,
        points,
        dtm,
        epsg: plan.params.epsg,
        params: plan.params,
        terrain: plan.terrain,
        trees: plan.lots.into_iter().flat_map(|l| l.trees).collect(),
        point_counts: counts,
    }
}

fn count(counts: &mut [PointCounts], source: Source) {
    let slot = match source {
        Source::Roof(i) | Source::Detail(i) | Source::Wall(i) => counts.get_mut(i),
        Source::Ground | Source::Canopy => None,
    };
    if let Some(c) = slot {
        match source {
            Source::Roof(_) => c.roof += 1,
            Source::Detail(_) => c.detail += 1,
            _ => c.wall += 1,
        }
    }
}

fn file_paths(dir: &Path) -> Result<(PathBuf, PathBuf, PathBuf), SynthError> {
    std::fs::create_dir_all(dir).map_err(|source| SynthError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    Ok((
        dir.join("points.laz"),
        dir.join("footprints.geojson"),
        dir.join("truth.json"),
    ))
}

/// Writes an in-memory town to `dir` (created if missing): `points.laz`,
/// `footprints.geojson`, `truth.json` and `dtm.tif`.
pub fn write_town(town: &Town, dir: &Path) -> Result<TownFiles, SynthError> {
    let (laz, footprints, truth) = file_paths(dir)?;
    write::write_footprints(&footprints, &town.buildings, town.epsg)?;
    let mut sink = write::LazSink::create(&laz, town.epsg, town.params.origin)?;
    for p in &town.points {
        sink.push(p)?;
    }
    let point_count = sink.finish()?;
    write::write_truth(
        &truth,
        &write::TruthInput {
            params: &town.params,
            buildings: &town.buildings,
            counts: &town.point_counts,
            trees: &town.trees,
        },
    )?;
    let dtm = dir.join("dtm.tif");
    crate::io::geotiff::write(&dtm, &town.dtm, town.epsg)?;
    Ok(TownFiles {
        points: laz,
        footprints,
        truth,
        dtm: vec![dtm],
        point_count,
    })
}

/// Generates a town and writes it to `dir` without holding its points: lots are
/// sampled in parallel, [`STREAM_BATCH_LOTS`] at a time, and written in order. The
/// files are the same as [`write_town`] of [`generate_town`] would write.
pub fn write_town_streaming(p: &TownParams, dir: &Path) -> Result<TownFiles, SynthError> {
    let plan = plan::plan_town(&p.sanitized());
    let (laz, footprints, truth) = file_paths(dir)?;
    write::write_footprints(&footprints, &plan.buildings, plan.params.epsg)?;
    let mut counts = vec![PointCounts::default(); plan.buildings.len()];
    let mut sink = write::LazSink::create(&laz, plan.params.epsg, plan.params.origin)?;
    for batch in plan.lots.chunks(STREAM_BATCH_LOTS) {
        let samples: Vec<Vec<Sample>> = batch
            .par_iter()
            .map(|lot| sample::sample_lot(&plan, lot))
            .collect();
        for s in samples.iter().flatten() {
            count(&mut counts, s.source);
            sink.push(&s.point)?;
        }
    }
    let point_count = sink.finish()?;
    let trees: Vec<Tree> = plan.lots.iter().flat_map(|l| l.trees.clone()).collect();
    write::write_truth(
        &truth,
        &write::TruthInput {
            params: &plan.params,
            buildings: &plan.buildings,
            counts: &counts,
            trees: &trees,
        },
    )?;
    let grid = terrain::DtmGrid::new(
        plan.params.origin,
        plan.extent,
        plan.params.dtm_cell_m,
        DTM_TILE_CELLS,
    );
    let (rows, cols) = grid.tiles();
    let mut dtm = Vec::with_capacity(rows * cols);
    for r in 0..rows {
        for c in 0..cols {
            let path = if (rows, cols) == (1, 1) {
                dir.join("dtm.tif")
            } else {
                dir.join(format!("dtm_{r:03}_{c:03}.tif"))
            };
            crate::io::geotiff::write(&path, &plan.terrain.window(&grid, r, c), plan.params.epsg)?;
            dtm.push(path);
        }
    }
    Ok(TownFiles {
        points: laz,
        footprints,
        truth,
        dtm,
        point_count,
    })
}

#[cfg(test)]
mod tests;
