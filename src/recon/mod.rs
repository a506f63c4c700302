//! Pure LoD2.2 reconstruction: footprint + points + ground in, solid out. No I/O, no
//! async, no database types.
//!
//! [`reconstruct`] runs the stages of DESIGN section 5 in the 2.5D form of City3D's
//! binary program, as roofer does:
//!
//! 1. [`points`]: roof evidence by class (or height and returns), thinning;
//! 2. [`planes`]: region growing on PCA normals, merging, regularization;
//! 3. [`lines`]: ridges/hips/valleys (plane intersections) and step edges;
//! 4. [`arrangement`]: the footprint cut by the lines into cells sharing edges;
//! 5. [`select`]: one plane or "no roof" per cell, data fit + boundary length + roof
//!    preference, HiGHS (or greedy);
//! 6. [`solid`]: roofs lifted, walls where heights differ, base on the terrain; cells
//!    without roof are left out (their rim becomes outer wall);
//! 7. validation ([`crate::geom::validate`]) and the fallback chain
//!    LoD2.2 -> LoD1.3 (one flat height per height cluster) -> LoD1.2 (one height).
//!
//! Everything runs in local coordinates (the footprint's first vertex, rounded to the
//! metre, is the origin) and is deterministic: ordered maps only, no threads, HiGHS
//! single-threaded with a fixed seed. The only permanent failures are a footprint
//! without usable points and an unusable footprint ([`ReconError`]).

pub mod arrangement;
pub mod attributes;
pub mod grid;
pub mod lines;
pub mod planes;
pub mod points;
pub mod select;
pub mod solid;

use std::collections::BTreeSet;
use std::time::{Duration, Instant};

use geo::{Area, Contains, Coord, MapCoords, MultiPolygon};
use nalgebra::Point3;
use sha2::{Digest, Sha256};

pub use attributes::{FaceAttributes, RoofType};

use crate::geom::{validate::validate, Face, Ground, LidarPoint, Solid, SurfaceKind};
use planes::RoofPlane;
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
            plane_min_area_m2: 1.5,
            plane_min_points: 10,
            merge_angle_deg: 8.0,
            flat_slope_deg: 4.0,
            snap_angle_deg: 10.0,
            step_min_m: 0.4,
            line_min_length_m: 0.8,
            anchor_m: 0.3,
            max_lines: 60,
            min_cell_area_m2: 0.3,
            residual_cap_m: 0.6,
            smoothness: 0.06,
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

/// Time spent per stage.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Elapsed {
    pub points: Duration,
    pub planes: Duration,
    pub lines: Duration,
    pub arrangement: Duration,
    pub selection: Duration,
    pub solids: Duration,
    pub attributes: Duration,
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
    pub elapsed: Elapsed,
    /// One per face of the best solid, in face order.
    pub faces: Vec<FaceAttributes>,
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

/// Dominant directions of the footprint edges (radians, in [0, pi/2)), strongest first.
pub fn dominant_directions(fp: &MultiPolygon<f64>) -> Vec<f64> {
    let mut bins = [0.0f64; 90];
    let mut edges: Vec<(f64, f64)> = Vec::new();
    for poly in &fp.0 {
        for ls in std::iter::once(poly.exterior()).chain(poly.interiors().iter()) {
            for l in ls.lines() {
                let (dx, dy) = (l.end.x - l.start.x, l.end.y - l.start.y);
                let len = dx.hypot(dy);
                if len < 1e-6 {
                    continue;
                }
                let a = dy.atan2(dx).rem_euclid(std::f64::consts::FRAC_PI_2);
                edges.push((a, len));
                bins[((a.to_degrees()) as usize).min(89)] += len;
            }
        }
    }
    let mut out = Vec::new();
    let mut taken = [false; 90];
    let total: f64 = bins.iter().sum();
    for _ in 0..2 {
        let score = |i: usize| (0..7).map(|k| bins[(i + 90 + k - 3) % 90]).sum::<f64>();
        let best = (0..90)
            .filter(|&i| !taken[i])
            .max_by(|&a, &b| score(a).total_cmp(&score(b)).then(b.cmp(&a)));
        let Some(b) = best else { break };
        if score(b) < 0.2 * total && !out.is_empty() {
            break;
        }
        // Refine: length-weighted mean of the edges within 5 degrees (mod 90).
        let centre = (b as f64 + 0.5).to_radians();
        let (mut s, mut w) = (0.0, 0.0);
        for &(a, len) in &edges {
            let mut d = a - centre;
            let q = std::f64::consts::FRAC_PI_2;
            if d > q / 2.0 {
                d -= q;
            } else if d < -q / 2.0 {
                d += q;
            }
            if d.abs() < 5f64.to_radians() {
                s += d * len;
                w += len;
            }
        }
        let dir = if w > 0.0 { centre + s / w } else { centre };
        out.push(dir.rem_euclid(std::f64::consts::FRAC_PI_2));
        for k in 0..21 {
            taken[(b + 90 + k - 10) % 90] = true;
        }
    }
    out
}

/// Planes that neither touch the footprint boundary nor border more than one other
/// plane: dormers, chimneys, roof windows.
fn superstructures(
    graph: &arrangement::PlanarGraph,
    labels: &[usize],
) -> std::collections::BTreeSet<usize> {
    use std::collections::{BTreeMap, BTreeSet};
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

/// Relabelling attempts after a failed LoD2.2 extrusion or validation.
const MAX_REPAIRS: usize = 6;

/// Gives the smallest cell touching one of `spots` (local xy) and not in `repaired`
/// the plane of the neighbour it shares the longest boundary with, and adds it to
/// `repaired`; false when no cell can change.
fn repair_labels(
    graph: &arrangement::PlanarGraph,
    labels: &mut [usize],
    spots: &[[f64; 2]],
    repaired: &mut BTreeSet<usize>,
) -> bool {
    let adj = select::cell_adjacency(graph);
    let touches = |c: usize| {
        graph.ring_coords(c).iter().any(|r| {
            (0..r.len()).any(|i| {
                let (a, b) = (r[i], r[(i + 1) % r.len()]);
                spots.iter().any(|p| seg_point_dist(*p, a, b) < 1e-3)
            })
        })
    };
    let mut best: Option<(f64, usize, usize)> = None;
    for c in 0..graph.cells.len() {
        // A cell relabelled once is not relabelled again: the smallest cell at a
        // fault would otherwise flip between its two neighbours' planes.
        if repaired.contains(&c) || !touches(c) {
            continue;
        }
        let mut shared: std::collections::BTreeMap<usize, f64> = std::collections::BTreeMap::new();
        for &(a, b, len) in &adj {
            let other = if a == c {
                b
            } else if b == c {
                a
            } else {
                continue;
            };
            if labels[other] != labels[c] {
                *shared.entry(labels[other]).or_default() += len;
            }
        }
        let Some((&l, _)) = shared
            .iter()
            .max_by(|x, y| x.1.total_cmp(y.1).then(y.0.cmp(x.0)))
        else {
            continue;
        };
        let area = graph.cell_area(c);
        if best.is_none_or(|(ba, _, _)| area < ba) {
            best = Some((area, c, l));
        }
    }
    match best {
        Some((_, c, l)) => {
            labels[c] = l;
            repaired.insert(c);
            true
        }
        None => false,
    }
}

/// The cells a solid is built from and their planes: the whole arrangement, or the
/// cells with a roof when the selection left some open.
struct RoofedPart {
    /// The kept cells only (vertices as in the arrangement).
    graph: arrangement::PlanarGraph,
    /// Plane per kept cell.
    labels: Vec<usize>,
    /// The kept cells' indices in the arrangement.
    cells: Vec<usize>,
    /// Area of the cells left out, m2.
    open_area: f64,
}

impl RoofedPart {
    /// Every cell with its plane; for a selection of roofs only (an open cell, which
    /// that selection does not give, would take plane 0).
    fn whole(graph: &arrangement::PlanarGraph, selection: &[Option<usize>]) -> Self {
        RoofedPart {
            graph: graph.clone(),
            labels: selection.iter().map(|l| l.unwrap_or(0)).collect(),
            cells: (0..graph.cells.len()).collect(),
            open_area: 0.0,
        }
    }
}

/// The roofed cells of a selection, or why the open cells cannot be left out: none
/// is roofed, or the roofed cells are not one edge-connected region (a solid is one
/// shell).
fn roofed_part(
    graph: &arrangement::PlanarGraph,
    selection: &[Option<usize>],
) -> Result<RoofedPart, String> {
    let cells: Vec<usize> = (0..graph.cells.len())
        .filter(|&c| selection[c].is_some())
        .collect();
    if cells.len() == graph.cells.len() {
        return Ok(RoofedPart::whole(graph, selection));
    }
    let open_area: f64 = (0..graph.cells.len())
        .filter(|&c| selection[c].is_none())
        .map(|c| graph.cell_area(c))
        .sum();
    if cells.is_empty() {
        return Err(format!(
            "no roof: every cell ({open_area:.1} m2) has ground returns; roofed"
        ));
    }
    let sub = arrangement::PlanarGraph {
        verts: graph.verts.clone(),
        cells: cells.iter().map(|&c| graph.cells[c].clone()).collect(),
    };
    let mut reached = vec![false; cells.len()];
    reached[0] = true;
    let adj = select::cell_adjacency(&sub);
    let mut grew = true;
    while grew {
        grew = false;
        for &(a, b, _) in &adj {
            if reached[a] != reached[b] {
                reached[a] = true;
                reached[b] = true;
                grew = true;
            }
        }
    }
    if reached.iter().any(|r| !r) {
        return Err(format!(
            "no roof: without the {open_area:.1} m2 open the roofs are not one connected part; roofed"
        ));
    }
    let labels = cells.iter().filter_map(|&c| selection[c]).collect();
    Ok(RoofedPart {
        graph: sub,
        labels,
        cells,
        open_area,
    })
}

/// Extrudes and validates `part`; on failure relabels the smallest cell at the fault
/// to its neighbour's plane and tries again, up to [`MAX_REPAIRS`] times. The error
/// is the first failure.
fn extrude_with_repairs(
    part: &mut RoofedPart,
    planes: &[RoofPlane],
    ground: &LocalGround,
    origin: [f64; 2],
) -> Result<Solid, String> {
    let mut first_failure: Option<String> = None;
    let mut repaired = BTreeSet::new();
    for attempt in 0..=MAX_REPAIRS {
        let outcome = match solid::extrude(&part.graph, &part.labels, planes, ground) {
            Err(e) => {
                let spots = match &e {
                    solid::SolidError::RoofBelowGround { x, y, .. } => {
                        vec![[x - origin[0], y - origin[1]]]
                    }
                    _ => Vec::new(),
                };
                Err((format!("lod2.2: {e}"), spots))
            }
            Ok(s) => {
                let errs = validate(&s);
                if errs.is_empty() {
                    Ok(s)
                } else {
                    // An edge error names its place (a vertex where four cells meet in
                    // a checkerboard of heights, say); elsewhere the whole face is the
                    // place to repair.
                    let spots: Vec<[f64; 2]> = match errs[0].at {
                        Some(at) => vec![at],
                        None => errs[0]
                            .face
                            .and_then(|f| s.faces.get(f))
                            .map(|f| f.exterior.iter().map(|p| [p.x, p.y]).collect())
                            .unwrap_or_default(),
                    };
                    let msg = errs
                        .iter()
                        .take(3)
                        .map(|e| e.to_string())
                        .collect::<Vec<_>>()
                        .join("; ");
                    Err((format!("lod2.2 invalid: {msg}"), spots))
                }
            }
        };
        match outcome {
            Ok(s) => return Ok(s),
            Err((msg, spots)) => {
                let first = first_failure.get_or_insert(msg).clone();
                if attempt == MAX_REPAIRS
                    || !repair_labels(&part.graph, &mut part.labels, &spots, &mut repaired)
                {
                    return Err(first);
                }
            }
        }
    }
    Err(first_failure.unwrap_or_default())
}

/// One labelled arrangement.
struct Labelling {
    graph: arrangement::PlanarGraph,
    /// Lines that cut the footprint.
    lines: usize,
    /// Roof points per cell.
    cells_pts: Vec<Vec<usize>>,
    /// Plane per cell, `None` for no roof.
    selection: Vec<Option<usize>>,
    how: select::Solver,
}

/// Labels the cells of `graph`: roof points and the ground evidence `yard` counted
/// per cell, planes under the ground at a cell corner priced out.
fn label_cells(
    graph: &arrangement::PlanarGraph,
    planes: &[RoofPlane],
    pts: &[[f64; 3]],
    yard: &[[f64; 3]],
    ground: &LocalGround,
    cfg: &select::SelectConfig,
    lines: usize,
) -> Labelling {
    let cells_pts = select::points_per_cell(graph, pts);
    let ground_per_cell: Vec<usize> = if yard.is_empty() {
        vec![0; graph.cells.len()]
    } else {
        select::points_per_cell(graph, yard)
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
        graph,
        planes,
        pts,
        &cells_pts,
        &ground_per_cell,
        &below_ground,
        cfg,
    );
    Labelling {
        graph: graph.clone(),
        lines,
        cells_pts,
        selection,
        how,
    }
}

/// Distance from `p` to the nearest edge of the footprint's rings.
fn boundary_distance(fp: &MultiPolygon<f64>, p: [f64; 2]) -> f64 {
    fp.0.iter()
        .flat_map(|poly| std::iter::once(poly.exterior()).chain(poly.interiors()))
        .flat_map(|ring| ring.lines())
        .map(|l| seg_point_dist(p, [l.start.x, l.start.y], [l.end.x, l.end.y]))
        .fold(f64::INFINITY, f64::min)
}

fn seg_point_dist(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l2 = (dx * dx + dy * dy).max(1e-18);
    let t = (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(0.0, 1.0);
    (p[0] - a[0] - t * dx).hypot(p[1] - a[1] - t * dy)
}

fn flat_graph_labels(n: usize) -> Vec<usize> {
    vec![0; n]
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

/// Reconstructs one building: the best valid solid of LoD2.2, LoD1.3, LoD1.2.
///
/// # Errors
///
/// [`ReconError::NoPoints`] when no roof point lies inside the footprint,
/// [`ReconError::InvalidFootprint`] when the footprint has no area or non-finite
/// coordinates.
pub fn reconstruct(input: &BuildingInput, params: &Params) -> Result<Reconstruction, ReconError> {
    let t0 = Instant::now();
    let mut elapsed = Elapsed::default();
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
    let fp: MultiPolygon<f64> = fp_world.map_coords(|c| Coord {
        x: c.x - origin[0],
        y: c.y - origin[1],
    });
    let ground = LocalGround {
        inner: input.ground,
        origin,
    };

    // 1. Points.
    let sel_cfg = points::SelectPoints {
        min_height_m: params.min_height_m,
        thin_above_density: params.thin_above_density,
    };
    let above_ground = |p: &LidarPoint| p.z - input.ground.height(p.x, p.y);
    let in_footprint = |i: usize| {
        let p = &input.points[i];
        fp.contains(&Coord {
            x: p.x - origin[0],
            y: p.y - origin[1],
        })
    };
    let local = |&i: &usize| {
        let p = &input.points[i];
        [p.x - origin[0], p.y - origin[1], p.z]
    };
    let ids = points::select(input.points, &sel_cfg, above_ground);
    let n_inside = ids.iter().filter(|&&i| in_footprint(i)).count();
    if n_inside == 0 {
        return Err(ReconError::NoPoints {
            given: input.points.len(),
            area_m2: area,
        });
    }
    let density = n_inside as f64 / area;
    let thin_to = params
        .thin_above_density
        .min(params.max_points as f64 / area);
    let ids = points::thin(input.points, ids, density, thin_to);
    let pts: Vec<[f64; 3]> = ids.iter().map(local).collect();
    let inside: Vec<[f64; 3]> = pts
        .iter()
        .copied()
        .filter(|p| fp.contains(&Coord { x: p[0], y: p[1] }))
        .collect();
    let eff_density = (inside.len() as f64 / area).max(1e-6);
    // Ground evidence inside the footprint (yards, passages), thinned like the roof
    // evidence; it only feeds the no-roof label.
    let ground_ids: Vec<usize> = points::ground_evidence(input.points, &sel_cfg, above_ground)
        .into_iter()
        .filter(|&i| in_footprint(i))
        .collect();
    let ground_density = ground_ids.len() as f64 / area;
    let ground_pts: Vec<[f64; 3]> = points::thin(input.points, ground_ids, ground_density, thin_to)
        .iter()
        .map(local)
        .collect();
    let return_density = (inside.len() + ground_pts.len()) as f64 / area;
    let open_cfg = select::OpenConfig {
        cost_per_m2: params.roof_preference * params.residual_cap_m * return_density,
        min_area_m2: params.open_min_area_m2,
        min_width_m: params.open_min_width_m,
        min_points: params.open_min_points,
        min_points_per_m2: params.open_min_ground_share * return_density,
    };
    // Fewer ground returns than the smallest believable open region needs: no
    // no-roof label, no ground lines, the selection of roof planes only.
    let open_cfg = (ground_pts.len() as f64
        >= (open_cfg.min_points as f64).max(open_cfg.min_points_per_m2 * open_cfg.min_area_m2))
    .then_some(open_cfg);
    let ground_evidence: &[[f64; 3]] = if open_cfg.is_some() { &ground_pts } else { &[] };
    let zs: Vec<f64> = inside.iter().map(|p| p[2]).collect();
    let q = |f: f64| points::quantile(&zs, f).unwrap_or(0.0);
    let (h_min, h_50p, h_70p, h_max) = (q(0.0), q(0.5), q(0.7), q(1.0));
    elapsed.points = t0.elapsed();

    // LoD1.2: one flat roof.
    let t = Instant::now();
    let fp_graph = arrangement::reconcile(&fp.0).map_err(|e| ReconError::InvalidFootprint {
        reason: e.to_string(),
    })?;
    let ground_max = fp_graph
        .verts
        .iter()
        .map(|v| ground.height(*v))
        .fold(f64::MIN, f64::max);
    let mut reasons: Vec<String> = Vec::new();
    let z12 = {
        let z = q(params.flat_roof_quantile);
        if z < ground_max + 0.5 {
            reasons.push(format!("lod1.2: roof height {z:.2} raised to 0.5 m above the highest ground {ground_max:.2}"));
            ground_max + 0.5
        } else {
            z
        }
    };
    let lod12 = solid::extrude(
        &fp_graph,
        &flat_graph_labels(fp_graph.cells.len()),
        &[RoofPlane::flat(z12)],
        &ground,
    )
    .unwrap_or_default();
    elapsed.solids += t.elapsed();

    // 2-5. Planes, lines, arrangement, labels.
    let directions = dominant_directions(&fp);
    let spacing = (1.0 / eff_density).sqrt();
    let min_points = params
        .plane_min_points
        .max((params.plane_min_area_m2 * eff_density).round() as usize);
    let plane_cfg = planes::PlaneConfig {
        k: params.knn,
        epsilon_m: params.plane_epsilon_m,
        normal_angle_deg: params.plane_normal_angle_deg,
        min_points,
        merge_angle_deg: params.merge_angle_deg,
        flat_slope_deg: params.flat_slope_deg,
        snap_angle_deg: params.snap_angle_deg,
    };
    let mut lod22 = None;
    let mut lod13 = None;
    let mut roof_type = RoofType::Flat;
    let mut roof_planes = 0;
    let mut solver = "none";
    let (mut planes_detected, mut n_lines, mut n_cells, mut inlier_fraction) = (0, 0, 0, 0.0);
    let mut open_area = 0.0;
    let mut open_roofed_reason: Option<String> = None;
    let t = Instant::now();
    let detected = if pts.len() >= min_points.max(3) {
        Some(planes::detect(&pts, &plane_cfg, &directions))
    } else {
        None
    };
    elapsed.planes = t.elapsed();
    match detected {
        None => reasons.push(format!(
            "planes: {} roof points, fewer than the {min_points} a plane needs",
            pts.len()
        )),
        Some(pl) if pl.planes.is_empty() => reasons.push("planes: no roof plane found".to_string()),
        Some(pl) => {
            planes_detected = pl.planes.len();
            inlier_fraction = pl.label.iter().filter(|&&l| l != planes::NONE).count() as f64
                / pl.label.len().max(1) as f64;
            let line_cfg = lines::LineConfig {
                min_links: 3,
                min_length_m: params.line_min_length_m,
                snap_angle_deg: params.snap_angle_deg,
                spacing_m: spacing,
                step_min_m: params.step_min_m,
                max_lines: params.max_lines,
                anchor_m: params.anchor_m,
            };
            let anchors: Vec<[f64; 2]> = fp_graph.verts.clone();
            let t = Instant::now();
            let plane_lines = lines::detect(&pts, &pl, &line_cfg, &directions, &anchors);
            // Yard edges; one that runs along the footprint boundary closer than the
            // narrowest believable open region only bounds a strip the guard refuses
            // (ground returns along a misaligned footprint edge), so it cuts nothing.
            let hugs_boundary = |l: &lines::Line2| {
                let mid = [(l.a[0] + l.b[0]) / 2.0, (l.a[1] + l.b[1]) / 2.0];
                [l.a, mid, l.b]
                    .iter()
                    .all(|&p| boundary_distance(&fp, p) < params.open_min_width_m)
            };
            let yard_lines: Vec<lines::RoofLine> =
                lines::ground_lines(&pts, &pl, ground_evidence, &line_cfg, &directions, &anchors)
                    .into_iter()
                    .filter(|l| !hugs_boundary(&l.line))
                    .collect();
            elapsed.lines += t.elapsed();
            let sel_cfg = select::SelectConfig {
                residual_cap_m: params.residual_cap_m,
                lambda: params.smoothness * eff_density,
                max_vars: params.ilp_max_vars,
                time_limit_s: params.ilp_time_limit_s,
                mip_rel_gap: params.mip_rel_gap,
                open: None,
            };
            // The arrangement (with the yard edges when `yard` holds ground evidence)
            // and the labelling, with the time of each stage.
            let arrange_and_select = |yard: &[[f64; 3]], open: Option<select::OpenConfig>| {
                let roof_lines = if yard.is_empty() {
                    plane_lines.clone()
                } else {
                    let mut all = plane_lines.clone();
                    all.extend_from_slice(&yard_lines);
                    lines::ranked(all, params.max_lines)
                };
                let t = Instant::now();
                let segs: Vec<lines::Line2> = roof_lines.iter().map(|l| l.line).collect();
                // A partition that does not reconcile is rebuilt line by line, skipping
                // the lines whose cut breaks it (halving the line set instead lost whole
                // roofs to one bad line at a footprint sliver).
                let cells = arrangement::partition(&fp, &segs, params.min_cell_area_m2);
                let graph = match arrangement::reconcile(&cells) {
                    Ok(g) => Ok(g),
                    Err(e) => {
                        tracing::debug!(error = %e, "arrangement rebuilt line by line");
                        arrangement::partition_line_by_line(&fp, &segs, params.min_cell_area_m2)
                            .map_err(|_| e)
                    }
                };
                let t_arrangement = t.elapsed();
                let t = Instant::now();
                let labelling = graph.map(|graph| {
                    let cfg = select::SelectConfig { open, ..sel_cfg };
                    label_cells(
                        &graph,
                        &pl.planes,
                        &pts,
                        yard,
                        &ground,
                        &cfg,
                        roof_lines.len(),
                    )
                });
                (labelling, [t_arrangement, t.elapsed()])
            };
            let add_times = |elapsed: &mut Elapsed, times: [Duration; 2]| {
                elapsed.arrangement += times[0];
                elapsed.selection += times[1];
            };
            // With ground evidence and yard edges, the yard edges cut the footprint too
            // and the cells may go without roof. When none does, or the open cells
            // cannot be left out, the building is done as without ground evidence:
            // the same lines, cells and roofs, so ground returns change nothing but
            // open yards.
            let open_cfg = open_cfg.filter(|_| !yard_lines.is_empty());
            let yard: &[[f64; 3]] = if open_cfg.is_some() {
                ground_evidence
            } else {
                &[]
            };
            let (mut labelling, times) = arrange_and_select(yard, open_cfg);
            add_times(&mut elapsed, times);
            let mut part: Option<RoofedPart> = None;
            if let Ok(l) = &labelling {
                if l.selection.iter().any(Option::is_none) {
                    match roofed_part(&l.graph, &l.selection) {
                        Ok(p) => part = Some(p),
                        Err(why) => open_roofed_reason = Some(why),
                    }
                }
            }
            if part.is_none() && open_cfg.is_some() {
                let (l, times) = arrange_and_select(&[], None);
                add_times(&mut elapsed, times);
                labelling = l;
            }
            match labelling {
                Err(e) => reasons.push(e.to_string()),
                Ok(mut labelling) => {
                    let mut part = part.unwrap_or_else(|| {
                        RoofedPart::whole(&labelling.graph, &labelling.selection)
                    });
                    let t = Instant::now();
                    let mut outcome = extrude_with_repairs(&mut part, &pl.planes, &ground, origin);
                    if let (Err(why), true) = (&outcome, part.open_area > 0.0) {
                        open_roofed_reason = Some(format!(
                            "no roof: the solid without the {:.1} m2 open failed ({why}); roofed",
                            part.open_area
                        ));
                        let (l, times) = arrange_and_select(&[], None);
                        add_times(&mut elapsed, times);
                        match l {
                            Ok(l) => {
                                labelling = l;
                                part = RoofedPart::whole(&labelling.graph, &labelling.selection);
                                outcome =
                                    extrude_with_repairs(&mut part, &pl.planes, &ground, origin);
                            }
                            Err(e) => outcome = Err(e.to_string()),
                        }
                    }
                    n_lines = labelling.lines;
                    n_cells = labelling.graph.cells.len();
                    solver = match labelling.how {
                        select::Solver::Trivial => "trivial",
                        select::Solver::Highs => "highs",
                        select::Solver::Greedy => "greedy",
                    };
                    if let Some(why) = &open_roofed_reason {
                        reasons.push(why.clone());
                    }
                    match outcome {
                        Ok(s) => {
                            lod22 = Some(s);
                            open_area = part.open_area;
                        }
                        Err(first) => reasons.push(first),
                    }
                    let RoofedPart {
                        graph,
                        labels,
                        cells: kept,
                        ..
                    } = part;
                    let cells_pts: Vec<Vec<usize>> = kept
                        .iter()
                        .map(|&c| labelling.cells_pts[c].clone())
                        .collect();
                    // Roof type from the planes in use, superstructures (dormers,
                    // chimneys: planes inside one other plane) left out.
                    let mut shapes: Vec<attributes::PlaneShape> = Vec::new();
                    let mut used: Vec<usize> = labels.clone();
                    used.sort_unstable();
                    used.dedup();
                    let islands = superstructures(&graph, &labels);
                    for &l in used.iter().filter(|l| !islands.contains(l)) {
                        let a: f64 = (0..graph.cells.len())
                            .filter(|&c| labels[c] == l)
                            .map(|c| graph.cell_area(c))
                            .sum();
                        let p = &pl.planes[l];
                        let az = (-p.g[0]).atan2(-p.g[1]).to_degrees().rem_euclid(360.0);
                        shapes.push(attributes::PlaneShape {
                            area: a,
                            slope_deg: p.slope_deg(),
                            azimuth_deg: az,
                        });
                    }
                    roof_planes = used.len();
                    if let Some(s) = &lod22 {
                        roof_type = attributes::roof_type(&shapes, s, params.flat_slope_deg);
                    }
                    // LoD1.3: one flat height per cluster of plane heights.
                    let mut per_label: Vec<Vec<f64>> = vec![Vec::new(); pl.planes.len()];
                    for (c, ids) in cells_pts.iter().enumerate() {
                        per_label[labels[c]].extend(ids.iter().map(|&i| pts[i][2]));
                    }
                    let mut hs: Vec<(f64, usize)> = used
                        .iter()
                        .map(|&l| {
                            (
                                points::quantile(&per_label[l], params.flat_roof_quantile)
                                    .unwrap_or(z12),
                                l,
                            )
                        })
                        .collect();
                    hs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                    let mut group_of = vec![0usize; pl.planes.len()];
                    let mut flats: Vec<RoofPlane> = Vec::new();
                    let mut members: Vec<f64> = Vec::new();
                    let mut last = f64::MIN;
                    // The last group always needs its flat, even when its planes hold
                    // no points (then `members` is empty and it takes the LoD1.2 height).
                    let any_label = !hs.is_empty();
                    for (h, l) in hs {
                        if h - last > params.lod13_step_m && !members.is_empty() {
                            flats.push(RoofPlane::flat(
                                points::quantile(&members, params.flat_roof_quantile).unwrap_or(h),
                            ));
                            members.clear();
                        }
                        group_of[l] = flats.len();
                        members.extend_from_slice(&per_label[l]);
                        last = h;
                    }
                    if any_label {
                        flats.push(RoofPlane::flat(
                            points::quantile(&members, params.flat_roof_quantile).unwrap_or(z12),
                        ));
                    }
                    for f in &mut flats {
                        f.c[2] = f.c[2].max(ground_max + 0.5);
                    }
                    let labels13: Vec<usize> = labels.iter().map(|&l| group_of[l]).collect();
                    match solid::extrude(&graph, &labels13, &flats, &ground) {
                        Ok(s) => {
                            let errs = validate(&s);
                            if errs.is_empty() {
                                lod13 = Some(s);
                            } else {
                                reasons.push(format!("lod1.3 invalid: {}", errs[0]));
                            }
                        }
                        Err(e) => reasons.push(format!("lod1.3: {e}")),
                    }
                    elapsed.solids += t.elapsed();
                }
            }
        }
    }

    let t = Instant::now();
    let lod12_errs = validate(&lod12);
    let (best, best_solid, errs) = if let Some(s) = &lod22 {
        (Lod::Lod22, s, Vec::new())
    } else if let Some(s) = &lod13 {
        (Lod::Lod13, s, Vec::new())
    } else {
        (Lod::Lod12, &lod12, lod12_errs.clone())
    };
    let lod_reason = (best != Lod::Lod22).then(|| reasons.join("; "));
    let inside_p: Vec<Point3<f64>> = inside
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
    let gz: Vec<f64> = fp_graph.verts.iter().map(|v| ground.height(*v)).collect();
    let ground_height_min = gz.iter().cloned().fold(f64::MAX, f64::min);
    let ground_height_mean = gz.iter().sum::<f64>() / gz.len().max(1) as f64;
    if best != Lod::Lod22 && roof_planes == 0 {
        roof_type = RoofType::Flat;
    }
    let mut error_codes: Vec<u16> = errs.iter().map(|e| e.code).collect();
    error_codes.sort_unstable();
    error_codes.dedup();
    elapsed.attributes = t.elapsed();
    elapsed.total = t0.elapsed();
    let attributes = Attributes {
        roof_type,
        roof_planes,
        ground_height_min,
        ground_height_mean,
        h_min,
        h_50p,
        h_70p,
        h_max,
        volume,
        roof_area,
        rmse,
        point_count: n_inside,
        density,
        valid: error_codes.is_empty(),
        error_codes,
        solver,
        planes_detected,
        roof_lines: n_lines,
        cells: n_cells,
        inlier_fraction,
        open_area: if best == Lod::Lod22 { open_area } else { 0.0 },
        open_roofed_reason,
        elapsed,
        faces,
    };
    tracing::debug!(
        lod = best.as_str(),
        rmse,
        reason = lod_reason.as_deref().unwrap_or(""),
        "reconstructed"
    );
    Ok(Reconstruction {
        best,
        lod12: to_world(lod12, origin),
        lod13: lod13.map(|s| to_world(s, origin)),
        lod22: lod22.map(|s| to_world(s, origin)),
        lod_reason,
        attributes,
    })
}

#[cfg(test)]
mod tests;
