//! [`Lod22`]: the worker's reconstructor. It turns a footprint's stored inputs into the
//! terrain the building stands on, runs [`crate::recon::reconstruct`] and maps the
//! result onto the rows of `tetto.building` and `tetto.surface`.
//!
//! Ground, in order: the DTM tiles under the footprint (merged across seams, holes
//! filled and counted in `dtm_filled`; tiles without any data there, filled wholly from
//! the ground points' TIN, count as "ground points"); else the ground-class points
//! around the footprint (their 10th percentile, flat); else the lowest roof point
//! ("fallback"). Footprints are checked first and very long outlines simplified
//! ([`MAX_FOOTPRINT_VERTICES`]).
//!
//! Job parameters (`tetto.job.params`, JSON): `base_mode` = `terrain` (default: every
//! base vertex on the bilinear DTM), `flat-min` (the lowest terrain height under the
//! footprint's vertices) or `flat-percentile` (the 3D BAG way: 10th percentile of them);
//! `recon` = an object overriding fields of [`crate::recon::Params`].

use geo::MultiPolygon;

use super::{JobError, Reconstruct};
use crate::db::inputs::BuildingInputs;
use crate::db::store::{BuildingAttrs, BuildingModel};
use crate::geom::{class, FlatGround, Ground};
use crate::io::pgraster;
use crate::recon::{self, BuildingInput, Params, ReconError};
use crate::terrain::{DtmMosaic, GroundFromPoints, GroundPointsConfig};

/// The LoD2.2 reconstruction with its LoD1.3/LoD1.2 fallbacks.
#[derive(Debug, Clone, Copy, Default)]
pub struct Lod22;

/// How the base of a building is placed on the terrain.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BaseMode {
    Terrain,
    FlatMin,
    FlatPercentile,
}

impl BaseMode {
    pub fn as_str(self) -> &'static str {
        match self {
            BaseMode::Terrain => "terrain",
            BaseMode::FlatMin => "flat-min",
            BaseMode::FlatPercentile => "flat-percentile",
        }
    }

    fn parse(params: &serde_json::Value) -> Result<BaseMode, String> {
        match params.get("base_mode").and_then(|v| v.as_str()) {
            None | Some("terrain") => Ok(BaseMode::Terrain),
            Some("flat-min") => Ok(BaseMode::FlatMin),
            Some("flat-percentile") => Ok(BaseMode::FlatPercentile),
            Some(other) => Err(format!(
                "parameter base_mode '{other}': expected terrain, flat-min or flat-percentile"
            )),
        }
    }
}

/// The ground of one building and where it came from.
struct BuildingGround {
    ground: Box<dyn Ground + Send>,
    source: &'static str,
    filled: Option<i32>,
}

impl Reconstruct for Lod22 {
    fn reconstruct(
        &self,
        input: &BuildingInputs,
        params: &serde_json::Value,
    ) -> Result<BuildingModel, JobError> {
        let id = input.footprint_id;
        if input.points.is_empty() {
            return Err(JobError::NoPoints { id });
        }
        let permanent = |m: String| JobError::Permanent(format!("footprint {id}: {m}"));
        let base_mode = BaseMode::parse(params).map_err(permanent)?;
        let recon_params: Params = match params.get("recon") {
            Some(v) => serde_json::from_value(v.clone())
                .map_err(|e| permanent(format!("parameter recon: {e}")))?,
            None => Params::default(),
        };
        let footprint = usable_footprint(input).map_err(permanent)?;
        let ground = building_ground(input).map_err(permanent)?;
        let ground = flatten(ground, base_mode, &footprint);
        let run = |g: &BuildingGround| {
            recon::reconstruct(
                &BuildingInput {
                    footprint: &footprint,
                    points: &input.points,
                    ground: g.ground.as_ref(),
                },
                &recon_params,
            )
            .map_err(|e: ReconError| permanent(e.to_string()))
        };
        let result = run(&ground)?;
        let complete = result.attributes.valid && result.best == recon::Lod::Lod22;
        if complete || base_mode != BaseMode::Terrain || ground.source != "dtm" {
            return Ok(model(result, &ground, base_mode));
        }
        // A base that follows the terrain is worth less than a valid LoD2.2 solid: try
        // the 3D BAG's flat base before settling for an invalid or lower-LoD model.
        let codes = result.attributes.error_codes.clone();
        let flat = flatten(ground, BaseMode::FlatPercentile, &footprint);
        let mut retry = run(&flat)?;
        let better =
            retry.attributes.valid && (!result.attributes.valid || retry.best > result.best);
        if !better {
            return Ok(model(result, &flat, base_mode));
        }
        let why = match result.lod_reason.as_deref() {
            Some(r) => format!("on the terrain base: {r}; flat base instead"),
            None => format!("terrain base invalid (val3dity {codes:?}); flat base instead"),
        };
        retry.lod_reason = Some(match retry.lod_reason.take() {
            Some(r) => format!("{why}; {r}"),
            None => why,
        });
        let mut m = model(retry, &flat, BaseMode::FlatPercentile);
        m.attrs.val3dity_codes = codes.iter().map(|&c| c as i32).collect();
        Ok(m)
    }
}

/// Footprints with more vertices are simplified before reconstruction (a 10,000-vertex
/// outline is already far beyond any surveyed building; arrangement and wall building
/// grow with the vertex count).
pub const MAX_FOOTPRINT_VERTICES: usize = 10_000;

/// Tolerance of that simplification, m.
const SIMPLIFY_TOLERANCE_M: f64 = 0.01;

/// The footprint as reconstruction may use it: checked with the importer's rules
/// (rows written by SQL or QGIS skip the importer), and simplified when it has more
/// than [`MAX_FOOTPRINT_VERTICES`] vertices.
fn usable_footprint(input: &BuildingInputs) -> Result<MultiPolygon<f64>, String> {
    use crate::io::footprints::{validate, FootprintFeature};
    use geo::{CoordsIter, SimplifyVwPreserve};
    let check = |geom: MultiPolygon<f64>| {
        let feature = FootprintFeature {
            index: 0,
            reference: input.footprint_ref.clone(),
            geom,
            attrs: Default::default(),
        };
        match validate(&feature) {
            Ok(()) => Ok(feature.geom),
            Err(e) => Err(format!(
                "invalid geometry: {}{}",
                e.problem,
                e.at.map(|(x, y)| format!(" at ({x:.3}, {y:.3})"))
                    .unwrap_or_default()
            )),
        }
    };
    let footprint = check(input.footprint.clone())?;
    let n = footprint.coords_count();
    if n <= MAX_FOOTPRINT_VERTICES {
        return Ok(footprint);
    }
    // Visvalingam-Whyatt with topology preservation: the result stays valid. Its
    // tolerance is an area; a vertex off the line by d over a span L has area d * L / 2.
    let simplified = footprint.simplify_vw_preserve(SIMPLIFY_TOLERANCE_M * SIMPLIFY_TOLERANCE_M);
    let m = simplified.coords_count();
    if m > MAX_FOOTPRINT_VERTICES {
        return Err(format!(
            "{n} vertices, still {m} after simplification; at most {MAX_FOOTPRINT_VERTICES} are reconstructed"
        ));
    }
    tracing::warn!(
        footprint = input.footprint_id,
        vertices = n,
        simplified = m,
        "footprint simplified before reconstruction"
    );
    check(simplified).map_err(|e| format!("after simplifying {n} vertices to {m}: {e}"))
}

fn building_ground(input: &BuildingInputs) -> Result<BuildingGround, String> {
    if !input.dtm.is_empty() {
        let tiles = input
            .dtm
            .iter()
            .map(|t| {
                pgraster::decode(&t.wkb)
                    .map(|(r, _)| r)
                    .map_err(|e| format!("DTM tile {}: {e}", t.rid))
            })
            .collect::<Result<Vec<_>, _>>()?;
        // Ground points fill DTM holes where they can; neighbours do the rest.
        let ground_points: Vec<_> = input
            .points
            .iter()
            .filter(|p| p.class == class::GROUND)
            .copied()
            .collect();
        let mosaic = if ground_points.is_empty() {
            DtmMosaic::new(tiles)
        } else {
            DtmMosaic::with_ground_points(tiles, &ground_points)
        };
        match mosaic {
            Ok(m) => {
                // Only the holes under this footprint count, not its neighbours'.
                let filled = footprint_box(&input.footprint)
                    .map_or(0, |(min, max)| m.filled_within(min, max));
                // Tiles with no data at all under here: the surface is the ground
                // points' TIN, and the building says so.
                let report = m.fill_report();
                let source = if report.filled() == report.cells {
                    "ground points"
                } else {
                    "dtm"
                };
                return Ok(BuildingGround {
                    filled: Some(filled.min(i32::MAX as usize) as i32),
                    ground: Box::new(m),
                    source,
                });
            }
            // A DTM with no data at all under the footprint: use the points instead.
            Err(e) => {
                tracing::warn!(footprint = input.footprint_id, error = %e, "DTM unusable; ground from points")
            }
        }
    }
    let cfg = GroundPointsConfig::default();
    for poly in &input.footprint.0 {
        if let Ok(GroundFromPoints::Flat { height, .. }) =
            GroundFromPoints::percentile(&input.points, poly, &cfg)
        {
            return Ok(BuildingGround {
                ground: Box::new(FlatGround(height)),
                source: "ground points",
                filled: None,
            });
        }
    }
    // No ground at all: the base goes under the lowest point, and the building says so.
    let lowest = input
        .points
        .iter()
        .map(|p| p.z)
        .fold(f64::INFINITY, f64::min);
    if !lowest.is_finite() {
        return Err("points have no finite height".into());
    }
    Ok(BuildingGround {
        ground: Box::new(FlatGround(lowest)),
        source: "fallback",
        filled: None,
    })
}

/// The footprint's bounding box, `None` when it has no vertex.
fn footprint_box(footprint: &MultiPolygon<f64>) -> Option<([f64; 2], [f64; 2])> {
    use geo::BoundingRect;
    footprint
        .bounding_rect()
        .map(|r| ([r.min().x, r.min().y], [r.max().x, r.max().y]))
}

/// For the flat base modes, one height from the terrain under the footprint vertices.
fn flatten(g: BuildingGround, mode: BaseMode, footprint: &MultiPolygon<f64>) -> BuildingGround {
    if mode == BaseMode::Terrain {
        return g;
    }
    let mut z: Vec<f64> = footprint
        .0
        .iter()
        .flat_map(|p| p.exterior().0.iter())
        .map(|c| g.ground.height(c.x, c.y))
        .filter(|z| z.is_finite())
        .collect();
    if z.is_empty() {
        return g;
    }
    z.sort_by(f64::total_cmp);
    let height = match mode {
        BaseMode::FlatMin => z[0],
        _ => z[((z.len() - 1) as f64 * 0.1).round() as usize],
    };
    BuildingGround {
        ground: Box::new(FlatGround(height)),
        ..g
    }
}

fn model(r: recon::Reconstruction, ground: &BuildingGround, base_mode: BaseMode) -> BuildingModel {
    let a = &r.attributes;
    let lod = r.best;
    let solid = r.best_solid().clone();
    let surfaces = a.faces.clone();
    let finite = |v: f64| v.is_finite().then_some(v);
    BuildingModel {
        lod,
        solid,
        lod12: Some(r.lod12.clone()),
        lod13: r.lod13.clone(),
        lod22: r.lod22.clone(),
        surfaces,
        attrs: BuildingAttrs {
            lod_reason: r.lod_reason.clone(),
            roof_type: Some(a.roof_type.as_str().to_string()),
            roof_planes: Some(a.roof_planes.min(i32::MAX as usize) as i32),
            ground_height: finite(a.ground_height_min),
            ground_source: Some(ground.source.to_string()),
            base_mode: Some(base_mode.as_str().to_string()),
            dtm_filled: ground.filled,
            h_min: finite(a.h_min),
            h_50p: finite(a.h_50p),
            h_70p: finite(a.h_70p),
            h_max: finite(a.h_max),
            volume: finite(a.volume),
            roof_area: finite(a.roof_area),
            rmse: finite(a.rmse),
            point_count: Some(a.point_count.min(i32::MAX as usize) as i32),
            point_density: finite(a.density),
            open_area: finite(a.open_area),
            valid: a.valid,
            val3dity_codes: a.error_codes.iter().map(|&c| c as i32).collect(),
        },
    }
}
