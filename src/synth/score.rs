//! Scores a reconstructed solid against a synthetic building's exact truth: the roof
//! height field on a 0.25 m grid, and the footprint the solid stands on.
//!
//! Used by the acceptance test (`tests/recon_synth_acceptance.rs`) and by
//! `examples/recon_synth_eval.rs`, so both report the same numbers: per building
//! ([`score_roof`]), and per group of buildings ([`summarize`]), such as the wing
//! combinations ([`by_combination`], labelled by [`SynthBuilding::wing_combination`]).

use std::collections::BTreeMap;

use geo::{Area, BooleanOps, BoundingRect, Contains, LineString, MultiPolygon, Point, Polygon};
use rstar::{primitives::GeomWithData, RTree, AABB};

use super::{SynthBuilding, Town};
use crate::geom::predicates::seg_point_dist;
use crate::geom::validate::area_vector;
use crate::geom::{LidarPoint, Solid, SurfaceKind};

/// Sample spacing of the roof comparison, m.
const GRID_M: f64 = 0.25;

/// A model this far off its truth at a sample has the wrong roof there, m.
pub const WRONG_ROOF_M: f64 = 0.5;

/// A building whose roof RMSE is under this is right, m (the issue 4 and 20 goals
/// count the share of buildings under it).
pub const PASS_RMSE_M: f64 = 0.30;

/// How far a solid's roof is from the truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoofScore {
    /// RMS of model minus truth roof height (chimneys, dormers and roof boxes are not
    /// truth), the model height nearest the truth where a sample is on a model step
    /// line ([`model_roof_height_nearest`]); a sample without a model roof counts
    /// 10 m; in the open part of the footprint the truth is the terrain and no roof
    /// is right.
    pub rmse: f64,
    /// The same against the surface with chimneys, dormers and roof boxes.
    pub surface_rmse: f64,
    /// The same against the LoD2.2 roof: with dormers, without chimneys and roof
    /// boxes ([`SynthBuilding::lod22_height`]).
    pub lod22_rmse: f64,
    /// Share of the samples where the model is off the truth roof by more than
    /// [`WRONG_ROOF_M`].
    pub wrong_share: f64,
    /// Samples compared.
    pub samples: usize,
}

/// A sample this close to a roof face's outline counts as on that face, in metres: a
/// step line placed within 5 mm of the truth's is in the right place, and a sample
/// between the two would otherwise count the whole step height (seed 1,
/// synth-000174: a sample 1.2 mm from a 3.25 m step put 0.054 m on the house's
/// RMSE).
pub const ON_EDGE_M: f64 = 5e-3;

/// The model's roof height at `(x, y)`: the highest roof face above it, or, where no
/// face covers the point, the highest face whose outline passes within [`ON_EDGE_M`].
///
/// Why the second rule: a grid sample can fall on an eave or a junction, where the
/// model's outline is a float rounding away from the truth's; missed, it would count
/// as a 10 m error and one such sample lifts a house's RMSE by 0.2 m.
pub fn model_roof_height(s: &Solid, x: f64, y: f64) -> Option<f64> {
    highest(&roof_heights_at(s, x, y))
}

/// The model's roof height at `(x, y)` nearest `truth`, among the faces above the
/// point and those whose outline passes within [`ON_EDGE_M`] of it.
///
/// Why: a sample on a step line, where the model has a wall between two roof faces,
/// is on both faces, as the truth's own step is; the higher one is right only on the
/// upper side of the truth's step.
pub fn model_roof_height_nearest(s: &Solid, x: f64, y: f64, truth: f64) -> Option<f64> {
    nearest(&roof_heights_at(s, x, y), truth)
}

fn highest(at: &[FaceHeight]) -> Option<f64> {
    let inside = at.iter().filter(|h| h.inside).map(|h| h.z).reduce(f64::max);
    inside.or_else(|| at.iter().map(|h| h.z).reduce(f64::max))
}

fn nearest(at: &[FaceHeight], truth: f64) -> Option<f64> {
    at.iter()
        .map(|h| h.z)
        .min_by(|a, b| (a - truth).abs().total_cmp(&(b - truth).abs()))
}

/// A roof face's height at a point, and whether the face covers the point (or only
/// passes within [`ON_EDGE_M`] of it).
struct FaceHeight {
    z: f64,
    inside: bool,
}

/// Every roof face that covers `(x, y)` or whose outline passes within [`ON_EDGE_M`].
fn roof_heights_at(s: &Solid, x: f64, y: f64) -> Vec<FaceHeight> {
    let ring2 =
        |r: &[nalgebra::Point3<f64>]| -> Vec<[f64; 2]> { r.iter().map(|p| [p.x, p.y]).collect() };
    let mut out = Vec::new();
    for f in s.faces.iter().filter(|f| f.kind == SurfaceKind::Roof) {
        let n = area_vector(f);
        if n.z.abs() < 1e-9 {
            continue;
        }
        let p = f.exterior[0];
        let z = p.z - (n.x * (x - p.x) + n.y * (y - p.y)) / n.z;
        let rings: Vec<Vec<[f64; 2]>> = std::iter::once(&f.exterior)
            .chain(&f.interiors)
            .map(|r| ring2(r))
            .collect();
        let inside = rings.iter().filter(|r| point_in_ring([x, y], r)).count() % 2 == 1;
        if inside || rings.iter().any(|r| ring_distance([x, y], r) < ON_EDGE_M) {
            out.push(FaceHeight { z, inside });
        }
    }
    out
}

/// The distance from `p` to the closed ring's edges.
fn ring_distance(p: [f64; 2], ring: &[[f64; 2]]) -> f64 {
    (0..ring.len())
        .map(|i| seg_point_dist(p, ring[i], ring[(i + 1) % ring.len()]))
        .fold(f64::INFINITY, f64::min)
}

fn point_in_ring(p: [f64; 2], ring: &[[f64; 2]]) -> bool {
    let mut c = false;
    for i in 0..ring.len() {
        let (a, b) = (ring[i], ring[(i + 1) % ring.len()]);
        if (a[1] > p[1]) != (b[1] > p[1])
            && a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]) > p[0]
        {
            c = !c;
        }
    }
    c
}

/// Compares the solid's roof with the building's truth on a 0.25 m grid over its
/// bounding box; `terrain` is the truth in the open part of the footprint.
pub fn score_roof(b: &SynthBuilding, s: &Solid, terrain: &dyn Fn(f64, f64) -> f64) -> RoofScore {
    let Some(r) = b.footprint.bounding_rect() else {
        return RoofScore {
            rmse: f64::NAN,
            surface_rmse: f64::NAN,
            lod22_rmse: f64::NAN,
            wrong_share: f64::NAN,
            samples: 0,
        };
    };
    let (mut sum, mut sum_s, mut sum_l, mut wrong, mut k) = (0.0, 0.0, 0.0, 0usize, 0usize);
    let mut y = r.min().y + GRID_M / 2.0;
    while y < r.max().y {
        let mut x = r.min().x + GRID_M / 2.0;
        while x < r.max().x {
            let at = roof_heights_at(s, x, y);
            if let Some(truth) = b.roof_height(x, y) {
                let off = |t: f64| nearest(&at, t).map_or(10.0, |m| m - t);
                let d = off(truth);
                let ds = off(b.surface_height(x, y).unwrap_or(truth));
                let dl = off(b.lod22_height(x, y).unwrap_or(truth));
                sum += d * d;
                sum_s += ds * ds;
                sum_l += dl * dl;
                wrong += usize::from(d.abs() > WRONG_ROOF_M);
                k += 1;
            } else if b.is_open(x, y) {
                let d = highest(&at).map_or(0.0, |m| m - terrain(x, y));
                sum += d * d;
                sum_s += d * d;
                sum_l += d * d;
                wrong += usize::from(d.abs() > WRONG_ROOF_M);
                k += 1;
            }
            x += GRID_M;
        }
        y += GRID_M;
    }
    let n = k.max(1) as f64;
    RoofScore {
        rmse: (sum / n).sqrt(),
        surface_rmse: (sum_s / n).sqrt(),
        lod22_rmse: (sum_l / n).sqrt(),
        wrong_share: wrong as f64 / n,
        samples: k,
    }
}

/// The `q` quantile of `v` (nearest rank; NaN when empty).
pub fn quantile(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s[((q * (s.len() - 1) as f64).round() as usize).min(s.len() - 1)]
}

/// Roof RMSEs of a group of buildings, summed up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    pub count: usize,
    pub median: f64,
    pub mean: f64,
    pub p90: f64,
    pub max: f64,
    /// Share of the buildings under [`PASS_RMSE_M`], 0 to 1.
    pub under: f64,
}

/// Median, mean, p90, maximum and share under [`PASS_RMSE_M`] of `rmses` (NaN for
/// none).
pub fn summarize(rmses: &[f64]) -> Summary {
    let n = rmses.len();
    let per = |x: f64| if n == 0 { f64::NAN } else { x / n as f64 };
    Summary {
        count: n,
        median: quantile(rmses, 0.5),
        mean: per(rmses.iter().sum()),
        p90: quantile(rmses, 0.9),
        max: rmses.iter().copied().reduce(f64::max).unwrap_or(f64::NAN),
        under: per(rmses.iter().filter(|&&r| r < PASS_RMSE_M).count() as f64),
    }
}

/// Summaries of the roof RMSEs grouped by `label`, in label order.
pub fn by_label<'a, L: Ord>(
    scored: impl IntoIterator<Item = (&'a SynthBuilding, f64)>,
    label: impl Fn(&SynthBuilding) -> L,
) -> BTreeMap<L, Summary> {
    let mut groups: BTreeMap<L, Vec<f64>> = BTreeMap::new();
    for (b, rmse) in scored {
        groups.entry(label(b)).or_default().push(rmse);
    }
    groups
        .into_iter()
        .map(|(l, v)| (l, summarize(&v)))
        .collect()
}

/// Summaries of the roof RMSEs per wing combination (`flat+gable+shed`, ...).
pub fn by_combination<'a>(
    scored: impl IntoIterator<Item = (&'a SynthBuilding, f64)>,
) -> BTreeMap<String, Summary> {
    by_label(scored, SynthBuilding::wing_combination)
}

/// Intersection over union of the solid's ground faces (projected) and `footprint`.
///
/// The ground faces tile the base without overlapping, so their areas and their
/// intersections with the footprint add up face by face; unioning them first (many
/// small faces sharing edges) is both slower and what the boolean operations
/// stumble over.
pub fn footprint_iou(s: &Solid, footprint: &MultiPolygon<f64>) -> f64 {
    let ring = |r: &[nalgebra::Point3<f64>]| {
        LineString::from(r.iter().map(|p| (p.x, p.y)).collect::<Vec<_>>())
    };
    let (mut base, mut inter) = (0.0, 0.0);
    for f in s.faces.iter().filter(|f| f.kind == SurfaceKind::Ground) {
        let g = MultiPolygon::new(vec![Polygon::new(
            ring(&f.exterior),
            f.interiors.iter().map(|r| ring(r)).collect(),
        )]);
        base += g.unsigned_area();
        inter += g.intersection(footprint).unsigned_area();
    }
    let union = base + footprint.unsigned_area() - inter;
    if union <= 0.0 {
        return 0.0;
    }
    inter / union
}

/// A town's points, indexed to crop them per footprint as the importer does.
pub struct TownPoints<'a> {
    town: &'a Town,
    tree: RTree<GeomWithData<[f64; 2], usize>>,
}

impl<'a> TownPoints<'a> {
    pub fn new(town: &'a Town) -> TownPoints<'a> {
        let tree = RTree::bulk_load(
            town.points
                .iter()
                .enumerate()
                .map(|(i, p)| GeomWithData::new([p.x, p.y], i))
                .collect(),
        );
        TownPoints { town, tree }
    }

    /// The points inside `b`'s footprint or within `buffer_m` of it, in town order.
    pub fn crop(&self, b: &SynthBuilding, buffer_m: f64) -> Vec<LidarPoint> {
        use geo::{Distance, Euclidean};
        let Some(r) = b.footprint.bounding_rect() else {
            return Vec::new();
        };
        let env = AABB::from_corners(
            [r.min().x - buffer_m, r.min().y - buffer_m],
            [r.max().x + buffer_m, r.max().y + buffer_m],
        );
        let mut ids: Vec<usize> = self
            .tree
            .locate_in_envelope(&env)
            .map(|g| g.data)
            .filter(|&i| {
                let p = &self.town.points[i];
                let q = Point::new(p.x, p.y);
                b.footprint.contains(&q) || Euclidean.distance(&q, &b.footprint) <= buffer_m
            })
            .collect();
        ids.sort_unstable();
        ids.into_iter().map(|i| self.town.points[i]).collect()
    }
}
