//! [`Lod22`]: the worker's reconstructor. It decodes a footprint's stored inputs, has
//! [`crate::terrain::building_ground`] choose the ground and [`crate::recon::reconstruct`]
//! build the solid, and maps the result onto the rows of `tetto.building` and
//! `tetto.surface`. Footprints are checked first and very long outlines simplified
//! ([`MAX_FOOTPRINT_VERTICES`]).
//!
//! With the `terrain` base mode, a building whose LoD2.2 solid on the terrain is invalid
//! or lower is tried again on the flat-percentile base, and the better one is kept.

use geo::MultiPolygon;

use super::{JobError, Reconstruct};
use crate::db::inputs::BuildingInputs;
use crate::db::store::{BuildingAttrs, BuildingModel};
use crate::io::pgraster;
use crate::params::JobParams;
use crate::recon::{self, BuildingInput, ReconError};
use crate::terrain::{building_ground, flatten, BaseMode, BuildingGround, GroundSource};

/// The LoD2.2 reconstruction with its LoD1.3/LoD1.2 fallbacks.
#[derive(Debug, Clone, Copy, Default)]
pub struct Lod22;

impl Reconstruct for Lod22 {
    fn reconstruct(
        &self,
        input: &BuildingInputs,
        params: &JobParams,
    ) -> Result<BuildingModel, JobError> {
        let id = input.footprint_id;
        if input.points.is_empty() {
            return Err(JobError::NoPoints { id });
        }
        let permanent = |m: String| JobError::Permanent(format!("footprint {id}: {m}"));
        let base_mode = params.base_mode;
        let footprint = usable_footprint(input).map_err(permanent)?;
        let tiles = input
            .dtm
            .iter()
            .map(|t| {
                pgraster::decode(&t.wkb)
                    .map(|(r, _)| r)
                    .map_err(|e| permanent(format!("DTM tile {}: {e}", t.rid)))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let ground = building_ground(&input.footprint, &input.points, tiles).map_err(permanent)?;
        if let Some(e) = &ground.dtm_unusable {
            tracing::warn!(footprint = id, error = %e, "DTM unusable; ground from points");
        }
        if ground.source == GroundSource::LowestPoint {
            // Once per run: in a cloud of the buildings alone every building is so.
            static WARNED: std::sync::Once = std::sync::Once::new();
            WARNED.call_once(|| {
                tracing::warn!(
                    footprint = id,
                    "no DTM and no ground points near the footprint: the base goes to the \
                     building's lowest point (ground_source 'lowest point'; said once a run)"
                )
            });
        }
        let ground = flatten(ground, base_mode, &footprint);
        let run = |g: &BuildingGround| {
            recon::reconstruct(
                &BuildingInput {
                    footprint: &footprint,
                    points: &input.points,
                    ground: g.ground.as_ref(),
                },
                &params.recon,
            )
            .map_err(|e: ReconError| permanent(e.to_string()))
        };
        let result = run(&ground)?;
        let complete = result.attributes.valid && result.best == recon::Lod::Lod22;
        if complete || base_mode != BaseMode::Terrain || ground.source != GroundSource::Dtm {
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
            ground_source: Some(ground.source.as_str().to_string()),
            base_mode: Some(base_mode.as_str().to_string()),
            dtm_filled: ground.filled.map(|n| n.min(i32::MAX as usize) as i32),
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
            density_params: serde_json::to_value(a.density_params).ok(),
            valid: a.valid,
            val3dity_codes: a.error_codes.iter().map(|&c| c as i32).collect(),
        },
    }
}
