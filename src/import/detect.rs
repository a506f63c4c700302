//! `tetto detect footprints`: buildings found in LAS/LAZ files become footprints.
//!
//! Files without building returns (class 6), or all files when asked, are classified
//! by tetto's own filter first ([`classify_buildings`]: ground, height above it, the
//! shape of local planes, multiple returns).
//!
//! Every header is read and every CRS checked before a point is decoded. The clouds
//! are read together (a building across two tiles is one building), within the box
//! asked for grown by [`MARGIN_M`] so that a building across the box's edge is traced
//! whole; only buildings whose centroid lies in the box count. The detection
//! ([`crate::detect`]) and the judgement against the register
//! ([`crate::detect::change`]) run on a blocking thread; the run is written in one
//! transaction ([`crate::db::detect::store`]), or, in report mode, not at all.

use std::path::PathBuf;
use std::sync::Arc;

use geo::{Centroid, Contains, MultiPolygon, Polygon, Rect};

use super::points::check_crs;
use super::ImportError;
use crate::db::detect::{
    self as db, ChangeRecord, DetectedFootprintRecord, DetectionStored, DetectionWrite,
    OutlineRecord,
};
use crate::db::import::database_srid;
use crate::db::DbTarget;
use crate::detect::change::{
    plan_changes, ChangeKind, ChangePlan, DetectMode, FootprintSource, RegisterFootprint,
};
use crate::detect::score::scanned_area;
use crate::detect::{
    classify_buildings, detect_footprints, ClassifyReport, DetectParams, DetectedFootprint,
    UnclassifiedParams, BUILDING_CLASS,
};
use crate::geom::wkb;
use crate::geom::{class, LidarPoint};
use crate::io::las;

/// Points this far beyond `--bbox` are read too, so that a building crossing its edge
/// is traced whole, metres.
pub const MARGIN_M: f64 = 30.0;

/// A detection run.
#[derive(Debug, Clone, PartialEq)]
pub struct DetectConfig {
    /// LAS/LAZ files, read together.
    pub files: Vec<PathBuf>,
    /// Only buildings whose centroid lies in this box (database CRS): min x, min y,
    /// max x, max y.
    pub bbox: Option<[f64; 4]>,
    /// EPSG code for files without a CRS record.
    pub srid: Option<i32>,
    pub mode: DetectMode,
    pub params: DetectParams,
    /// Ignore the files' classes and classify with tetto's own filter
    /// ([`classify_buildings`]), as for files without a building class.
    pub own_classes: bool,
}

/// Points decoded so far, for a progress bar.
pub trait DetectProgress: Send + Sync {
    /// All points of the files (from their headers).
    fn total(&self, points: u64);
    fn read(&self, points: u64);
}

/// One line of the change report.
#[derive(Debug, Clone, PartialEq)]
pub struct ChangeLine {
    pub kind: ChangeKind,
    /// The register footprint's ref (demolished, rebuilt) or the detection's.
    pub reference: String,
    /// Centroid, database CRS.
    pub at: (f64, f64),
    pub area_m2: f64,
    pub building_points: usize,
    pub outline_rmse_m: Option<f64>,
}

/// What a detection run found and did.
#[derive(Debug, Clone, PartialEq)]
pub struct DetectReport {
    pub points_read: u64,
    pub building_points: usize,
    /// What tetto's own classification found, when it ran (no building class in the
    /// files, or [`DetectConfig::own_classes`]).
    pub classified: Option<ClassifyReport>,
    /// Whether the clouds hold ground returns; without, buildings are not split at
    /// steps in height.
    pub ground: bool,
    /// The point spacing used, metres.
    pub spacing_m: f64,
    /// Buildings detected in the area.
    pub detected: usize,
    /// Footprints written (by the mode); in report mode, those add-missing would add.
    pub to_write: usize,
    /// Register footprints to delete (by the mode).
    pub to_delete: usize,
    pub changes: Vec<ChangeLine>,
    /// What was written; `None` in report mode.
    pub stored: Option<DetectionStored>,
}

/// The points of the clouds over the area, and the area.
struct Cloud {
    points: Vec<LidarPoint>,
    /// Per file: the box scanned (its extent within the box asked for).
    scanned: Vec<(Rect<f64>, String)>,
    read: u64,
}

/// Detects buildings in `cfg.files` and writes them (see the module doc).
pub async fn detect(
    target: &DbTarget,
    cfg: &DetectConfig,
    progress: Arc<dyn DetectProgress>,
) -> Result<DetectReport, ImportError> {
    let mut client = target.connect().await?;
    let db_srid = database_srid(&client).await?;
    let files = || {
        cfg.files
            .iter()
            .map(|f| f.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let (paths, bbox, srid, own) = (cfg.files.clone(), cfg.bbox, cfg.srid, cfg.own_classes);
    let reader = progress.clone();
    // LAS readers are not Send: the files are opened on the thread that reads them.
    let (cloud, classified) = tokio::task::spawn_blocking(move || {
        let mut sources = Vec::with_capacity(paths.len());
        for path in &paths {
            let src = las::open(path)?;
            check_crs(&src, srid, db_srid)?;
            sources.push(src);
        }
        reader.total(sources.iter().map(|s| s.point_count).sum());
        let mut cloud = read_clouds(sources, bbox, &*reader)?;
        let given = cloud.points.iter().any(|p| p.class == BUILDING_CLASS);
        let classified = if own || !given {
            if own {
                for p in &mut cloud.points {
                    p.class = class::UNCLASSIFIED;
                }
            }
            Some(classify_buildings(
                &mut cloud.points,
                &UnclassifiedParams::default(),
            )?)
        } else {
            None
        };
        Ok::<_, ImportError>((cloud, classified))
    })
    .await
    .map_err(|source| ImportError::Thread {
        what: "reading the clouds",
        source,
    })??;
    if cloud.scanned.is_empty() {
        return Err(ImportError::BoxOutsideClouds {
            files: files(),
            bbox: bbox.unwrap_or_default(),
        });
    }
    let building_points = cloud
        .points
        .iter()
        .filter(|p| p.class == BUILDING_CLASS)
        .count();
    if building_points == 0 {
        return Err(ImportError::NoBuildingPoints {
            files: files(),
            points: cloud.points.len() as u64,
        });
    }
    let boxes: Vec<Rect<f64>> = cloud.scanned.iter().map(|(r, _)| *r).collect();
    let area = scanned_area(&boxes);
    let area_wkb = wkb::multipolygon_to_ewkb(&area, None);
    let rows = db::register(&client, &area_wkb).await?;
    let mut register = Vec::with_capacity(rows.len());
    for r in rows {
        let (geom, _) =
            wkb::read_multipolygon(&r.wkb).map_err(|source| ImportError::StoredFootprint {
                file: format!("footprint {}", r.id),
                source,
            })?;
        register.push(RegisterFootprint {
            id: r.id,
            reference: r.reference,
            geom,
            source: if r.source == "lidar" {
                FootprintSource::Lidar
            } else {
                FootprintSource::File
            },
            inside: r.inside,
        });
    }

    let mut params = cfg.params.clone();
    // A cloud of the buildings alone: a part split off by its height would stand on
    // nothing (its base goes to the lowest point under it, its own roof), so the
    // buildings stay whole.
    let ground = cloud.points.iter().any(|p| p.class == class::GROUND);
    if !ground {
        params.split_height_m = None;
    }
    let mode = cfg.mode;
    let (detection, plan, register, cloud, area) = tokio::task::spawn_blocking(move || {
        let xyz: Vec<[f64; 3]> = cloud.points.iter().map(|p| [p.x, p.y, p.z]).collect();
        let classes: Vec<u8> = cloud.points.iter().map(|p| p.class).collect();
        let detection = detect_footprints(&xyz, &classes, &params)?;
        let in_area = |p: &Polygon<f64>| p.centroid().is_some_and(|c| area.contains(&c));
        let footprints: Vec<DetectedFootprint> = detection
            .footprints
            .into_iter()
            .filter(|f| in_area(&f.polygon))
            .collect();
        let building_xy: Vec<[f64; 2]> = cloud
            .points
            .iter()
            .filter(|p| p.class == BUILDING_CLASS && area.contains(&geo::coord! {x: p.x, y: p.y}))
            .map(|p| [p.x, p.y])
            .collect();
        let plan = plan_changes(
            &footprints,
            &register,
            &building_xy,
            params.min_area_m2,
            mode,
        );
        Ok::<_, ImportError>((
            (detection.spacing_m, footprints),
            plan,
            register,
            cloud,
            area,
        ))
    })
    .await
    .map_err(|source| ImportError::Thread {
        what: "detecting buildings",
        source,
    })??;
    let (spacing_m, footprints) = detection;
    let changes = change_lines(&plan, &register);
    let mut report = DetectReport {
        points_read: cloud.read,
        building_points,
        classified,
        ground,
        spacing_m,
        detected: footprints.len(),
        to_write: if mode == DetectMode::Report {
            plan.new.len()
        } else {
            plan.write.len()
        },
        to_delete: plan.delete.len(),
        changes,
        stored: None,
    };
    if mode == DetectMode::Report {
        return Ok(report);
    }
    let write = detection_write(&plan, &footprints, &register, &cloud, &area);
    report.stored = Some(db::store(&mut client, &write).await?);
    Ok(report)
}

/// Decodes the points of every file within `bbox` (+ [`MARGIN_M`]); files whose
/// extent misses the box are not decoded.
fn read_clouds(
    sources: Vec<las::LasSource>,
    bbox: Option<[f64; 4]>,
    progress: &dyn DetectProgress,
) -> Result<Cloud, ImportError> {
    let mut cloud = Cloud {
        points: Vec::new(),
        scanned: Vec::new(),
        read: 0,
    };
    let grown = bbox.map(|b| {
        [
            b[0] - MARGIN_M,
            b[1] - MARGIN_M,
            b[2] + MARGIN_M,
            b[3] + MARGIN_M,
        ]
    });
    for mut src in sources {
        let b = src.bounds;
        let extent = [b.min[0], b.min[1], b.max[0], b.max[1]];
        let scanned = match bbox {
            None => Some(extent),
            Some(q) => overlap(extent, q),
        };
        let Some(s) = scanned else {
            progress.read(src.point_count);
            continue;
        };
        let keep =
            |x: f64, y: f64| grown.is_none_or(|g| x >= g[0] && x <= g[2] && y >= g[1] && y <= g[3]);
        cloud.read += src.read_chunks(1 << 20, |chunk| -> Result<(), ImportError> {
            cloud
                .points
                .extend(chunk.iter().filter(|p| keep(p.x, p.y)).copied());
            progress.read(chunk.len() as u64);
            Ok(())
        })?;
        if s[0] < s[2] && s[1] < s[3] {
            cloud.scanned.push((
                Rect::new((s[0], s[1]), (s[2], s[3])),
                src.path.display().to_string(),
            ));
        }
    }
    Ok(cloud)
}

/// The common part of two boxes, if any.
fn overlap(a: [f64; 4], b: [f64; 4]) -> Option<[f64; 4]> {
    let o = [
        a[0].max(b[0]),
        a[1].max(b[1]),
        a[2].min(b[2]),
        a[3].min(b[3]),
    ];
    (o[0] < o[2] && o[1] < o[3]).then_some(o)
}

fn centroid_of(g: &MultiPolygon<f64>) -> (f64, f64) {
    g.centroid()
        .map_or((f64::NAN, f64::NAN), |c| (c.x(), c.y()))
}

fn change_lines(plan: &ChangePlan, register: &[RegisterFootprint]) -> Vec<ChangeLine> {
    use geo::Area;
    plan.changes
        .iter()
        .map(|c| {
            let (reference, geom) = match (c.footprint, c.new) {
                (Some(i), _) => (register[i].reference.clone(), register[i].geom.clone()),
                (None, Some(n)) => (
                    plan.new[n].reference.clone(),
                    MultiPolygon(vec![plan.new[n].polygon.clone()]),
                ),
                (None, None) => (String::new(), MultiPolygon(vec![])),
            };
            ChangeLine {
                kind: c.kind,
                reference,
                at: centroid_of(&geom),
                area_m2: geom.unsigned_area(),
                building_points: c.building_points,
                outline_rmse_m: c.outline_rmse_m,
            }
        })
        .collect()
}

/// The rows of a run.
fn detection_write(
    plan: &ChangePlan,
    detected: &[DetectedFootprint],
    register: &[RegisterFootprint],
    cloud: &Cloud,
    area: &MultiPolygon<f64>,
) -> DetectionWrite {
    let written_from = |k: usize| {
        plan.write
            .iter()
            .find(|w| w.detection == k)
            .map(|w| w.reference.clone())
    };
    let footprints = plan
        .write
        .iter()
        .map(|w| {
            let d = &detected[w.detection];
            DetectedFootprintRecord {
                reference: w.reference.clone(),
                wkb: wkb::polygon_to_ewkb(&w.polygon, None),
                confidence: d.confidence,
                attrs: serde_json::json!({
                    "points": d.points,
                    "top_z": (d.top_z * 1000.0).round() / 1000.0,
                    "regularized": d.regularized,
                    "part_of_detection": w.polygon != d.polygon,
                }),
            }
        })
        .collect();
    let outlines = detected
        .iter()
        .zip(&plan.detections)
        .enumerate()
        .map(|(k, (d, j))| OutlineRecord {
            wkb: wkb::polygon_to_ewkb(&d.polygon, None),
            confidence: d.confidence,
            points: i32::try_from(d.points).unwrap_or(i32::MAX),
            top_z: d.top_z,
            regularized: d.regularized,
            covered: j.covered,
            written_as: written_from(k),
            under: j.under.map(|i| register[i].id),
        })
        .collect();
    let changes = plan
        .changes
        .iter()
        .map(|c| {
            // Demolished: the footprint; new: the new building; rebuilt: what the
            // points show.
            let wkb = match (c.footprint, c.new, c.detected) {
                (_, Some(n), _) => wkb::polygon_to_ewkb(&plan.new[n].polygon, None),
                (Some(i), None, None) => wkb::multipolygon_to_ewkb(&register[i].geom, None),
                (_, None, Some(k)) => wkb::polygon_to_ewkb(&detected[k].polygon, None),
                (None, None, None) => wkb::multipolygon_to_ewkb(&MultiPolygon(vec![]), None),
            };
            let written_as = c.new.and_then(|n| {
                let r = &plan.new[n].reference;
                plan.write
                    .iter()
                    .any(|w| &w.reference == r)
                    .then(|| r.clone())
            });
            ChangeRecord {
                kind: c.kind.as_str(),
                wkb,
                footprint_id: c.footprint.map(|i| register[i].id),
                written_as,
                outline: c.detected,
                building_points: i32::try_from(c.building_points).unwrap_or(i32::MAX),
                outline_rmse_m: c.outline_rmse_m,
            }
        })
        .collect();
    DetectionWrite {
        area_wkb: wkb::multipolygon_to_ewkb(area, None),
        extents: cloud
            .scanned
            .iter()
            .map(|(r, f)| (wkb::polygon_to_ewkb(&r.to_polygon(), None), f.clone()))
            .collect(),
        delete: plan.delete.iter().map(|&i| register[i].id).collect(),
        footprints,
        outlines,
        changes,
    }
}
