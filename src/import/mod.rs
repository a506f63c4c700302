//! Importing user files into a tetto database: footprints (GeoJSON, GeoPackage),
//! LiDAR points (LAS/LAZ) and a DTM (GeoTIFF, or built from ground points).
//!
//! Each import takes a typed config ([`FootprintConfig`], [`PointConfig`],
//! [`DtmConfig`]), reads with [`crate::io`], and writes through [`crate::db::import`],
//! which holds the SQL. It reports what it did and never prints: `cli::import` turns
//! flags into these configs and the reports into lines, `cli::demo` calls it directly.
//!
//! Point files stream: a reader thread decodes, assigns points to footprints and packs
//! them per footprint while the calling task COPYs the packed chunks; a channel of two
//! batches between them bounds the memory whatever the file size. Point files also come
//! in bulk, as directory trees or a tile index ([`PointConfig`]): then only the tiles
//! that touch a footprint are read, and those already imported are skipped.

mod detect;
mod dtm;
mod footprints;
mod points;
mod tiles;

use std::path::PathBuf;

pub use detect::{detect, ChangeLine, DetectConfig, DetectProgress, DetectReport};
pub use dtm::{dtm, DtmStored, GroundRaster};
pub use footprints::{footprints, FootprintReport};
pub use points::{points, PointFileReport, PointImport, PointProgress};

use crate::db::import::InvalidPolicy;
pub use crate::db::points::PointsMode;
use crate::db::DbError;

/// A footprint file to import.
#[derive(Debug, Clone, PartialEq)]
pub struct FootprintConfig {
    /// GeoJSON (.geojson, .json) or GeoPackage (.gpkg) file.
    pub file: PathBuf,
    /// Property or column holding the source identifier (`None`: the feature id).
    pub ref_field: Option<String>,
    /// Give features without a ref `<file stem>/<index>`.
    pub index_as_ref: bool,
    /// GeoPackage layer (`None`: the first features table).
    pub layer: Option<String>,
    /// EPSG code of a file that does not say.
    pub srid: Option<i32>,
    /// Transform from the file's CRS to the database's.
    pub reproject: bool,
    /// What to do with footprints PostGIS finds invalid.
    pub invalid: InvalidPolicy,
}

impl FootprintConfig {
    /// `file` with the defaults: refs from the feature id, the first layer, the file's
    /// CRS, no reprojection, invalid footprints refused.
    pub fn new(file: impl Into<PathBuf>) -> FootprintConfig {
        FootprintConfig {
            file: file.into(),
            ref_field: None,
            index_as_ref: false,
            layer: None,
            srid: None,
            reproject: false,
            invalid: InvalidPolicy::Reject,
        }
    }
}

/// LAS/LAZ files to import.
///
/// A file named in `files` is always read and imported (again), as asked. Files found
/// in a directory of `files` or listed in `tile_index` are a tile set: a file that
/// touches no footprint (+ `buffer_m`) is not read, and one already imported as it is
/// now (same canonical path, size, modification time and buffer) is skipped unless
/// `force`.
#[derive(Debug, Clone, PartialEq)]
pub struct PointConfig {
    /// LAS/LAZ files, and directories searched recursively for `*.las` / `*.laz`.
    pub files: Vec<PathBuf>,
    /// A GeoJSON or GeoPackage of tile extents naming each tile's file.
    pub tile_index: Option<PathBuf>,
    /// The tile index's property or column holding the file path (relative paths are
    /// relative to the index's directory).
    pub tile_path_field: String,
    /// Import the files of a tile set even when they were imported already.
    pub force: bool,
    /// EPSG code for files without a CRS record.
    pub srid: Option<i32>,
    /// Distance around a footprint within which points are kept (walls, eaves), m.
    pub buffer_m: f64,
    /// Files imported at once (at least 1).
    pub jobs: usize,
    /// Also build a DTM from the ground points of the files read, reading each once
    /// for both (`tetto import points --dtm`).
    pub dtm: Option<PointDtm>,
    /// Store the points, or leave them in the files and store where they are.
    pub mode: PointsMode,
}

/// The DTM a point import builds from the ground points of its files, as
/// `tetto import dtm --from-points` would from the same files: the same raster under
/// the same name, without a second pass over the files. Clouds without a ground class
/// are the exception: the ground filter needs every point, so they are read again.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointDtm {
    /// Cell size, m.
    pub cell_m: f64,
    /// Tile size in cells (width, height), like raster2pgsql -t.
    pub tile: (usize, usize),
}

/// The tile index field `tetto import points` reads by default: what `gdaltindex`,
/// `ogrtindex` and `pdal tindex` name theirs.
pub const DEFAULT_TILE_PATH_FIELD: &str = "location";

impl PointConfig {
    /// `files` with the defaults: no tile index, a 0.5 m buffer, two files at once.
    pub fn new(files: Vec<PathBuf>) -> PointConfig {
        PointConfig {
            files,
            tile_index: None,
            tile_path_field: DEFAULT_TILE_PATH_FIELD.to_string(),
            force: false,
            srid: None,
            buffer_m: 0.5,
            jobs: 2,
            dtm: None,
            mode: PointsMode::Stored,
        }
    }
}

/// Where a DTM comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum DtmSource {
    /// GeoTIFF files (float32/64, int16, uint16; none, DEFLATE or LZW), one at a time.
    GeoTiff,
    /// The ground-class points of LAS/LAZ files (classified first when none is class
    /// 2), as a TIN rasterised with cells of `cell_m`.
    Points { cell_m: f64 },
}

/// A DTM to import.
#[derive(Debug, Clone, PartialEq)]
pub struct DtmConfig {
    pub files: Vec<PathBuf>,
    pub source: DtmSource,
    /// EPSG code for files without one.
    pub srid: Option<i32>,
    /// Tile size in cells (width, height), like raster2pgsql -t.
    pub tile: (usize, usize),
}

impl DtmConfig {
    /// GeoTIFF `files` in tiles of 256 x 256 cells.
    pub fn new(files: Vec<PathBuf>) -> DtmConfig {
        DtmConfig {
            files,
            source: DtmSource::GeoTiff,
            srid: None,
            tile: (256, 256),
        }
    }
}

/// Why an import failed. Each file is one transaction, so a failed file wrote nothing;
/// files before it stay imported.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    #[error(transparent)]
    Footprints(#[from] crate::io::footprints::FootprintError),
    #[error(transparent)]
    Las(#[from] crate::io::las::LasError),
    #[error(transparent)]
    GeoTiff(#[from] crate::io::geotiff::GeoTiffError),
    #[error(transparent)]
    Terrain(#[from] crate::terrain::TerrainError),
    #[error(transparent)]
    Db(#[from] DbError),
    /// The database refused a file, or failed while taking it.
    #[error("{file}")]
    Store {
        file: String,
        #[source]
        source: crate::db::import::ImportError,
    },
    #[error("{file}")]
    Write {
        file: String,
        #[source]
        source: DbError,
    },
    #[error("{file}: decoding footprints")]
    StoredFootprint {
        file: String,
        #[source]
        source: crate::geom::wkb::WkbError,
    },
    #[error("{name}")]
    Encode {
        name: String,
        #[source]
        source: crate::io::pgraster::PgRasterError,
    },
    #[error("{file}: the file does not say its CRS; pass --srid N")]
    NoCrs { file: String },
    #[error("{file}: coordinates are in {unit}; tetto needs metres: reproject the file first (e.g. pdal translate with filters.reprojection out_srs=EPSG:{database})")]
    Feet {
        file: String,
        unit: &'static str,
        database: i32,
    },
    #[error("{file}: the file says EPSG:{epsg} but --srid {given} was given; drop --srid or fix the file")]
    SridContradicted { file: String, epsg: u32, given: i32 },
    #[error("{file}: {what}; pass --srid N to say which (the database is EPSG:{database})")]
    NoEpsg {
        file: String,
        what: &'static str,
        database: i32,
    },
    #[error("{file}: the file is in EPSG:{epsg}, the database in EPSG:{database}; reproject the file first (e.g. pdal translate with filters.reprojection out_srs=EPSG:{database})")]
    PointCrsMismatch {
        file: String,
        epsg: i32,
        database: i32,
    },
    #[error("{file}: the GeoTIFF has no EPSG code; pass --srid N")]
    GeoTiffNoEpsg { file: String },
    #[error("{name}: the DTM is in EPSG:{epsg}, the database in EPSG:{database}; reproject it first (gdalwarp -t_srs EPSG:{database})")]
    DtmCrsMismatch {
        name: String,
        epsg: i32,
        database: i32,
    },
    #[error("{files}: the points are classified into buildings (class 6) but none is ground (class 2), as in a cloud of the buildings alone; a DTM from them would be the roofs. Import no DTM: each base then goes to the lowest point of its building")]
    BuildingsWithoutGround { files: String },
    #[error(transparent)]
    Detect(#[from] crate::detect::DetectError),
    #[error("{files}: no point lies in --bbox {bbox:?}; the clouds cover elsewhere")]
    BoxOutsideClouds { files: String, bbox: [f64; 4] },
    #[error(transparent)]
    Classify(#[from] crate::detect::ClassifyError),
    #[error("{files}: none of the {points} points is a building return, in the files' classes (class 6) or by tetto's own classification; nothing detected, nothing written")]
    NoBuildingPoints { files: String, points: u64 },
    #[error("{file}: the LAZ file cannot be read chunk by chunk (no chunk table, or chunks of over 4 M points); import it with --points-mode stored, or rewrite it with a chunk table (laszip, pdal translate)")]
    NotChunked { file: String },
    #[error("{dir}: no .las or .laz file in this directory or below")]
    NoPointFiles { dir: String },
    #[error("{dir}: cannot list the directory")]
    ListDir {
        dir: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}: cannot read the file's size and modification time")]
    Stat {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("tile index '{index}': {reason}")]
    TileIndex { index: String, reason: String },
    #[error("tile index '{index}': {missing} of the {touching} tiles under footprints have no file, the first feature {feature} ('{location}' -> {path})")]
    TilesMissing {
        index: String,
        missing: usize,
        touching: usize,
        feature: usize,
        location: String,
        path: String,
    },
    #[error("tile index '{index}': feature {feature}: '{location}' is a URL; tetto reads local files: download the tiles under the footprints first")]
    TileUrl {
        index: String,
        feature: usize,
        location: String,
    },
    #[error("tile index '{index}'")]
    TileIndexDb {
        index: String,
        #[source]
        source: DbError,
    },
    /// A reader thread panicked or was cancelled.
    #[error("{what}")]
    Thread {
        what: &'static str,
        #[source]
        source: tokio::task::JoinError,
    },
}
