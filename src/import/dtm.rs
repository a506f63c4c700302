//! A DTM into `tetto.dtm`, as raster2pgsql stores it (one row per tile, with the file
//! name): GeoTIFF files one at a time (the next is read and encoded while this one is
//! stored, so memory does not grow with the number of files), or one raster built from
//! the ground points of LAS/LAZ files.

use std::path::PathBuf;

use super::points::{check_crs, READ_POINTS};
use super::{DtmConfig, DtmSource, ImportError};
use crate::db::import;
use crate::geom::{class, LidarPoint, Raster};
use crate::io::{geotiff, las, pgraster};
use crate::terrain;

/// One DTM source stored.
#[derive(Debug, Clone, PartialEq)]
pub struct DtmStored {
    /// The file name, or `points:` and the point files.
    pub name: String,
    /// Tiles written.
    pub tiles: usize,
    /// How the raster was built, for a DTM from points.
    pub from_points: Option<GroundRaster>,
}

/// A DTM built from points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundRaster {
    /// Ground points used.
    pub ground_points: usize,
    /// The points had no ground class and the ground filter classified them.
    pub classified: bool,
    pub width: usize,
    pub height: usize,
    pub cell_m: f64,
}

/// Imports a DTM; `stored` hears of each source as soon as it is in the database (a
/// later file failing leaves the earlier ones imported).
pub async fn dtm(
    target: &crate::db::DbTarget,
    cfg: &DtmConfig,
    mut stored: impl FnMut(&DtmStored),
) -> Result<(), ImportError> {
    let mut client = target.connect().await?;
    let db_srid = import::database_srid(&client).await?;
    let tile = cfg.tile;
    if let DtmSource::Points { cell_m } = cfg.source {
        let name = points_dtm_name(&cfg.files);
        let files = cfg.files.clone();
        let srid = cfg.srid;
        let built = tokio::task::spawn_blocking(move || {
            dtm_from_point_files(&files, srid, db_srid, cell_m)
        })
        .await
        .map_err(|source| ImportError::Thread {
            what: "DTM builder thread",
            source,
        })??;
        stored(&store_point_raster(&mut client, name, built, db_srid, tile).await?);
        return Ok(());
    }
    let (tx, mut rx) = tokio::sync::mpsc::channel::<Result<(String, Vec<Vec<u8>>), ImportError>>(1);
    let files = cfg.files.clone();
    let srid = cfg.srid;
    let reader = tokio::task::spawn_blocking(move || {
        for path in files {
            let encoded = encode_geotiff(&path, srid, db_srid, tile);
            let failed = encoded.is_err();
            if tx.blocking_send(encoded).is_err() || failed {
                return;
            }
        }
    });
    while let Some(file) = rx.recv().await {
        let (name, tiles) = file?;
        let n = store_tiles(&mut client, &name, &tiles).await?;
        stored(&DtmStored {
            name,
            tiles: n,
            from_points: None,
        });
    }
    reader.await.map_err(|source| ImportError::Thread {
        what: "GeoTIFF reader thread",
        source,
    })?;
    Ok(())
}

/// Reads one GeoTIFF and encodes its tiles; returns the file name with them.
fn encode_geotiff(
    path: &std::path::Path,
    srid: Option<i32>,
    db_srid: i32,
    tile: (usize, usize),
) -> Result<(String, Vec<Vec<u8>>), ImportError> {
    let tif = geotiff::read(path)?;
    let epsg = match (tif.epsg, srid) {
        (Some(e), _) => e as i32,
        (None, Some(s)) => s,
        (None, None) => {
            return Err(ImportError::GeoTiffNoEpsg {
                file: path.display().to_string(),
            })
        }
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| path.display().to_string());
    let tiles = encode_tiles(&name, &tif.raster, epsg, db_srid, tile)?;
    Ok((name, tiles))
}

/// Cuts a DTM into tiles of `tile` cells and encodes them as PostGIS raster WKB.
fn encode_tiles(
    name: &str,
    raster: &Raster,
    epsg: i32,
    db_srid: i32,
    (tw, th): (usize, usize),
) -> Result<Vec<Vec<u8>>, ImportError> {
    if epsg != db_srid {
        return Err(ImportError::DtmCrsMismatch {
            name: name.to_string(),
            epsg,
            database: db_srid,
        });
    }
    pgraster::tiles(raster, tw, th)
        .iter()
        .map(|t| pgraster::encode(t, epsg))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|source| ImportError::Encode {
            name: name.to_string(),
            source,
        })
}

async fn store_tiles(
    client: &mut tokio_postgres::Client,
    name: &str,
    tiles: &[Vec<u8>],
) -> Result<usize, ImportError> {
    import::import_dtm_tiles(client, name, tiles)
        .await
        .map_err(|source| ImportError::Write {
            file: name.to_string(),
            source,
        })
}

/// The name a DTM built from the points of `files` is stored under.
pub(super) fn points_dtm_name(files: &[PathBuf]) -> String {
    format!(
        "points:{}",
        files
            .iter()
            .map(|f| f.display().to_string())
            .collect::<Vec<_>>()
            .join(",")
    )
}

/// A DTM built from points, before it is stored.
pub(super) struct PointRaster {
    raster: Raster,
    ground_points: usize,
    classified: bool,
    cell_m: f64,
}

/// Encodes and stores a DTM built from points (replacing an earlier one of that name).
pub(super) async fn store_point_raster(
    client: &mut tokio_postgres::Client,
    name: String,
    built: PointRaster,
    db_srid: i32,
    tile: (usize, usize),
) -> Result<DtmStored, ImportError> {
    // The points were checked against the database's CRS as they were read.
    let tiles = encode_tiles(&name, &built.raster, db_srid, db_srid, tile)?;
    let n = store_tiles(client, &name, &tiles).await?;
    Ok(DtmStored {
        name,
        tiles: n,
        from_points: Some(GroundRaster {
            ground_points: built.ground_points,
            classified: built.classified,
            width: built.raster.width,
            height: built.raster.height,
            cell_m: built.cell_m,
        }),
    })
}

/// Reads every point of `files`, keeps the ground (classifying it first when no point
/// is class 2) and rasterises its TIN.
pub(super) fn dtm_from_point_files(
    files: &[PathBuf],
    srid: Option<i32>,
    db_srid: i32,
    cell: f64,
) -> Result<PointRaster, ImportError> {
    let mut points: Vec<LidarPoint> = Vec::new();
    for path in files {
        let mut src = las::open(path)?;
        check_crs(&src, srid, db_srid)?;
        while let Some(chunk) = src.next_chunk(READ_POINTS)? {
            points.extend(
                chunk
                    .iter()
                    .filter(|p| p.class != class::LOW_NOISE && p.class != class::HIGH_NOISE),
            );
        }
    }
    ground_raster(points, files, cell)
}

/// The DTM of `points` (the points of `files`): the TIN of their ground, classified
/// first when no point is class 2.
pub(super) fn ground_raster(
    mut points: Vec<LidarPoint>,
    files: &[PathBuf],
    cell: f64,
) -> Result<PointRaster, ImportError> {
    let mut classified = false;
    if !points.iter().any(|p| p.class == class::GROUND) {
        // A cloud classified into buildings but without ground is an extract of the
        // buildings alone: the filter would take their roofs for the terrain and put
        // every base at roof height.
        if points.iter().any(|p| p.class == class::BUILDING) {
            return Err(ImportError::BuildingsWithoutGround {
                files: files
                    .iter()
                    .map(|f| f.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
            });
        }
        terrain::classify_ground(&mut points, &terrain::GroundFilterConfig::default())?;
        classified = true;
    }
    points.retain(|p| p.class == class::GROUND);
    let opts = terrain::DtmOptions {
        extent: None,
        outside_hull: terrain::OutsideHull::Nodata,
    };
    let raster = terrain::dtm_from_points(&points, cell, &opts)?;
    Ok(PointRaster {
        raster,
        ground_points: points.len(),
        classified,
        cell_m: cell,
    })
}
