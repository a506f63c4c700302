//! Pure LoD2.2 reconstruction: footprint + points + ground in, solid out. No I/O, no
//! async, no database types.
//!
//! [`reconstruct`] runs the stages of DESIGN section 5 in the 2.5D form of City3D's
//! binary program, as roofer does, one module and one `<Stage>Config` per stage:
//!
//! 1. [`points`]: roof evidence by class (or height and returns), ground evidence,
//!    thinning ([`points::gather`], [`points::PointsConfig`]);
//! 2. [`planes`]: region growing on PCA normals, merging, regularization to the
//!    footprint's [`directions`] ([`planes::detect_roof`], [`planes::PlaneConfig`]);
//! 3. [`lines`]: ridges/hips/valleys (plane intersections), step edges and yard edges
//!    ([`lines::detect_with_yard`], [`lines::LineConfig`]);
//! 4. [`arrangement`]: the footprint cut by the lines into cells sharing edges
//!    ([`ArrangementConfig`]);
//! 5. [`select`]: one plane or "no roof" per cell, data fit + boundary length + roof
//!    preference, solved exactly by parts (branch and bound; HiGHS for a part the
//!    search cannot settle; greedy past the size cap) ([`select::SelectConfig`],
//!    [`select::OpenConfig`]);
//! 6. [`repair`]: the roofed cells extruded ([`solid`]: roofs lifted, walls where
//!    heights differ, base on the terrain) and validated
//!    ([`crate::geom::validate`]), cells relabelled at a fault;
//! 7. [`fallback`]: the LoD1.3 (one flat height per height cluster) and LoD1.2 (one
//!    height) solids ([`fallback::FallbackConfig`]); the best valid of LoD2.2, LoD1.3,
//!    LoD1.2 wins;
//! 8. [`attributes`]: heights, areas, roof type, fit ([`AttributesConfig`]).
//!
//! Each stage's time goes into [`Timings`]. The configs come from [`Params`] with
//! `from_params`, scaled by the measured density where thresholds count points;
//! their `Default` is that of `Params::default()` at [`DEFAULT_DENSITY`].
//!
//! Everything runs in local coordinates (the footprint's first vertex, rounded to the
//! metre, is the origin) and is deterministic: ordered maps only, no threads, HiGHS
//! single-threaded with a fixed seed. The only permanent failures are a footprint
//! without usable points and an unusable footprint ([`ReconError`]).
//!
//! # Example
//!
//! A 10 x 8 m house with a gable roof (eaves at 3 m, ridge at 5 m along the long
//! axis), sampled at 16 points per m2:
//!
//! ```
//! use geo::{LineString, MultiPolygon, Polygon};
//! use tetto::geom::{class, validate::validate, FlatGround, LidarPoint};
//! use tetto::recon::{reconstruct, BuildingInput, Lod, Params, RoofType};
//!
//! let ring = vec![(0.0, 0.0), (10.0, 0.0), (10.0, 8.0), (0.0, 8.0), (0.0, 0.0)];
//! let footprint = MultiPolygon(vec![Polygon::new(LineString::from(ring), vec![])]);
//! let roof = |y: f64| 5.0 - 0.5 * (y - 4.0).abs();
//! let points: Vec<LidarPoint> = (0..40 * 32)
//!     .map(|i| {
//!         let (x, y) = (0.125 + 0.25 * (i % 40) as f64, 0.125 + 0.25 * (i / 40) as f64);
//!         LidarPoint {
//!             x,
//!             y,
//!             // A millimetre of deterministic noise, as a scanner gives.
//!             z: roof(y) + 0.001 * ((i * 7919 % 13) as f64 - 6.0),
//!             class: class::BUILDING,
//!             return_number: 1,
//!             number_of_returns: 1,
//!         }
//!     })
//!     .collect();
//! let input = BuildingInput { footprint: &footprint, points: &points, ground: &FlatGround(0.0) };
//!
//! let rec = reconstruct(&input, &Params::default()).expect("a building");
//! assert_eq!(rec.best, Lod::Lod22, "{:?}", rec.lod_reason);
//! assert!(validate(rec.best_solid()).is_empty());
//! assert_eq!(rec.attributes.roof_type, RoofType::Gable);
//! assert_eq!(rec.attributes.roof_planes, 2);
//! // Volume: 80 m2 at 3 m plus the prism under the roof, 10 x 8 x 2 / 2.
//! assert!((rec.attributes.volume - 320.0).abs() < 3.0, "{}", rec.attributes.volume);
//! ```

pub mod arrangement;
pub mod attributes;
pub mod directions;
pub mod fallback;
pub mod footprint_lines;
pub mod grid;
pub mod lines;
pub mod plane_split;
pub mod planes;
pub mod points;
pub mod refine;
pub mod regularize;
pub mod repair;
pub mod select;
pub mod solid;

use std::collections::{BTreeMap, BTreeSet};
use std::time::{Duration, Instant};

use geo::{Area, Coord, MapCoords, MultiPolygon};
use nalgebra::Point3;
use sha2::{Digest, Sha256};

pub use attributes::{FaceAttributes, RoofType};

use crate::geom::{validate::validate, Face, Ground, LidarPoint, Solid, SurfaceKind};
use arrangement::{ArrangementError, PlanarGraph};
use planes::RoofPlane;
use points::Evidence;
use repair::RoofedPart;
use select::{OpenConfig, SelectConfig};
use solid::LocalGround;

/// Reconstruction parameters. Defaults suit AHN-like clouds (8-20 pts/m2);
/// the point-count thresholds scale with the measured density.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Unclassified returns count as roof only this far above the ground, m.
    pub min_height_m: f64,
    /// Clouds denser than this (pts/m2 inside the footprint) are thinned to it.
    pub thin_above_density: f64,
    /// At most about this many points are reconstructed from: larger buildings are
    /// thinned further (100,000 m2 at 20 pts/m2 to 3 pts/m2), which bounds the time
    /// and memory of one building.
    pub max_points: usize,
    /// Neighbours per point for normals and region growing.
    pub knn: usize,
    /// Largest point-to-plane distance in region growing, m.
    pub plane_epsilon_m: f64,
    /// Largest normal deviation in region growing, degrees.
    pub plane_normal_angle_deg: f64,
    /// Smallest roof plane, m2; times the density gives the minimum support.
    pub plane_min_area_m2: f64,
    /// Lower bound of the minimum support, points.
    pub plane_min_points: usize,
    /// Neighbouring planes closer than this in orientation are merged, degrees.
    pub merge_angle_deg: f64,
    /// Planes flatter than this become horizontal, degrees.
    pub flat_slope_deg: f64,
    /// Plane directions and step lines within this of a footprint direction snap to it,
    /// degrees.
    pub snap_angle_deg: f64,
    /// Height difference along a plane boundary that makes it a step edge, m.
    pub step_min_m: f64,
    /// Shortest roof line, m.
    pub line_min_length_m: f64,
    /// Step edges pass through a footprint corner closer than this, m.
    pub anchor_m: f64,
    /// At most this many lines cut the footprint.
    pub max_lines: usize,
    /// No split leaves a cell smaller than this, m2.
    pub min_cell_area_m2: f64,
    /// Residuals above this count as this in the data term, m.
    pub residual_cap_m: f64,
    /// Boundary cost per metre of edge between different planes, per point/m2.
    pub smoothness: f64,
    /// Larger labelling problems skip HiGHS for the greedy labelling (variables).
    pub ilp_max_vars: usize,
    /// HiGHS time limit, s.
    pub ilp_time_limit_s: f64,
    /// HiGHS relative MIP gap.
    pub mip_rel_gap: f64,
    /// Roof preference: leaving a cell without roof costs this share of
    /// `residual_cap_m` times the return density (roof and ground returns per m2 of
    /// footprint) per m2, so a cell goes open only where its ground returns outnumber
    /// its roof returns by about this share of the density, and a cell without
    /// returns (a data gap) keeps its roof.
    pub roof_preference: f64,
    /// Open (no-roof) regions smaller than this are noise and get roofed, m2.
    pub open_min_area_m2: f64,
    /// Open regions narrower than this (twice area over perimeter) are noise, m:
    /// ground returns along a footprint edge are a misaligned footprint, not a yard.
    pub open_min_width_m: f64,
    /// Open regions with fewer ground returns than this share of the return density
    /// times their area are noise.
    pub open_min_ground_share: f64,
    /// Lower bound of the ground returns of an open region, points.
    pub open_min_points: usize,
    /// Roof height quantile of the flat LoD1.2/1.3 roofs.
    pub flat_roof_quantile: f64,
    /// Flat LoD1.3 parts closer than this in height share one height, m.
    pub lod13_step_m: f64,
    /// Sloped planes regularized one by one (snapping) or jointly (the quadratic
    /// program of [`regularize`]). Not a job parameter (not serialized): the
    /// alternative is measured from the examples (`RECON_REGULARIZATION=qp`).
    #[serde(skip)]
    pub plane_regularization: regularize::Regularization,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            min_height_m: 1.0,
            thin_above_density: 20.0,
            max_points: 300_000,
            knn: 10,
            plane_epsilon_m: 0.2,
            plane_normal_angle_deg: 20.0,
            plane_min_area_m2: 1.0,
            plane_min_points: 6,
            merge_angle_deg: 8.0,
            flat_slope_deg: 4.0,
            snap_angle_deg: 10.0,
            step_min_m: 0.4,
            line_min_length_m: 0.8,
            anchor_m: 0.3,
            max_lines: 60,
            min_cell_area_m2: 0.3,
            residual_cap_m: 1.0,
            smoothness: 0.03,
            ilp_max_vars: 6000,
            ilp_time_limit_s: 2.0,
            mip_rel_gap: 1e-3,
            roof_preference: 0.4,
            open_min_area_m2: 4.0,
            open_min_width_m: 1.5,
            open_min_ground_share: 0.3,
            open_min_points: 8,
            flat_roof_quantile: 0.7,
            lod13_step_m: 0.5,
            plane_regularization: regularize::Regularization::Snap,
        }
    }
}

impl Params {
    /// A stable hex digest (SHA-256) of the parameter values, for provenance.
    pub fn hash(&self) -> String {
        hex::encode(Sha256::digest(format!("{self:?}").as_bytes()))
    }
}

/// One building to reconstruct. Points are those the caller cropped around the
/// footprint (with a small buffer); coordinates in the footprint's CRS, metres.
pub struct BuildingInput<'a> {
    pub footprint: &'a MultiPolygon<f64>,
    pub points: &'a [LidarPoint],
    pub ground: &'a dyn Ground,
}

/// Level of detail.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Lod {
    Lod12,
    Lod13,
    Lod22,
}

impl Lod {
    /// "1.2", "1.3" or "2.2".
    pub fn as_str(self) -> &'static str {
        match self {
            Lod::Lod12 => "1.2",
            Lod::Lod13 => "1.3",
            Lod::Lod22 => "2.2",
        }
    }
}

/// Time spent per stage. A stage run twice (the roofs-only arrangement and selection
/// after a failed open yard) counts both runs.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Timings {
    /// Stage 1: roof and ground evidence.
    pub points: Duration,
    /// Stage 2: plane detection.
    pub planes: Duration,
    /// Stage 3: roof and yard lines.
    pub lines: Duration,
    /// Stage 4: the footprint partition.
    pub arrangement: Duration,
    /// Stage 5: the labelling.
    pub select: Duration,
    /// Stage 6: the LoD2.2 extrusions, validations and relabellings.
    pub repair: Duration,
    /// Stage 7: the LoD1.2 and LoD1.3 solids.
    pub solid: Duration,
    /// Stage 8: the attributes and the choice of the best solid.
    pub attributes: Duration,
    /// The whole reconstruction.
    pub total: Duration,
}

/// Building attributes, about the best solid unless said otherwise.
#[derive(Debug, Clone, PartialEq)]
pub struct Attributes {
    pub roof_type: RoofType,
    /// Roof planes the LoD2.2 roof uses.
    pub roof_planes: usize,
    pub ground_height_min: f64,
    pub ground_height_mean: f64,
    /// Roof point height quantiles, m.
    pub h_min: f64,
    pub h_50p: f64,
    pub h_70p: f64,
    pub h_max: f64,
    /// m3.
    pub volume: f64,
    /// Sum of roof face areas, m2.
    pub roof_area: f64,
    /// RMS 3D distance of the roof points in the footprint to the best solid, m.
    pub rmse: f64,
    /// Roof points inside the footprint.
    pub point_count: usize,
    /// Roof points per m2 of footprint.
    pub density: f64,
    pub valid: bool,
    /// val3dity codes of the best solid (empty when valid).
    pub error_codes: Vec<u16>,
    /// How the cells were labelled.
    pub solver: &'static str,
    /// Planes detected, roof lines found and arrangement cells made (LoD2.2 attempt).
    pub planes_detected: usize,
    pub roof_lines: usize,
    pub cells: usize,
    /// Share of the roof points that lie on a detected plane.
    pub inlier_fraction: f64,
    /// Footprint area the LoD2.2 solid leaves open (no-roof cells: yards, passages
    /// with ground returns), m2; 0 when the best solid is not LoD2.2.
    pub open_area: f64,
    /// Why cells the selection left open were roofed after all, if they were.
    pub open_roofed_reason: Option<String>,
    /// The density-scaled thresholds the LoD2.2 attempt used.
    pub density_params: DensityParams,
    pub timings: Timings,
    /// One per face of the best solid, in face order.
    pub faces: Vec<FaceAttributes>,
}

/// The thresholds that follow the building's roof evidence density, as this building
/// used them (MEDUSA scales its parameters with the density): stored with the model
/// (`tetto.building.density_params`) so that a result can be read against them.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct DensityParams {
    /// Roof evidence density the thresholds were scaled for, points per m2.
    pub density: f64,
    /// Fewest points a roof plane needs: `plane_min_area_m2` times the density, at
    /// least `plane_min_points`.
    pub plane_min_points: usize,
    /// Point spacing the line stage traces step edges at, `1 / sqrt(density)`, m.
    pub line_spacing_m: f64,
    /// The selection's cost per metre of boundary between cells of different labels,
    /// `smoothness` times the density.
    pub boundary_cost_per_m: f64,
    /// Largest distance of a point to its plane, m. Not scaled: it follows the noise.
    pub plane_epsilon_m: f64,
}

impl DensityParams {
    /// The stage configs' density-scaled thresholds of `params` at `density`.
    pub fn new(params: &Params, density: f64) -> Self {
        let planes = planes::PlaneConfig::from_params(params, density);
        DensityParams {
            density,
            plane_min_points: planes.min_points,
            line_spacing_m: lines::LineConfig::from_params(params, density).spacing_m,
            boundary_cost_per_m: SelectConfig::from_params(params, density).lambda,
            plane_epsilon_m: planes.epsilon_m,
        }
    }
}

/// The result: the best solid and the lower LoDs.
#[derive(Debug, Clone, PartialEq)]
pub struct Reconstruction {
    pub best: Lod,
    pub lod12: Solid,
    pub lod13: Option<Solid>,
    pub lod22: Option<Solid>,
    /// Why the best is not LoD2.2.
    pub lod_reason: Option<String>,
    pub attributes: Attributes,
}

impl Reconstruction {
    /// The best solid.
    pub fn best_solid(&self) -> &Solid {
        match self.best {
            Lod::Lod22 => self.lod22.as_ref().unwrap_or(&self.lod12),
            Lod::Lod13 => self.lod13.as_ref().unwrap_or(&self.lod12),
            Lod::Lod12 => &self.lod12,
        }
    }
}

/// Permanent failures.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReconError {
    #[error("point selection: no usable roof points inside the footprint ({given} points given, footprint {area_m2:.1} m2)")]
    NoPoints { given: usize, area_m2: f64 },
    #[error("footprint: {reason}")]
    InvalidFootprint { reason: String },
}

/// Roof evidence density, points per m2, that the stage configs' `Default` assume: an
/// AHN3-like cloud.
pub const DEFAULT_DENSITY: f64 = 10.0;

impl points::PointsConfig {
    /// Stage 1 settings of `params`.
    pub fn from_params(params: &Params) -> Self {
        points::PointsConfig {
            min_height_m: params.min_height_m,
            thin_above_density: params.thin_above_density,
            max_points: params.max_points,
        }
    }
}

impl Default for points::PointsConfig {
    fn default() -> Self {
        Self::from_params(&Params::default())
    }
}

impl planes::PlaneConfig {
    /// Stage 2 settings of `params` for roof evidence of `density` points per m2: a
    /// plane needs `plane_min_area_m2` of it, and at least `plane_min_points`.
    pub fn from_params(params: &Params, density: f64) -> Self {
        planes::PlaneConfig {
            k: params.knn,
            epsilon_m: params.plane_epsilon_m,
            normal_angle_deg: params.plane_normal_angle_deg,
            min_points: params
                .plane_min_points
                .max((params.plane_min_area_m2 * density).round() as usize),
            merge_angle_deg: params.merge_angle_deg,
            flat_slope_deg: params.flat_slope_deg,
            snap_angle_deg: params.snap_angle_deg,
            regularization: params.plane_regularization,
        }
    }
}

impl Default for planes::PlaneConfig {
    fn default() -> Self {
        Self::from_params(&Params::default(), DEFAULT_DENSITY)
    }
}

impl lines::LineConfig {
    /// Stage 3 settings of `params` for roof evidence of `density` points per m2 (the
    /// point spacing is `1 / sqrt(density)`).
    pub fn from_params(params: &Params, density: f64) -> Self {
        lines::LineConfig {
            min_links: 3,
            min_length_m: params.line_min_length_m,
            snap_angle_deg: params.snap_angle_deg,
            spacing_m: (1.0 / density).sqrt(),
            step_min_m: params.step_min_m,
            max_lines: params.max_lines,
            anchor_m: params.anchor_m,
            yard_clearance_m: params.open_min_width_m,
        }
    }
}

impl Default for lines::LineConfig {
    fn default() -> Self {
        Self::from_params(&Params::default(), DEFAULT_DENSITY)
    }
}

/// Settings of the arrangement (stage 4).
#[derive(Debug, Clone, Copy)]
pub struct ArrangementConfig {
    /// No split leaves a cell smaller than this, m2; thin strips a line crosses are
    /// cut ([`arrangement::CutRules`]).
    pub rules: arrangement::CutRules,
}

impl ArrangementConfig {
    /// Stage 4 settings of `params`.
    pub fn from_params(params: &Params) -> Self {
        ArrangementConfig {
            rules: arrangement::CutRules {
                min_cell_area_m2: params.min_cell_area_m2,
                cross_strips: true,
            },
        }
    }
}

impl Default for ArrangementConfig {
    fn default() -> Self {
        Self::from_params(&Params::default())
    }
}

impl SelectConfig {
    /// Stage 5 settings of `params` for roof evidence of `density` points per m2 (the
    /// boundary cost is `smoothness` times it), roof planes only (`open: None`).
    pub fn from_params(params: &Params, density: f64) -> Self {
        SelectConfig {
            residual_cap_m: params.residual_cap_m,
            lambda: params.smoothness * density,
            max_vars: params.ilp_max_vars,
            time_limit_s: params.ilp_time_limit_s,
            mip_rel_gap: params.mip_rel_gap,
            open: None,
        }
    }
}

impl Default for SelectConfig {
    fn default() -> Self {
        Self::from_params(&Params::default(), DEFAULT_DENSITY)
    }
}

impl OpenConfig {
    /// The no-roof label of `params` for a return density (roof and ground evidence
    /// inside the footprint) of `density` points per m2.
    pub fn from_params(params: &Params, density: f64) -> Self {
        OpenConfig {
            cost_per_m2: params.roof_preference * params.residual_cap_m * density,
            min_area_m2: params.open_min_area_m2,
            min_width_m: params.open_min_width_m,
            min_points: params.open_min_points,
            min_points_per_m2: params.open_min_ground_share * density,
        }
    }
}

impl Default for OpenConfig {
    fn default() -> Self {
        Self::from_params(&Params::default(), DEFAULT_DENSITY)
    }
}

impl fallback::FallbackConfig {
    /// Stage 7 settings of `params`.
    pub fn from_params(params: &Params) -> Self {
        fallback::FallbackConfig {
            flat_roof_quantile: params.flat_roof_quantile,
            lod13_step_m: params.lod13_step_m,
        }
    }
}

impl Default for fallback::FallbackConfig {
    fn default() -> Self {
        Self::from_params(&Params::default())
    }
}

/// Settings of the attributes (stage 8).
#[derive(Debug, Clone, Copy)]
pub struct AttributesConfig {
    /// Roof planes flatter than this count as flat in the roof type, degrees.
    pub flat_slope_deg: f64,
}

impl AttributesConfig {
    /// Stage 8 settings of `params`.
    pub fn from_params(params: &Params) -> Self {
        AttributesConfig {
            flat_slope_deg: params.flat_slope_deg,
        }
    }
}

impl Default for AttributesConfig {
    fn default() -> Self {
        Self::from_params(&Params::default())
    }
}

/// Reconstructs one building: the best valid solid of LoD2.2, LoD1.3, LoD1.2.
///
/// # Errors
///
/// [`ReconError::NoPoints`] when no roof point lies inside the footprint,
/// [`ReconError::InvalidFootprint`] when the footprint has no area or non-finite
/// coordinates.
pub fn reconstruct(input: &BuildingInput, params: &Params) -> Result<Reconstruction, ReconError> {
    let t0 = Instant::now();
    let mut timings = Timings::default();
    let site = Site::new(input)?;

    // 1. Points: roof and ground evidence inside the footprint, thinned, local.
    let points_cfg = points::PointsConfig::from_params(params);
    let evidence = timed(&mut timings.points, || site.gather(input, &points_cfg))?;
    let open = open_config(params, &evidence);
    let ground_evidence = open.map_or(&[][..], |_| &evidence.ground[..]);
    let density = evidence.roof_density;
    let fp_graph = site.graph()?;

    // The LoD1.2 fallback first: every building has one.
    let fallback_cfg = fallback::FallbackConfig::from_params(params);
    let (lod12, flat) = timed(&mut timings.solid, || {
        fallback::lod12(&fp_graph, &evidence.inside, &site.ground, &fallback_cfg)
    });
    let mut solids = Solids::flat(lod12);
    let mut report = Report::new(flat.raised.iter().cloned().collect());
    'lod22: {
        // 2. Planes.
        let directions = directions::dominant_directions(&site.footprint);
        let plane_cfg = planes::PlaneConfig::from_params(params, density);
        let detected = timed(&mut timings.planes, || {
            planes::detect_roof(&evidence.roof, &plane_cfg, &directions)
        });
        let Ok(mut pl) = detected.inspect_err(|e| report.reasons.push(e.to_string())) else {
            break 'lod22;
        };
        // 2b. A plane grown over a small step is the two roofs it spans.
        let split_cfg = plane_split::PlaneSplitConfig::from_params(params, plane_cfg.min_points);
        timed(&mut timings.planes, || {
            plane_split::split_stepped_planes(&evidence.roof, &mut pl, &split_cfg)
        });
        report.planes_detected = pl.planes.len();
        report.inlier_fraction = pl.inlier_fraction();

        // 3. Lines.
        let line_cfg = lines::LineConfig::from_params(params, density);
        let (fp, anchors, roof) = (&site.footprint, &fp_graph.verts, &evidence.roof);
        let plain_lines = timed(&mut timings.lines, || {
            lines::detect_with_yard(
                roof,
                &pl,
                ground_evidence,
                fp,
                anchors,
                &directions,
                &line_cfg,
            )
        });
        let found = with_corner_lines(&site, plain_lines.clone(), params.max_lines);

        // 4-6. Arrangement, selection and repair: the LoD2.2 solid.
        let roofs = Roofs::new(
            &site,
            &evidence.roof,
            &pl,
            &found,
            &directions,
            params,
            density,
        );
        let open = open.filter(|_| !found.yard.is_empty());
        let plain = roofs.plain(&plain_lines);
        let Some((labelling, part, outcome)) = lod22_solid(
            &roofs,
            &plain,
            ground_evidence,
            open,
            &mut report,
            &mut timings,
        ) else {
            break 'lod22;
        };
        match outcome {
            Ok(s) => {
                report.open_area = part.open_area;
                solids.lod22 = Some(s);
            }
            Err(first) => report.reasons.push(first),
        }
        let attributes_cfg = AttributesConfig::from_params(params);
        (report.roof_planes, report.roof_type) =
            roof_shape(&part, &pl.planes, solids.lod22.as_ref(), &attributes_cfg);

        // 7. Solid: the LoD1.3 fallback on the same cells.
        let (cells_pts, ground) = (&labelling.cells_pts, &site.ground);
        let lod13 = timed(&mut timings.solid, || {
            fallback::lod13(&part, cells_pts, roof, &flat, ground, &fallback_cfg)
        });
        match lod13 {
            Ok(s) => solids.lod13 = Some(s),
            Err(why) => report.reasons.push(why),
        }
    }

    // 8. Attributes of the best solid.
    let density_params = DensityParams::new(params, density);
    let mut rec = finish(
        &site,
        &fp_graph,
        &evidence,
        solids,
        report,
        density_params,
        timings,
    );
    rec.attributes.timings.total = t0.elapsed();
    Ok(rec)
}

/// `found` with the footprint's concave corners extended inward in front: where
/// they mark a junction they are exact, and a rotated or short step edge cut before
/// them would leave wedges too small to cut again. Step edges running along an
/// extension are moved onto it first ([`footprint_lines::snap_onto`]).
fn with_corner_lines(
    site: &Site,
    mut found: lines::RoofLines,
    max_lines: usize,
) -> lines::RoofLines {
    let cfg = footprint_lines::FootprintLineConfig::default();
    let extensions = footprint_lines::concave_corner_lines(&site.rings(), &cfg);
    footprint_lines::snap_onto(&mut found.planes, &extensions, cfg.snap_m);
    let corners = footprint_lines::without_repeats(extensions, &found.planes, cfg.duplicate_m);
    let room = max_lines.saturating_sub(found.planes.len());
    found.planes.splice(0..0, corners.into_iter().take(room));
    found
}

/// Stages 4 to 6 with `roofs`; when that gives no valid solid, again with `plain`
/// (the point lines alone, no strip cuts, no refinement: the pipeline before the
/// mixed-wing stages), whose solid is kept when it is valid. `None` when no
/// arrangement could be made (the reason is in `report`).
fn lod22_solid(
    roofs: &Roofs,
    plain: &Roofs,
    ground_evidence: &[[f64; 3]],
    open: Option<OpenConfig>,
    report: &mut Report,
    timings: &mut Timings,
) -> Option<(Labelling, RoofedPart, Result<Solid, String>)> {
    let attempt = |roofs: &Roofs, report: &mut Report, timings: &mut Timings| {
        let selected = select_roofs(roofs, ground_evidence, open, timings);
        report.open_roofed_reason = selected.open_roofed_reason;
        match selected.labelling {
            Ok(l) => Some(repair_roofs(roofs, l, selected.part, report, timings)),
            Err(e) => {
                report.reasons.push(e.to_string());
                None
            }
        }
    };
    let before = report.clone();
    let first = attempt(roofs, report, timings);
    if matches!(&first, Some((_, _, Ok(_)))) {
        return first;
    }
    // The retry reports from where the first attempt started; when it fails too, the
    // first attempt's report stands.
    let mut retry = before;
    let second = attempt(plain, &mut retry, timings);
    if matches!(&second, Some((_, _, Ok(_)))) {
        *report = retry;
        return second;
    }
    first
}

/// The building in local coordinates: world = local + `origin`, the footprint's first
/// vertex rounded to the metre.
struct Site<'a> {
    origin: [f64; 2],
    /// The footprint, local.
    footprint: MultiPolygon<f64>,
    /// Footprint area, m2.
    area: f64,
    ground: LocalGround<'a>,
}

impl<'a> Site<'a> {
    /// The local frame of `input`, or why its footprint is unusable: no polygon, no
    /// area or a non-finite one.
    fn new(input: &BuildingInput<'a>) -> Result<Self, ReconError> {
        let fp_world = input.footprint;
        let area = fp_world.unsigned_area();
        let first = fp_world
            .0
            .first()
            .and_then(|p| p.exterior().0.first())
            .copied();
        let Some(first) = first else {
            return Err(ReconError::InvalidFootprint {
                reason: "footprint has no polygon".to_string(),
            });
        };
        if area.is_nan() || area <= 0.01 || !area.is_finite() {
            return Err(ReconError::InvalidFootprint {
                reason: format!("footprint area is {area:.3} m2"),
            });
        }
        let origin = [first.x.round(), first.y.round()];
        let footprint = fp_world.map_coords(|c| Coord {
            x: c.x - origin[0],
            y: c.y - origin[1],
        });
        Ok(Site {
            origin,
            footprint,
            area,
            ground: LocalGround {
                inner: input.ground,
                origin,
            },
        })
    }

    /// Stage 1 on `input`'s points, or [`ReconError::NoPoints`].
    fn gather(
        &self,
        input: &BuildingInput,
        cfg: &points::PointsConfig,
    ) -> Result<Evidence, ReconError> {
        let above_ground = |p: &LidarPoint| p.z - input.ground.height(p.x, p.y);
        let (fp, origin, area) = (&self.footprint, self.origin, self.area);
        points::gather(input.points, fp, origin, area, above_ground, cfg).ok_or(
            ReconError::NoPoints {
                given: input.points.len(),
                area_m2: area,
            },
        )
    }

    /// The footprint's rings as coordinate lists, polygon by polygon, exterior first.
    fn rings(&self) -> Vec<Vec<Vec<[f64; 2]>>> {
        self.footprint
            .0
            .iter()
            .map(|poly| {
                std::iter::once(poly.exterior())
                    .chain(poly.interiors())
                    .map(|r| r.0.iter().map(|c| [c.x, c.y]).collect())
                    .collect()
            })
            .collect()
    }

    /// The footprint as a planar graph, or why it is unusable (overlapping rings).
    fn graph(&self) -> Result<PlanarGraph, ReconError> {
        arrangement::reconcile(&self.footprint.0).map_err(|e| ReconError::InvalidFootprint {
            reason: e.to_string(),
        })
    }
}

/// The no-roof label's settings, when the ground evidence could make the smallest
/// believable open region. With fewer ground returns: no no-roof label, no yard
/// edges, the selection of roof planes only.
fn open_config(params: &Params, evidence: &Evidence) -> Option<OpenConfig> {
    let open = OpenConfig::from_params(params, evidence.return_density);
    let needed = (open.min_points as f64).max(open.min_points_per_m2 * open.min_area_m2);
    (evidence.ground.len() as f64 >= needed).then_some(open)
}

/// What the stages tell the attributes besides the solids; zero where a stage did not
/// run.
#[derive(Clone)]
struct Report {
    /// Why a LoD was not made or not valid, in stage order.
    reasons: Vec<String>,
    planes_detected: usize,
    inlier_fraction: f64,
    roof_lines: usize,
    cells: usize,
    solver: &'static str,
    roof_planes: usize,
    roof_type: RoofType,
    /// Footprint area the LoD2.2 solid leaves open, m2.
    open_area: f64,
    open_roofed_reason: Option<String>,
}

impl Report {
    fn new(reasons: Vec<String>) -> Self {
        Report {
            reasons,
            planes_detected: 0,
            inlier_fraction: 0.0,
            roof_lines: 0,
            cells: 0,
            solver: "none",
            roof_planes: 0,
            roof_type: RoofType::Flat,
            open_area: 0.0,
            open_roofed_reason: None,
        }
    }
}

/// The solids made, in local coordinates.
struct Solids {
    lod12: Solid,
    lod13: Option<Solid>,
    lod22: Option<Solid>,
}

impl Solids {
    /// LoD1.2 only, so far.
    fn flat(lod12: Solid) -> Self {
        Solids {
            lod12,
            lod13: None,
            lod22: None,
        }
    }
}

/// What stages 4 to 6 share: the evidence, planes and lines to cut and label with.
struct Roofs<'a> {
    site: &'a Site<'a>,
    /// Roof evidence, local.
    pts: &'a [[f64; 3]],
    planes: &'a planes::Planes,
    lines: &'a lines::RoofLines,
    /// At most this many lines cut the footprint.
    max_lines: usize,
    arrangement: ArrangementConfig,
    select: SelectConfig,
    /// The footprint's dominant directions (radians), for the refinement's lines.
    directions: &'a [f64],
    /// Cells straddling two wings split; `None` leaves the labelling as it is.
    refine: Option<refine::RefineConfig>,
}

/// One labelled arrangement.
struct Labelling {
    graph: PlanarGraph,
    /// Lines that cut the footprint.
    lines: usize,
    /// Roof points per cell.
    cells_pts: Vec<Vec<usize>>,
    /// Plane per cell, `None` for no roof.
    selection: Vec<Option<usize>>,
    how: select::Solver,
}

impl<'a> Roofs<'a> {
    /// Stages 4 to 6 on the roof evidence `pts` with its planes and lines, for
    /// `density` roof points per m2; `directions` are the footprint's dominant ones.
    fn new(
        site: &'a Site<'a>,
        pts: &'a [[f64; 3]],
        planes: &'a planes::Planes,
        lines: &'a lines::RoofLines,
        directions: &'a [f64],
        params: &Params,
        density: f64,
    ) -> Self {
        Roofs {
            site,
            pts,
            planes,
            lines,
            max_lines: params.max_lines,
            arrangement: ArrangementConfig::from_params(params),
            select: SelectConfig::from_params(params, density),
            directions,
            refine: Some(refine::RefineConfig::from_params(params)),
        }
    }

    /// The same stages with `lines` alone, without strip cuts and refinement.
    fn plain(&self, lines: &'a lines::RoofLines) -> Roofs<'a> {
        let mut arrangement = self.arrangement;
        arrangement.rules.cross_strips = false;
        Roofs {
            lines,
            arrangement,
            refine: None,
            ..*self
        }
    }

    /// Stages 4 and 5 once: the footprint cut by the plane lines, and by the yard
    /// edges too when `yard` holds ground evidence, and the cells labelled (some
    /// perhaps without roof when `open` is set).
    fn arrange_and_select(
        &self,
        yard: &[[f64; 3]],
        open: Option<OpenConfig>,
        timings: &mut Timings,
    ) -> Result<Labelling, ArrangementError> {
        let cutting = self.lines.cutting(!yard.is_empty(), self.max_lines);
        let segs: Vec<lines::Line2> = cutting.iter().map(|l| l.line).collect();
        let graph = timed(&mut timings.arrangement, || {
            arrange(&self.site.footprint, &segs, &self.arrangement)
        });
        let cfg = SelectConfig {
            open,
            ..self.select
        };
        let (planes, ground) = (&self.planes.planes, &self.site.ground);
        let first = timed(&mut timings.select, || {
            graph.map(|g| label_cells(g, planes, self.pts, yard, ground, &cfg, cutting.len()))
        })?;
        // Cells straddling two wings get the line between their two groups of points;
        // the labelling with those lines is kept when it costs less.
        let Some(refine_cfg) = &self.refine else {
            return Ok(first);
        };
        let extra = refine::split_lines(
            self.planes,
            self.pts,
            &first.cells_pts,
            &first.selection,
            self.directions,
            refine_cfg,
        );
        if extra.is_empty() {
            return Ok(first);
        }
        let mut more = cutting;
        more.extend(extra);
        let segs: Vec<lines::Line2> = more.iter().map(|l| l.line).collect();
        let Ok(graph) = timed(&mut timings.arrangement, || {
            arrange(&self.site.footprint, &segs, &self.arrangement)
        }) else {
            return Ok(first);
        };
        let second = timed(&mut timings.select, || {
            label_cells(graph, planes, self.pts, yard, ground, &cfg, more.len())
        });
        let cost = |l: &Labelling| {
            refine::labelling_cost(
                &l.graph,
                planes,
                self.pts,
                &l.cells_pts,
                &l.selection,
                cfg.residual_cap_m,
                cfg.lambda,
            )
        };
        Ok(if cost(&second) < cost(&first) {
            second
        } else {
            first
        })
    }
}

/// Stage 4: `footprint` cut by `lines`, most important first, into cells sharing
/// edges. A partition that does not reconcile is rebuilt line by line, skipping the
/// lines whose cut breaks it (halving the line set instead lost whole roofs to one bad
/// line at a footprint sliver). Cells pinched to a neck are then split at it
/// ([`arrangement::split_necks`]).
fn arrange(
    footprint: &MultiPolygon<f64>,
    lines: &[lines::Line2],
    cfg: &ArrangementConfig,
) -> Result<PlanarGraph, ArrangementError> {
    let cells = arrangement::partition(footprint, lines, &cfg.rules);
    let mut graph = match arrangement::reconcile(&cells) {
        Ok(g) => g,
        Err(e) => {
            tracing::debug!(error = %e, "arrangement rebuilt line by line");
            arrangement::partition_line_by_line(footprint, lines, &cfg.rules).map_err(|_| e)?
        }
    };
    arrangement::split_necks(&mut graph);
    Ok(graph)
}

/// Stage 5: labels the cells of `graph`: roof points and the ground evidence `yard`
/// counted per cell, planes under the ground at a cell corner priced out.
fn label_cells(
    graph: PlanarGraph,
    planes: &[RoofPlane],
    pts: &[[f64; 3]],
    yard: &[[f64; 3]],
    ground: &LocalGround,
    cfg: &SelectConfig,
    lines: usize,
) -> Labelling {
    let cells_pts = select::points_per_cell(&graph, pts);
    let ground_per_cell: Vec<usize> = if yard.is_empty() {
        vec![0; graph.cells.len()]
    } else {
        select::points_per_cell(&graph, yard)
            .iter()
            .map(Vec::len)
            .collect()
    };
    // A plane under the ground at a cell corner cannot be that cell's roof (the
    // extrusion would refuse it); the selection avoids it.
    let ground_at: Vec<f64> = graph.verts.iter().map(|v| ground.height(*v)).collect();
    let below_ground = |c: usize, p: &RoofPlane| {
        graph.cells[c].rings.iter().flatten().any(|&v| {
            let q = graph.verts[v];
            p.z(q[0], q[1]) - ground_at[v] < solid::MIN_ROOF_ABOVE_GROUND
        })
    };
    let (selection, how) = select::select(
        &graph,
        planes,
        pts,
        &cells_pts,
        &ground_per_cell,
        &below_ground,
        cfg,
    );
    Labelling {
        graph,
        lines,
        cells_pts,
        selection,
        how,
    }
}

/// The outcome of stages 4 and 5.
struct Selected {
    labelling: Result<Labelling, ArrangementError>,
    /// The roofed cells, when the labelling leaves some open.
    part: Option<RoofedPart>,
    /// Why open cells were roofed after all, if they were.
    open_roofed_reason: Option<String>,
}

/// Stages 4 and 5. With ground evidence (`open` set) the yard edges cut the footprint
/// too and the cells may go without roof. When none does, or the open cells cannot be
/// left out, the building is done as without ground evidence: the same lines, cells
/// and roofs, so ground returns change nothing but open yards.
fn select_roofs(
    roofs: &Roofs,
    ground_evidence: &[[f64; 3]],
    open: Option<OpenConfig>,
    timings: &mut Timings,
) -> Selected {
    let yard: &[[f64; 3]] = if open.is_some() { ground_evidence } else { &[] };
    let mut labelling = roofs.arrange_and_select(yard, open, timings);
    let mut part = None;
    let mut open_roofed_reason = None;
    if let Ok(l) = &labelling {
        if l.selection.iter().any(Option::is_none) {
            match repair::roofed_part(&l.graph, &l.selection) {
                Ok(p) => part = Some(p),
                Err(why) => open_roofed_reason = Some(why),
            }
        }
    }
    if part.is_none() && open.is_some() {
        labelling = roofs.arrange_and_select(&[], None, timings);
    }
    Selected {
        labelling,
        part,
        open_roofed_reason,
    }
}

/// Stage 6: the LoD2.2 solid of `labelling` (of its roofed `part` when cells stay
/// open), relabelled at faults. When the solid without the open cells fails, they are
/// roofed after all: the roofs-only labelling is made and extruded instead. Records
/// the lines, cells and solver of the labelling used, and why cells were roofed.
fn repair_roofs(
    roofs: &Roofs,
    mut labelling: Labelling,
    part: Option<RoofedPart>,
    report: &mut Report,
    timings: &mut Timings,
) -> (Labelling, RoofedPart, Result<Solid, String>) {
    let (planes, ground, origin) = (&roofs.planes.planes, &roofs.site.ground, roofs.site.origin);
    let mut part =
        part.unwrap_or_else(|| RoofedPart::whole(&labelling.graph, &labelling.selection));
    let mut outcome = timed(&mut timings.repair, || {
        repair::extrude_with_repairs(&mut part, planes, ground, origin)
    });
    if let (Err(why), true) = (&outcome, part.open_area > 0.0) {
        report.open_roofed_reason = Some(format!(
            "no roof: the solid without the {:.1} m2 open failed ({why}); roofed",
            part.open_area
        ));
        match roofs.arrange_and_select(&[], None, timings) {
            Ok(l) => {
                labelling = l;
                part = RoofedPart::whole(&labelling.graph, &labelling.selection);
                outcome = timed(&mut timings.repair, || {
                    repair::extrude_with_repairs(&mut part, planes, ground, origin)
                });
            }
            Err(e) => outcome = Err(e.to_string()),
        }
    }
    report.roof_lines = labelling.lines;
    report.cells = labelling.graph.cells.len();
    report.solver = match labelling.how {
        select::Solver::Trivial => "trivial",
        select::Solver::Highs => "highs",
        select::Solver::Greedy => "greedy",
    };
    report.reasons.extend(report.open_roofed_reason.clone());
    (labelling, part, outcome)
}

/// The number of planes the roof of `part` uses and, for a LoD2.2 roof, its type from
/// those planes, superstructures (dormers, chimneys: planes inside one other plane)
/// left out.
fn roof_shape(
    part: &RoofedPart,
    planes: &[RoofPlane],
    lod22: Option<&Solid>,
    cfg: &AttributesConfig,
) -> (usize, RoofType) {
    let (graph, labels) = (&part.graph, &part.labels);
    let mut used: Vec<usize> = labels.clone();
    used.sort_unstable();
    used.dedup();
    let islands = superstructures(graph, labels);
    let shapes: Vec<attributes::PlaneShape> = used
        .iter()
        .filter(|l| !islands.contains(l))
        .map(|&l| {
            let area: f64 = (0..graph.cells.len())
                .filter(|&c| labels[c] == l)
                .map(|c| graph.cell_area(c))
                .sum();
            let p = &planes[l];
            attributes::PlaneShape {
                area,
                slope_deg: p.slope_deg(),
                azimuth_deg: (-p.g[0]).atan2(-p.g[1]).to_degrees().rem_euclid(360.0),
            }
        })
        .collect();
    let roof_type = lod22.map_or(RoofType::Flat, |s| {
        attributes::roof_type(&shapes, s, cfg.flat_slope_deg)
    });
    (used.len(), roof_type)
}

/// Planes that neither touch the footprint boundary nor border more than one other
/// plane: dormers, chimneys, roof windows.
fn superstructures(graph: &PlanarGraph, labels: &[usize]) -> BTreeSet<usize> {
    let mut he: BTreeSet<(usize, usize)> = BTreeSet::new();
    for cell in &graph.cells {
        for r in &cell.rings {
            for i in 0..r.len() {
                he.insert((r[i], r[(i + 1) % r.len()]));
            }
        }
    }
    let mut outer: BTreeSet<usize> = BTreeSet::new();
    for (c, cell) in graph.cells.iter().enumerate() {
        for r in &cell.rings {
            if (0..r.len()).any(|i| !he.contains(&(r[(i + 1) % r.len()], r[i]))) {
                outer.insert(labels[c]);
            }
        }
    }
    let mut nbrs: BTreeMap<usize, BTreeSet<usize>> = BTreeMap::new();
    for (a, b, _) in select::cell_adjacency(graph) {
        if labels[a] != labels[b] {
            nbrs.entry(labels[a]).or_default().insert(labels[b]);
            nbrs.entry(labels[b]).or_default().insert(labels[a]);
        }
    }
    nbrs.into_iter()
        .filter(|(l, n)| n.len() == 1 && !outer.contains(l))
        .map(|(l, _)| l)
        .collect()
}

/// Stage 8: the best valid solid (LoD2.2, else LoD1.3, else LoD1.2, which may be
/// invalid) with its attributes, the solids moved to world coordinates.
fn finish(
    site: &Site,
    fp_graph: &PlanarGraph,
    evidence: &Evidence,
    solids: Solids,
    report: Report,
    density_params: DensityParams,
    mut timings: Timings,
) -> Reconstruction {
    let t = Instant::now();
    let (best, best_solid, errs) = if let Some(s) = &solids.lod22 {
        (Lod::Lod22, s, Vec::new())
    } else if let Some(s) = &solids.lod13 {
        (Lod::Lod13, s, Vec::new())
    } else {
        (Lod::Lod12, &solids.lod12, validate(&solids.lod12))
    };
    let lod_reason = (best != Lod::Lod22).then(|| report.reasons.join("; "));
    let inside_p: Vec<Point3<f64>> = evidence
        .inside
        .iter()
        .map(|p| Point3::new(p[0], p[1], p[2]))
        .collect();
    let rmse = attributes::rms(&attributes::distances(best_solid, &inside_p));
    let volume = crate::geom::validate::signed_volume(best_solid);
    let faces: Vec<FaceAttributes> = best_solid
        .faces
        .iter()
        .map(attributes::face_attributes)
        .collect();
    let roof_area = faces
        .iter()
        .filter(|f| f.kind == SurfaceKind::Roof)
        .map(|f| f.area)
        .sum();
    let gz: Vec<f64> = fp_graph
        .verts
        .iter()
        .map(|v| site.ground.height(*v))
        .collect();
    let zs: Vec<f64> = evidence.inside.iter().map(|p| p[2]).collect();
    let h = |q: f64| points::quantile(&zs, q).unwrap_or(0.0);
    let mut error_codes: Vec<u16> = errs.iter().map(|e| e.code).collect();
    error_codes.sort_unstable();
    error_codes.dedup();
    timings.attributes = t.elapsed();
    let attributes = Attributes {
        roof_type: report.roof_type,
        roof_planes: report.roof_planes,
        ground_height_min: gz.iter().cloned().fold(f64::MAX, f64::min),
        ground_height_mean: gz.iter().sum::<f64>() / gz.len().max(1) as f64,
        h_min: h(0.0),
        h_50p: h(0.5),
        h_70p: h(0.7),
        h_max: h(1.0),
        volume,
        roof_area,
        rmse,
        point_count: evidence.count_inside,
        density: evidence.density,
        valid: error_codes.is_empty(),
        error_codes,
        solver: report.solver,
        planes_detected: report.planes_detected,
        roof_lines: report.roof_lines,
        cells: report.cells,
        inlier_fraction: report.inlier_fraction,
        open_area: if best == Lod::Lod22 {
            report.open_area
        } else {
            0.0
        },
        open_roofed_reason: report.open_roofed_reason,
        density_params,
        timings,
        faces,
    };
    tracing::debug!(
        lod = best.as_str(),
        rmse,
        reason = lod_reason.as_deref().unwrap_or(""),
        "reconstructed"
    );
    let origin = site.origin;
    Reconstruction {
        best,
        lod12: to_world(solids.lod12, origin),
        lod13: solids.lod13.map(|s| to_world(s, origin)),
        lod22: solids.lod22.map(|s| to_world(s, origin)),
        lod_reason,
        attributes,
    }
}

/// Runs `stage`, adding its time to `spent`.
fn timed<T>(spent: &mut Duration, stage: impl FnOnce() -> T) -> T {
    let t = Instant::now();
    let out = stage();
    *spent += t.elapsed();
    out
}

fn to_world(solid: Solid, origin: [f64; 2]) -> Solid {
    let shift = |r: Vec<Point3<f64>>| {
        r.into_iter()
            .map(|p| Point3::new(p.x + origin[0], p.y + origin[1], p.z))
            .collect()
    };
    Solid {
        faces: solid
            .faces
            .into_iter()
            .map(|f| Face {
                kind: f.kind,
                exterior: shift(f.exterior),
                interiors: f.interiors.into_iter().map(shift).collect(),
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests;
