//! A footprint file into `tetto.footprint`: read with [`crate::io::footprints`] on a
//! blocking thread, merged by ref in one transaction by [`crate::db::import`].

use super::{FootprintConfig, ImportError};
use crate::db::import::{self, FootprintImport, FootprintRecord};
use crate::db::DbTarget;
use crate::geom::wkb;
use crate::io;

/// What a footprint import did.
#[derive(Debug, Clone, PartialEq)]
pub struct FootprintReport {
    /// Features read from the file.
    pub features: usize,
    /// Inserted, updated, unchanged, repaired and skipped.
    pub stored: FootprintImport,
}

/// Imports one footprint file: the file lands whole or not at all.
pub async fn footprints(
    target: &DbTarget,
    cfg: &FootprintConfig,
) -> Result<FootprintReport, ImportError> {
    let file = cfg.file.display().to_string();
    let opts = io::footprints::ReadOptions {
        ref_field: cfg.ref_field.clone(),
        layer: cfg.layer.clone(),
        index_as_ref: cfg.index_as_ref,
    };
    let path = cfg.file.clone();
    let read = tokio::task::spawn_blocking(move || io::footprints::read(&path, &opts))
        .await
        .map_err(|source| ImportError::Thread {
            what: "reading footprints",
            source,
        })??;
    let file_srid = match (cfg.srid, read.epsg) {
        (Some(s), _) => s,
        (None, Some(e)) => e as i32,
        (None, None) => return Err(ImportError::NoCrs { file }),
    };
    let records: Vec<FootprintRecord> = read
        .features
        .iter()
        .map(|f| FootprintRecord {
            index: f.index,
            reference: f.reference.clone(),
            wkb: wkb::multipolygon_to_ewkb(&f.geom, None),
            attrs: serde_json::Value::Object(f.attrs.clone()),
        })
        .collect();
    let mut client = target.connect().await?;
    let stored =
        import::import_footprints(&mut client, &records, file_srid, cfg.reproject, cfg.invalid)
            .await
            .map_err(|source| ImportError::Store { file, source })?;
    Ok(FootprintReport {
        features: records.len(),
        stored,
    })
}
