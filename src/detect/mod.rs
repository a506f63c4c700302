//! Building footprints from a classified point cloud (issue 14): detection, outline
//! tracing and regularisation, and the scores of a detection against a reference.
//!
//! Pure and deterministic: points in, polygons out; no I/O, no database.
//!
//! # Method
//!
//! 1. **Regions.** The building returns (ASPRS class 6) are grouped into connected
//!    regions at the point spacing ([`regions`]): cells of twice the spacing that touch
//!    by an edge join, unless their highest points differ by more than a storey (3 m),
//!    which parts a house from a taller neighbour along their party wall. The spacing is
//!    estimated from the density of the building points unless given. Regions under
//!    the minimum area (10 m2) are dropped, as Kokkas & Dowman drop small objects.
//! 2. **Raw outline.** Per region, an occupancy raster at half the spacing is closed
//!    with a disc of 2.5 spacings (the raster form of an alpha shape at that radius)
//!    and traced by marching squares ([`outline::raw_outline`]). Holes are kept only
//!    where something other than a building was seen (ground or vegetation
//!    returns at a quarter of the building density or more): a courtyard, not a gap in
//!    the returns over a glass roof or a dark roof patch.
//! 3. **Regularisation**, after Kokkas & Dowman's least-squares refinement of each
//!    outline segment and Mousa et al.'s orthogonal least squares: the ring is split
//!    into segments by Douglas-Peucker, the building's dominant direction is the
//!    length-weighted mean of its edges modulo 90 degrees, segments within 15 degrees
//!    of it or its normal take that direction (orthogonality, parallelism), each
//!    segment is a least-squares line through its raw boundary points, neighbouring
//!    parallel lines at about the same offset merge, and consecutive lines are
//!    intersected (or joined by a perpendicular step where parallel).
//! 4. **Eaves.** The outermost returns lie on average about half a point spacing
//!    inside the roof edge. The traced boundary already runs along the outer edges
//!    of the outermost occupied cells, a quarter spacing beyond their centres, so
//!    every line is moved outward by the other quarter spacing (on the generator's
//!    towns at 8 pts/m2 this gives the highest quality by area and a median outline
//!    RMSE of 0.08 m, where half a spacing gives 0.17 m).
//!
//! Each footprint carries a [`DetectedFootprint::confidence`] in [0, 1]; the scores of
//! a detection (seed 001's detection %, branching factor and quality %, per size
//! class, and seed 004's outline RMSE) are in [`score`]. A cloud without building
//! returns is classified first by [`classify_buildings`].

pub mod change;
mod outline;
mod regions;
pub mod score;
mod unclassified;

use geo::{Area, BoundingRect, Contains, Coord, Distance, Euclidean, LineString, Point, Polygon};
use rayon::prelude::*;
use rustc_hash::FxHashMap;

use regions::{cell_of, Cell};
pub use unclassified::{classify_buildings, ClassifyError, ClassifyReport, UnclassifiedParams};

/// ASPRS class of building returns.
pub const BUILDING_CLASS: u8 = 6;

/// How buildings are detected and outlined.
#[derive(Debug, Clone, PartialEq)]
pub struct DetectParams {
    /// Regions (and parts of them) smaller than this are dropped, m2.
    pub min_area_m2: f64,
    /// Holes smaller than this are filled, m2.
    pub min_hole_m2: f64,
    /// Mean distance between neighbouring returns, metres; `None` estimates it from
    /// the density of the building points.
    pub spacing_m: Option<f64>,
    /// Touching parts whose heights differ by more than this are separate buildings
    /// (a party wall), metres; `None` keeps every connected region whole.
    pub split_height_m: Option<f64>,
    /// Edges within this angle of the dominant direction or its normal are snapped to
    /// it, degrees.
    pub snap_tolerance_deg: f64,
    /// Radius of the disc that closes the occupancy raster, in point spacings: gaps
    /// between returns narrower than twice this fill, bays wider stay open.
    pub closing_spacings: f64,
    /// The Douglas-Peucker tolerance that splits the traced boundary into segments, in
    /// point spacings: wiggles smaller than it are not walls.
    pub simplify_spacings: f64,
    /// How far the regularised lines move outward, in point spacings: the returns lie
    /// inside the eaves, and the traced boundary makes up a quarter spacing already.
    pub outward_spacings: f64,
}

impl Default for DetectParams {
    fn default() -> Self {
        DetectParams {
            min_area_m2: 10.0,
            min_hole_m2: 4.0,
            spacing_m: None,
            split_height_m: Some(3.0),
            snap_tolerance_deg: 15.0,
            closing_spacings: 2.5,
            simplify_spacings: 2.0,
            outward_spacings: 0.25,
        }
    }
}

/// One detected building.
#[derive(Debug, Clone, PartialEq)]
pub struct DetectedFootprint {
    /// A valid polygon (OGC rules): exterior counter-clockwise, courtyards as
    /// clockwise holes.
    pub polygon: Polygon<f64>,
    /// How much the outline can be trusted, in [0, 1]: the product of
    /// - the *coverage*, the share of cells of two spacings inside the outline that
    ///   hold a building return (low for a sparse patch of misclassified returns, or
    ///   an outline that swallowed a yard),
    /// - the *fit*, `1 / (1 + (e / s)^2)` with `e` the RMS distance of the traced
    ///   boundary to the regularised outline (less the outward move) and `s` the
    ///   spacing (low when straight snapped edges do not describe the building), and
    /// - the *support*, `n / (n + 50)` for `n` returns (a few returns say little).
    pub confidence: f64,
    /// Building returns in the region.
    pub points: usize,
    /// Highest return, metres.
    pub top_z: f64,
    /// Whether the outline is regularised; `false` when regularisation gave no
    /// valid ring and the simplified traced boundary stands instead.
    pub regularized: bool,
}

/// The result of [`detect_footprints`].
#[derive(Debug, Clone, PartialEq)]
pub struct Detection {
    /// The point spacing used, metres.
    pub spacing_m: f64,
    pub footprints: Vec<DetectedFootprint>,
}

/// Why detection could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DetectError {
    #[error("{points} points but {classes} classes: one class per point is needed")]
    LengthMismatch { points: usize, classes: usize },
    #[error("point spacing {0} m: it must be a positive number")]
    BadSpacing(f64),
}

/// Detects the buildings of a classified cloud: `points` are (x, y, z) in a projected
/// CRS in metres, `classes` their ASPRS classes (class 6 is building; the others only
/// tell courtyards from gaps). Footprints come ordered by their south-west cell, so
/// the same input always gives the same output. A cloud without building returns, or
/// with too few to tell a spacing, gives no footprints.
pub fn detect_footprints(
    points: &[[f64; 3]],
    classes: &[u8],
    params: &DetectParams,
) -> Result<Detection, DetectError> {
    if points.len() != classes.len() {
        return Err(DetectError::LengthMismatch {
            points: points.len(),
            classes: classes.len(),
        });
    }
    let finite = |p: &[f64; 3]| p.iter().all(|v| v.is_finite());
    let building: Vec<usize> = (0..points.len())
        .filter(|&i| classes[i] == BUILDING_CLASS && finite(&points[i]))
        .collect();
    let spacing = match params.spacing_m {
        Some(s) if s.is_finite() && s > 0.0 => s,
        Some(s) => return Err(DetectError::BadSpacing(s)),
        None => {
            match regions::estimate_spacing(building.iter().map(|&i| (points[i][0], points[i][1])))
            {
                Some(s) => s,
                None => {
                    return Ok(Detection {
                        spacing_m: f64::NAN,
                        footprints: Vec::new(),
                    })
                }
            }
        }
    };
    let open = OpenPoints::new(points, classes, finite);
    let groups = regions::regions(points, &building, 2.0 * spacing, params.split_height_m);
    // A region with fewer returns than half the minimum area holds cannot reach it
    // (the closing adds at most a rim): skip it before rasterising.
    let footprints: Vec<Vec<DetectedFootprint>> = groups
        .par_iter()
        .filter(|g| (g.len() as f64) * spacing * spacing >= 0.5 * params.min_area_m2)
        .map(|g| outline_region(points, g, spacing, params, &open))
        .collect();
    Ok(Detection {
        spacing_m: spacing,
        footprints: footprints.into_iter().flatten().collect(),
    })
}

/// The returns that are not building returns, by cells of [`OpenPoints::CELL_M`], to
/// count those inside a hole.
struct OpenPoints(FxHashMap<Cell, Vec<Coord<f64>>>);

impl OpenPoints {
    const CELL_M: f64 = 4.0;

    fn new(points: &[[f64; 3]], classes: &[u8], finite: impl Fn(&[f64; 3]) -> bool) -> Self {
        let mut m: FxHashMap<Cell, Vec<Coord<f64>>> = FxHashMap::default();
        for (p, &c) in points.iter().zip(classes) {
            if c != BUILDING_CLASS && finite(p) {
                m.entry(cell_of(p[0], p[1], Self::CELL_M))
                    .or_default()
                    .push(Coord { x: p[0], y: p[1] });
            }
        }
        OpenPoints(m)
    }

    /// Returns inside `ring`.
    fn count_in(&self, ring: &LineString<f64>) -> usize {
        let Some(b) = ring.bounding_rect() else {
            return 0;
        };
        let poly = Polygon::new(ring.clone(), vec![]);
        let (i0, j0) = cell_of(b.min().x, b.min().y, Self::CELL_M);
        let (i1, j1) = cell_of(b.max().x, b.max().y, Self::CELL_M);
        let mut n = 0;
        for i in i0..=i1 {
            for j in j0..=j1 {
                if let Some(v) = self.0.get(&(i, j)) {
                    n += v.iter().filter(|&&c| poly.contains(&c)).count();
                }
            }
        }
        n
    }
}

/// The footprints of one region (a closing may leave it in several parts).
fn outline_region(
    points: &[[f64; 3]],
    idx: &[usize],
    spacing: f64,
    params: &DetectParams,
    open: &OpenPoints,
) -> Vec<DetectedFootprint> {
    let xy: Vec<[f64; 2]> = idx.iter().map(|&i| [points[i][0], points[i][1]]).collect();
    let top_z = idx
        .iter()
        .map(|&i| points[i][2])
        .fold(f64::NEG_INFINITY, f64::max);
    let cell = (0.5 * spacing).max(0.05);
    let raw = outline::raw_outline(&xy, cell, params.closing_spacings * spacing);
    let reg = outline::Regularize {
        simplify_m: (params.simplify_spacings * spacing).max(2.0 * cell),
        snap_rad: params.snap_tolerance_deg.to_radians(),
        outward_m: params.outward_spacings * spacing,
        trim_m: spacing,
    };
    let density = 1.0 / (spacing * spacing);
    let mut out = Vec::new();
    for part in raw {
        if part.unsigned_area() < params.min_area_m2 {
            continue;
        }
        let holes: Vec<&LineString<f64>> = part
            .interiors()
            .iter()
            .filter(|h| {
                let a = Polygon::new((*h).clone(), vec![]).unsigned_area();
                a >= params.min_hole_m2 && open.count_in(h) as f64 >= 0.25 * density * a
            })
            .collect();
        let theta = outline::dominant_direction(&part, reg.simplify_m);
        let ext = outline::regularize_ring(part.exterior(), theta, &reg);
        let regularized = ext.is_some();
        let exterior =
            ext.unwrap_or_else(|| outline::simplified_ring(part.exterior(), reg.simplify_m));
        let mut polygon = Polygon::new(exterior, vec![]);
        for h in holes {
            let ring = outline::regularize_ring(h, theta, &reg)
                .unwrap_or_else(|| outline::simplified_ring(h, reg.simplify_m));
            let mut interiors = polygon.interiors().to_vec();
            interiors.push(ring);
            let with = Polygon::new(polygon.exterior().clone(), interiors);
            if geo::Validation::is_valid(&with) {
                polygon = with;
            }
        }
        if polygon.unsigned_area() < params.min_area_m2 {
            continue;
        }
        let n = xy
            .iter()
            .filter(|p| polygon.contains(&Coord { x: p[0], y: p[1] }))
            .count()
            .max(1);
        let confidence = coverage(&polygon, &xy, 2.0 * spacing)
            * fit(&part, &polygon, reg.outward_m, spacing)
            * (n as f64 / (n as f64 + 50.0));
        out.push(DetectedFootprint {
            polygon,
            confidence,
            points: n,
            top_z,
            regularized,
        });
    }
    out
}

/// The share of the cells of `cell_m` whose centre lies inside `polygon` that hold a
/// point of `xy`.
fn coverage(polygon: &Polygon<f64>, xy: &[[f64; 2]], cell_m: f64) -> f64 {
    let Some(b) = polygon.bounding_rect() else {
        return 0.0;
    };
    let held: rustc_hash::FxHashSet<Cell> =
        xy.iter().map(|p| cell_of(p[0], p[1], cell_m)).collect();
    let (i0, j0) = cell_of(b.min().x, b.min().y, cell_m);
    let (i1, j1) = cell_of(b.max().x, b.max().y, cell_m);
    let (mut inside, mut hit) = (0u64, 0u64);
    for i in i0..=i1 {
        for j in j0..=j1 {
            let c = Coord {
                x: (i as f64 + 0.5) * cell_m,
                y: (j as f64 + 0.5) * cell_m,
            };
            if polygon.contains(&c) {
                inside += 1;
                hit += u64::from(held.contains(&(i, j)));
            }
        }
    }
    if inside == 0 {
        1.0
    } else {
        hit as f64 / inside as f64
    }
}

/// `1 / (1 + (e / s)^2)`, `e` the RMS over the traced exterior's vertices of their
/// distance to the outline's exterior less the outward move.
fn fit(raw: &Polygon<f64>, outline: &Polygon<f64>, outward_m: f64, spacing: f64) -> f64 {
    let ring = outline.exterior();
    let v = &raw.exterior().0;
    if v.is_empty() {
        return 0.0;
    }
    let sum: f64 = v
        .iter()
        .map(|&c| (Euclidean.distance(&Point(c), ring) - outward_m).powi(2))
        .sum();
    let e = (sum / v.len() as f64).sqrt();
    1.0 / (1.0 + (e / spacing).powi(2))
}

#[cfg(test)]
mod tests {
    use super::score::evaluate;
    use super::*;
    use geo::{polygon, MultiPolygon, Rotate, Validation};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Returns over the box `[x0, x1] x [y0, y1]` at `density` per m2, uniformly
    /// random: class 6 inside `building` (at 6 m, 5 cm noise), class 2 elsewhere.
    fn sample(
        building: &MultiPolygon<f64>,
        bbox: [f64; 4],
        density: f64,
        seed: u64,
    ) -> (Vec<[f64; 3]>, Vec<u8>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let [x0, y0, x1, y1] = bbox;
        let n = ((x1 - x0) * (y1 - y0) * density) as usize;
        let (mut pts, mut cls) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for _ in 0..n {
            let x = rng.random_range(x0..x1);
            let y = rng.random_range(y0..y1);
            let inside = building.contains(&Coord { x, y });
            let z = if inside { 6.0 } else { 0.0 } + rng.random_range(-0.05..0.05);
            pts.push([x, y, z]);
            cls.push(if inside { BUILDING_CLASS } else { 2 });
        }
        (pts, cls)
    }

    fn detect(pts: &[[f64; 3]], cls: &[u8]) -> Vec<DetectedFootprint> {
        detect_footprints(pts, cls, &DetectParams::default())
            .expect("detection")
            .footprints
    }

    /// The interior angles of a ring, degrees.
    fn angles(ring: &LineString<f64>) -> Vec<f64> {
        let v = &ring.0[..ring.0.len() - 1];
        let m = v.len();
        (0..m)
            .map(|k| {
                let (a, b, c) = (v[(k + m - 1) % m], v[k], v[(k + 1) % m]);
                let t1 = (b.y - a.y).atan2(b.x - a.x);
                let t2 = (c.y - b.y).atan2(c.x - b.x);
                (t2 - t1).to_degrees().rem_euclid(360.0)
            })
            .collect()
    }

    fn assert_right_angles(p: &Polygon<f64>) {
        for a in angles(p.exterior()) {
            let off = ((a / 90.0).round() * 90.0 - a).abs();
            assert!(off < 0.5, "angle {a} in {:?}", p.exterior());
        }
    }

    fn check_one(truth: MultiPolygon<f64>, bbox: [f64; 4], corners: usize) {
        let (pts, cls) = sample(&truth, bbox, 8.0, 7);
        let found = detect(&pts, &cls);
        assert_eq!(found.len(), 1, "{found:?}");
        let f = &found[0];
        assert!(f.regularized);
        assert!(f.polygon.is_valid());
        assert_right_angles(&f.polygon);
        assert_eq!(f.polygon.exterior().0.len() - 1, corners, "{:?}", f.polygon);
        let e = evaluate(std::slice::from_ref(&f.polygon), &[truth]);
        let rmse = e.outline_rmse_m.expect("matched");
        assert!(rmse < 0.3, "outline RMSE {rmse} m");
        assert!(e.area.quality > 0.95, "{:?}", e.area);
        assert!(
            f.confidence > 0.5 && f.confidence <= 1.0,
            "{}",
            f.confidence
        );
    }

    #[test]
    fn rectangle_comes_back_square_within_a_third_of_a_metre() {
        let r = polygon![(x: 0.0, y: 0.0), (x: 14.0, y: 0.0), (x: 14.0, y: 9.0), (x: 0.0, y: 9.0)];
        let r = r.rotate_around_point(23.0, Point::new(7.0, 4.5));
        check_one(MultiPolygon(vec![r]), [-8.0, -8.0, 22.0, 17.0], 4);
    }

    #[test]
    fn l_shape_keeps_its_six_right_angles() {
        let l = polygon![
            (x: 0.0, y: 0.0), (x: 20.0, y: 0.0), (x: 20.0, y: 8.0),
            (x: 8.0, y: 8.0), (x: 8.0, y: 18.0), (x: 0.0, y: 18.0),
        ];
        check_one(MultiPolygon(vec![l]), [-6.0, -6.0, 26.0, 24.0], 6);
    }

    #[test]
    fn courtyard_becomes_a_hole_and_a_gap_does_not() {
        let outer = LineString::from(vec![(0.0, 0.0), (30.0, 0.0), (30.0, 30.0), (0.0, 30.0)]);
        let yard = LineString::from(vec![(10.0, 10.0), (10.0, 20.0), (20.0, 20.0), (20.0, 10.0)]);
        let truth = MultiPolygon(vec![Polygon::new(outer, vec![yard])]);
        let (mut pts, mut cls) = sample(&truth, [-5.0, -5.0, 35.0, 35.0], 8.0, 3);
        // A roof patch without returns (a gap, 3 m across) in the west wing.
        let (keep_p, keep_c): (Vec<_>, Vec<_>) = pts
            .iter()
            .zip(&cls)
            .filter(|(p, _)| (p[0] - 5.0).hypot(p[1] - 15.0) > 1.5)
            .map(|(p, c)| (*p, *c))
            .unzip();
        (pts, cls) = (keep_p, keep_c);
        let found = detect(&pts, &cls);
        assert_eq!(found.len(), 1);
        let p = &found[0].polygon;
        assert!(p.is_valid());
        assert_eq!(p.interiors().len(), 1, "{p:?}");
        let hole = Polygon::new(p.interiors()[0].clone(), vec![]).unsigned_area();
        assert!((hole - 100.0).abs() < 12.0, "courtyard {hole} m2");
    }

    #[test]
    fn two_buildings_apart_are_two_footprints() {
        let a = polygon![(x: 0.0, y: 0.0), (x: 10.0, y: 0.0), (x: 10.0, y: 8.0), (x: 0.0, y: 8.0)];
        let b =
            polygon![(x: 13.0, y: 0.0), (x: 25.0, y: 0.0), (x: 25.0, y: 10.0), (x: 13.0, y: 10.0)];
        let truth = MultiPolygon(vec![a, b]);
        let (pts, cls) = sample(&truth, [-5.0, -5.0, 30.0, 15.0], 8.0, 11);
        let found = detect(&pts, &cls);
        assert_eq!(found.len(), 2, "{found:?}");
        let e = evaluate(
            &found.iter().map(|f| f.polygon.clone()).collect::<Vec<_>>(),
            &[truth],
        );
        assert!(e.area.quality > 0.9, "{:?}", e.area);
    }

    #[test]
    fn party_wall_between_heights_a_storey_apart_splits() {
        let low =
            polygon![(x: 0.0, y: 0.0), (x: 10.0, y: 0.0), (x: 10.0, y: 12.0), (x: 0.0, y: 12.0)];
        let high =
            polygon![(x: 10.0, y: 0.0), (x: 22.0, y: 0.0), (x: 22.0, y: 12.0), (x: 10.0, y: 12.0)];
        let truth = MultiPolygon(vec![low.clone(), high.clone()]);
        let (mut pts, cls) = sample(&truth, [-5.0, -5.0, 27.0, 17.0], 8.0, 13);
        for p in pts
            .iter_mut()
            .filter(|p| high.contains(&Coord { x: p[0], y: p[1] }))
        {
            p[2] += 6.0;
        }
        let split = detect(&pts, &cls);
        assert_eq!(split.len(), 2, "{split:?}");
        let whole = detect_footprints(
            &pts,
            &cls,
            &DetectParams {
                split_height_m: None,
                ..DetectParams::default()
            },
        )
        .expect("detection")
        .footprints;
        assert_eq!(whole.len(), 1);
        let parts: Vec<Polygon<f64>> = split.iter().map(|f| f.polygon.clone()).collect();
        let e = evaluate(&parts, &[MultiPolygon(vec![low]), MultiPolygon(vec![high])]);
        assert!(e.area.quality > 0.9, "{:?}", e.area);
        assert_eq!(e.found().found, 2);
        assert!(e.outline_rmse_m.expect("matched") < 0.5, "{e:?}");
    }

    #[test]
    fn small_sheds_and_bad_input() {
        let shed = polygon![(x: 0.0, y: 0.0), (x: 2.5, y: 0.0), (x: 2.5, y: 3.0), (x: 0.0, y: 3.0)];
        let (pts, cls) = sample(&MultiPolygon(vec![shed]), [-5.0, -5.0, 8.0, 8.0], 8.0, 5);
        assert!(detect(&pts, &cls).is_empty(), "7.5 m2 is under the minimum");
        assert!(matches!(
            detect_footprints(&pts, &cls[1..], &DetectParams::default()),
            Err(DetectError::LengthMismatch { .. })
        ));
        let none = detect_footprints(&[[0.0, 0.0, 0.0]], &[2], &DetectParams::default());
        assert_eq!(none.map(|d| d.footprints.len()), Ok(0));
    }
}
