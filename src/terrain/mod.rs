//! Terrain: DTM grids with bilinear sampling, footprint x grid crossings, ground from points.
//!
//! - [`DtmMosaic`]: DTM tiles (from PostGIS or GeoTIFF) merged onto one grid, holes filled,
//!   sampled bilinearly between cell centres; the [`Ground`](crate::geom::Ground) the
//!   reconstruction builds bases on when there is a DTM.
//! - [`GroundFromPoints`]: the ground from class-2 points around a footprint when there
//!   is no DTM (a low percentile, flat; or a TIN rasterised to a small mosaic).
//! - [`dtm_from_points`]: ground points -> Delaunay TIN -> grid.
//! - [`drape_ring`]: a footprint ring densified at the grid crossings and lifted onto
//!   the ground, the outline of a base.
//! - [`building_ground`]: the ground one building stands on (DTM, else ground points,
//!   else its lowest point), and [`flatten`] for the flat [`BaseMode`]s.
//! - [`classify_ground`]: a progressive morphological filter for clouds without a ground
//!   class.
//!
//! Everything here is pure and deterministic; `db` and `io` supply the rasters and points.

mod base;
mod building_ground;
mod fill;
mod ground_filter;
mod mosaic;
mod neighbours;
mod points;
mod tin;

pub use base::drape_ring;
pub use building_ground::{building_ground, flatten, BaseMode, BuildingGround, GroundSource};
pub use fill::{fill_nodata, FillReport};
pub use ground_filter::{classify_ground, GroundFilterConfig};
pub use mosaic::{DtmMosaic, DEFAULT_CHORD_TOLERANCE_M};
pub use points::{GroundFromPoints, GroundPointsConfig};
pub use tin::{dtm_from_points, DtmOptions, Extent, OutsideHull};

/// Why a terrain model could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TerrainError {
    #[error("dtm tile {index}: {reason}")]
    BadTile { index: usize, reason: String },
    #[error("dtm tile {index}: {reason} (tile 0 has cell {cell_x} x {cell_y} at origin ({origin_x}, {origin_y}))")]
    Misaligned {
        index: usize,
        reason: String,
        cell_x: f64,
        cell_y: f64,
        origin_x: f64,
        origin_y: f64,
    },
    #[error("dtm mosaic: no tiles")]
    NoTiles,
    #[error("dtm mosaic: {cells} cells exceed the limit of {limit} (tiles far apart?)")]
    TooLarge { cells: usize, limit: usize },
    #[error("dtm: no cell has data and no ground points were given to fill it")]
    NoData,
    #[error(
        "ground points: {found} ground points within {radius_m} m of the footprint, need {needed}"
    )]
    TooFewGroundPoints {
        found: usize,
        needed: usize,
        radius_m: f64,
    },
    #[error("dtm from points: {0}")]
    Triangulation(String),
    #[error("invalid parameter: {0}")]
    Parameter(String),
}
