//! Building returns in a cloud without a building class (AHN2, raw surveys), so that
//! [`detect_footprints`](super::detect_footprints) can run on it (issue 14).
//!
//! # Method
//!
//! 1. **Ground and height.** tetto's progressive morphological filter
//!    ([`classify_ground`]) marks the ground; a TIN of the ground points, rasterised
//!    at 1 m, is the DTM, and a point's height above it (the nDSM) is what tells a roof
//!    from a yard on sloping terrain, where the absolute height does not. Only points
//!    higher than [`UnclassifiedParams::min_height_m`] (2.5 m, about the lowest eave)
//!    are candidates: cars, hedges and garden walls stay below it. Sheds and annexes
//!    from [`UnclassifiedParams::low_height_m`] (1.5 m) up are candidates too, held
//!    to stricter limits below (a roughness of 0.08 m and a tenth of multiple returns),
//!    which a shed's roof meets and a hedge does not.
//! 2. **Points.** Above the ground, roofs and trees are told apart by the shape of the
//!    candidates within [`UnclassifiedParams::radius_m`] of each (principal components
//!    of their covariance): a roof is locally a plane, so the spread across its best
//!    plane (the *roughness*, the root of the smallest eigenvalue) is the ranging noise,
//!    while a crown scatters returns through its depth. A plane also spreads in two
//!    directions (the middle eigenvalue is not small), which a power line or the top of
//!    a lone wall does not. The laser passes through foliage and branches and rarely
//!    through a roof, so a neighbourhood where many returns belong to pulses with more
//!    than one return is vegetation even where the crown's top looks smooth (the
//!    generator's crowns, leaf-on trees at low density).
//! 3. **Regions.** Points are pooled in cells of [`UnclassifiedParams::cell_m`]: a cell
//!    is roof where most of its candidates passed the point test, so that a stray
//!    smooth patch in a crown or a rough chimney does not decide alone. A roof ridge is
//!    rough at the scale of the neighbourhood (two planes meet there), so a candidate
//!    cell with roof cells within two cells on both sides, along a row, a column or a
//!    diagonal, is roof too. Roof cells then join into 8-connected regions; a region
//!    smaller than [`UnclassifiedParams::min_area_m2`], or without a core (fewer than
//!    [`UnclassifiedParams::min_core_share`] of its cells have all eight neighbours in
//!    it), is a patch of crown or clutter, speckles and strands, and is dropped. (A
//!    bound on the boundary length against the area was tried first: Delft's terraces
//!    join into long regions with courtyards, and it dropped whole streets.)
//!
//! Every candidate in a kept region's cells becomes a building return (class 6);
//! candidates that failed the point test become high vegetation (class 5); the others
//! (in dropped regions, or below the height threshold) keep their class.
//!
//! Pure and deterministic: the per-point work runs on rayon, but every point's outcome
//! depends only on the input.

use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use rayon::prelude::*;
use rustc_hash::{FxHashMap, FxHashSet};

use super::regions::{cell_of, Cell};
use crate::geom::union_find::UnionFind;
use crate::geom::{class, LidarPoint};
use crate::terrain::{
    classify_ground, dtm_from_points, DtmOptions, Extent, GroundFilterConfig, OutsideHull,
    TerrainError,
};

/// How an unclassified cloud is classified ([`classify_buildings`]).
#[derive(Debug, Clone, PartialEq)]
pub struct UnclassifiedParams {
    /// The ground filter. Its largest window must exceed the widest flat roof, or that
    /// roof is taken for ground.
    pub ground: GroundFilterConfig,
    /// Cell of the DTM, m.
    pub dtm_cell_m: f64,
    /// Candidates are higher than this above the DTM, m.
    pub min_height_m: f64,
    /// Candidates from this height up to `min_height_m` (sheds, garages, annexes) must
    /// pass the stricter `low_*` limits: hedges and low crowns stand there too. `None`:
    /// nothing below `min_height_m`. Delft (classes thrown away): quality 83.6 -> 84.4 %,
    /// sheds under 25 m2 found 26 -> 28 of 46; the generator 95.3 -> 97.7 %; the IGN
    /// village 69.9 -> 69.7 %. Looser limits find more sheds (0.3 m and a half: 35 of
    /// 46) but as many hedges, and the quality falls (83.1 %).
    pub low_height_m: Option<f64>,
    /// Roughness limit for the low candidates, m.
    pub low_max_roughness_m: f64,
    /// Share of multiple returns allowed around the low candidates.
    pub low_max_multi_return_share: f64,
    /// Radius of the neighbourhood of a point (a sphere), m: a few point spacings, and
    /// small against a roof face.
    pub radius_m: f64,
    /// Fewer candidates than this in the neighbourhood (the point itself counted) tell
    /// no plane: the point fails.
    pub min_neighbours: usize,
    /// Largest roughness (RMS distance to the neighbourhood's plane) of a roof, m.
    pub max_roughness_m: f64,
    /// Smallest ratio of the middle to the largest eigenvalue: below it the
    /// neighbourhood is a line (a wire, a wall top), not a plane.
    pub min_planarity: f64,
    /// Largest share of the neighbourhood's returns from pulses with more than one
    /// return: above it the point is vegetation.
    pub max_multi_return_share: f64,
    /// Cell of the region step, m.
    pub cell_m: f64,
    /// Regions smaller than this are dropped, m2.
    pub min_area_m2: f64,
    /// Smallest share of a region's cells whose eight neighbours are all in the region:
    /// a crown's leftovers are speckles and strands, a building has a core.
    pub min_core_share: f64,
}

impl Default for UnclassifiedParams {
    fn default() -> Self {
        UnclassifiedParams {
            ground: GroundFilterConfig {
                max_window_m: 65.0,
                ..GroundFilterConfig::default()
            },
            dtm_cell_m: 1.0,
            min_height_m: 2.5,
            low_height_m: Some(1.5),
            low_max_roughness_m: 0.08,
            low_max_multi_return_share: 0.1,
            radius_m: 1.25,
            min_neighbours: 6,
            max_roughness_m: 0.3,
            min_planarity: 0.1,
            max_multi_return_share: 0.5,
            cell_m: 1.0,
            min_area_m2: 10.0,
            min_core_share: 0.2,
        }
    }
}

/// What [`classify_buildings`] found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ClassifyReport {
    /// Points set to ground (class 2).
    pub ground: usize,
    /// Points higher than the height threshold above the DTM.
    pub candidates: usize,
    /// Candidates that passed the point test (a smooth plane, few multiple returns).
    pub planar: usize,
    /// Points set to building (class 6).
    pub building: usize,
    /// Points set to high vegetation (class 5).
    pub vegetation: usize,
    /// Regions kept as buildings.
    pub regions_kept: usize,
    /// Regions dropped as too small or without a core.
    pub regions_dropped: usize,
}

/// Why the classification could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ClassifyError {
    #[error("unclassified: {0}")]
    Parameter(String),
    #[error("unclassified: {0}")]
    Terrain(#[from] TerrainError),
}

/// Classifies an unclassified cloud (see the module doc): sets class 2 on the ground,
/// 6 on building returns and 5 on vegetation above the height threshold; the other
/// points keep their class. Points with a non-finite coordinate, and noise (classes
/// 7 and 18), are left alone. A cloud with fewer than three ground points has no
/// terrain to stand buildings on and gets no class 6.
///
/// # Errors
/// A parameter that is not a positive number, or a cloud so large that the ground
/// filter's or the DTM's grid would exceed their limits.
pub fn classify_buildings(
    points: &mut [LidarPoint],
    cfg: &UnclassifiedParams,
) -> Result<ClassifyReport, ClassifyError> {
    check(cfg)?;
    let mut report = ClassifyReport {
        ground: classify_ground(points, &cfg.ground)?,
        ..ClassifyReport::default()
    };
    let Some(height) = heights_above_ground(points, cfg.dtm_cell_m)? else {
        return Ok(report);
    };
    let candidates: Vec<usize> = (0..points.len())
        .filter(|&i| height[i] > cfg.low_height_m.unwrap_or(cfg.min_height_m) && usable(&points[i]))
        .collect();
    report.candidates = candidates.len();
    let planar = point_test(points, &candidates, &height, cfg);
    report.planar = planar.iter().filter(|&&p| p).count();

    // Candidates and those that passed, per cell.
    let mut cells: FxHashMap<Cell, (u32, u32)> = FxHashMap::default();
    for (&i, &ok) in candidates.iter().zip(&planar) {
        let e = cells
            .entry(cell_of(points[i].x, points[i].y, cfg.cell_m))
            .or_default();
        e.0 += 1;
        e.1 += u32::from(ok);
    }
    let roof: FxHashSet<Cell> = cells
        .iter()
        .filter(|(_, &(n, ok))| 2 * ok > n)
        .map(|(&c, _)| c)
        .collect();
    let roof = fill_ridges(&roof, &cells);
    let (kept, k, d) = kept_regions(&roof, cfg);
    report.regions_kept = k;
    report.regions_dropped = d;

    for (&i, &ok) in candidates.iter().zip(&planar) {
        let p = &mut points[i];
        if kept.contains(&cell_of(p.x, p.y, cfg.cell_m)) {
            p.class = class::BUILDING;
            report.building += 1;
        } else if !ok {
            p.class = class::HIGH_VEGETATION;
            report.vegetation += 1;
        }
    }
    Ok(report)
}

fn check(cfg: &UnclassifiedParams) -> Result<(), ClassifyError> {
    for (name, v) in [
        ("dtm_cell_m", cfg.dtm_cell_m),
        ("radius_m", cfg.radius_m),
        ("max_roughness_m", cfg.max_roughness_m),
        ("low_max_roughness_m", cfg.low_max_roughness_m),
        ("cell_m", cfg.cell_m),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(ClassifyError::Parameter(format!(
                "{name} = {v}: it must be a positive number"
            )));
        }
    }
    for (name, v) in [
        ("min_height_m", cfg.min_height_m),
        ("min_planarity", cfg.min_planarity),
        ("max_multi_return_share", cfg.max_multi_return_share),
        ("low_max_multi_return_share", cfg.low_max_multi_return_share),
        ("low_height_m", cfg.low_height_m.unwrap_or(0.0)),
        ("min_area_m2", cfg.min_area_m2),
        ("min_core_share", cfg.min_core_share),
    ] {
        if !v.is_finite() {
            return Err(ClassifyError::Parameter(format!(
                "{name} = {v}: it must be a number"
            )));
        }
    }
    Ok(())
}

fn usable(p: &LidarPoint) -> bool {
    p.x.is_finite()
        && p.y.is_finite()
        && p.z.is_finite()
        && p.class != class::LOW_NOISE
        && p.class != class::HIGH_NOISE
}

/// Each point's height above the DTM of the ground points (NaN where unknown); `None`
/// when the ground points span no triangle.
fn heights_above_ground(
    points: &[LidarPoint],
    cell_m: f64,
) -> Result<Option<Vec<f64>>, ClassifyError> {
    let ext = Extent::around(points.iter().filter(|p| usable(p)).map(|p| (p.x, p.y)));
    let Some(extent) = ext else {
        return Ok(None);
    };
    let opts = DtmOptions {
        extent: Some(extent),
        outside_hull: OutsideHull::Extend,
    };
    let dtm = match dtm_from_points(points, cell_m, &opts) {
        Ok(d) => d,
        // Too few or collinear ground points: no terrain to measure heights from.
        Err(TerrainError::Triangulation(_)) => return Ok(None),
        Err(e) => return Err(e.into()),
    };
    Ok(Some(
        points
            .par_iter()
            .map(|p| {
                let col = ((p.x - dtm.origin_x) / dtm.cell_x).floor();
                let row = ((dtm.origin_y - p.y) / dtm.cell_y).floor();
                if !(col >= 0.0 && row >= 0.0) {
                    return f64::NAN;
                }
                dtm.get(col as usize, row as usize)
                    .map_or(f64::NAN, |g| p.z - g)
            })
            .collect(),
    ))
}

/// Whether each candidate's neighbourhood is a smooth plane with few multiple returns.
fn point_test(
    points: &[LidarPoint],
    candidates: &[usize],
    height: &[f64],
    cfg: &UnclassifiedParams,
) -> Vec<bool> {
    let r = cfg.radius_m;
    let mut grid: FxHashMap<Cell, Vec<usize>> = FxHashMap::default();
    for &i in candidates {
        grid.entry(cell_of(points[i].x, points[i].y, r))
            .or_default()
            .push(i);
    }
    candidates
        .par_iter()
        .map(|&i| {
            let p = &points[i];
            let (ci, cj) = cell_of(p.x, p.y, r);
            let mut n = 0usize;
            let mut multi = 0usize;
            let mut sum = Vector3::zeros();
            let mut neighbours: Vec<Vector3<f64>> = Vec::new();
            for di in -1..=1 {
                for dj in -1..=1 {
                    let Some(v) = grid.get(&(ci + di, cj + dj)) else {
                        continue;
                    };
                    for &k in v {
                        let q = &points[k];
                        // Relative to the point, for well-conditioned sums.
                        let d = Vector3::new(q.x - p.x, q.y - p.y, q.z - p.z);
                        if d.norm_squared() <= r * r {
                            n += 1;
                            multi += usize::from(q.number_of_returns > 1);
                            sum += d;
                            neighbours.push(d);
                        }
                    }
                }
            }
            if n < cfg.min_neighbours.max(3) {
                return false;
            }
            let low = height[i] <= cfg.min_height_m;
            let (max_multi, max_rough) = if low {
                (cfg.low_max_multi_return_share, cfg.low_max_roughness_m)
            } else {
                (cfg.max_multi_return_share, cfg.max_roughness_m)
            };
            if multi as f64 > max_multi * n as f64 {
                return false;
            }
            let mean = sum / n as f64;
            let mut cov = Matrix3::zeros();
            for d in &neighbours {
                let e = d - mean;
                cov += e * e.transpose();
            }
            cov /= n as f64;
            let mut ev: Vec<f64> = SymmetricEigen::new(cov)
                .eigenvalues
                .iter()
                .copied()
                .collect();
            ev.sort_by(f64::total_cmp);
            let (l3, l2, l1) = (ev[0].max(0.0), ev[1].max(0.0), ev[2].max(0.0));
            l3.sqrt() <= max_rough && l2 >= cfg.min_planarity * l1
        })
        .collect()
}

/// `roof` with the candidate cells that lie between two roof cells at most two cells
/// apart along a row, a column or a diagonal: a ridge, or a roof's rough strip.
fn fill_ridges(roof: &FxHashSet<Cell>, cells: &FxHashMap<Cell, (u32, u32)>) -> FxHashSet<Cell> {
    let is_roof = |c: Cell| roof.contains(&c);
    let mut out = roof.clone();
    for &(i, j) in cells.keys() {
        if is_roof((i, j)) {
            continue;
        }
        let between = [(1, 0), (0, 1), (1, 1), (1, -1)].iter().any(|&(di, dj)| {
            let side = |s: i64| (1..=2).any(|k| is_roof((i + s * k * di, j + s * k * dj)));
            side(1) && side(-1)
        });
        if between {
            out.insert((i, j));
        }
    }
    out
}

/// The cells of the regions of `roof` that are large and compact enough, and how many
/// regions were kept and dropped.
fn kept_regions(
    roof: &FxHashSet<Cell>,
    cfg: &UnclassifiedParams,
) -> (FxHashSet<Cell>, usize, usize) {
    let mut cells: Vec<Cell> = roof.iter().copied().collect();
    cells.sort_unstable();
    let number: FxHashMap<Cell, usize> = cells.iter().enumerate().map(|(k, &c)| (c, k)).collect();
    let mut uf = UnionFind::new(cells.len());
    for (k, &(i, j)) in cells.iter().enumerate() {
        for n in [(i + 1, j), (i, j + 1), (i + 1, j + 1), (i + 1, j - 1)] {
            if let Some(&m) = number.get(&n) {
                uf.union(k, m);
            }
        }
    }
    // Per root: cells, and core cells (all eight neighbours roof, so in the region).
    let mut stats: FxHashMap<usize, (usize, usize)> = FxHashMap::default();
    for (k, &(i, j)) in cells.iter().enumerate() {
        let core = (-1..=1).all(|di| (-1..=1).all(|dj| roof.contains(&(i + di, j + dj))));
        let e = stats.entry(uf.find(k)).or_default();
        e.0 += 1;
        e.1 += usize::from(core);
    }
    let a = cfg.cell_m * cfg.cell_m;
    let keep: FxHashSet<usize> = stats
        .iter()
        .filter(|(_, &(n, core))| {
            n as f64 * a >= cfg.min_area_m2 && core as f64 >= cfg.min_core_share * n as f64
        })
        .map(|(&r, _)| r)
        .collect();
    let kept = cells
        .iter()
        .enumerate()
        .filter(|&(k, _)| keep.contains(&uf.find(k)))
        .map(|(_, &c)| c)
        .collect();
    (kept, keep.len(), stats.len() - keep.len())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn point(x: f64, y: f64, z: f64, nr: u8) -> LidarPoint {
        LidarPoint {
            x,
            y,
            z,
            class: class::UNCLASSIFIED,
            return_number: 1,
            number_of_returns: nr,
        }
    }

    /// Flat ground over 60 x 60 m at 10 pts/m2 with 3 cm noise; where `roof` says so
    /// the return is on a roof at that height instead.
    fn ground(rng: &mut ChaCha8Rng, roof: impl Fn(f64, f64) -> Option<f64>) -> Vec<LidarPoint> {
        (0..36_000)
            .map(|_| {
                let x = rng.random_range(0.0..60.0);
                let y = rng.random_range(0.0..60.0);
                let z = roof(x, y).unwrap_or(0.0) + rng.random_range(-0.03..0.03);
                point(x, y, z, 1)
            })
            .collect()
    }

    /// A tree: returns scattered through a sphere of radius 3 m centred 7 m up at
    /// (x, y), most of them from pulses of several returns.
    fn tree(rng: &mut ChaCha8Rng, x: f64, y: f64, out: &mut Vec<LidarPoint>) {
        let mut n = 0;
        while n < 1500 {
            let d = [
                rng.random_range(-3.0..3.0),
                rng.random_range(-3.0..3.0),
                rng.random_range(-3.0..3.0),
            ];
            if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] > 9.0 {
                continue;
            }
            let nr = if rng.random_bool(0.7) { 2 } else { 1 };
            out.push(point(x + d[0], y + d[1], 7.0 + d[2], nr));
            n += 1;
        }
    }

    #[test]
    fn box_building_is_kept_and_tree_is_not() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let in_box = |x: f64, y: f64| (10.0..25.0).contains(&x) && (10.0..22.0).contains(&y);
        let mut pts = ground(&mut rng, |x, y| in_box(x, y).then_some(6.0));
        let tree_start = pts.len();
        tree(&mut rng, 45.0, 40.0, &mut pts);
        let report = classify_buildings(&mut pts, &UnclassifiedParams::default()).unwrap();
        let roof: Vec<&LidarPoint> = pts[..tree_start]
            .iter()
            .filter(|p| in_box(p.x, p.y))
            .collect();
        let roof6 = roof.iter().filter(|p| p.class == class::BUILDING).count();
        assert!(
            roof6 as f64 > 0.98 * roof.len() as f64,
            "{roof6} of {} roof points are building: {report:?}",
            roof.len()
        );
        let tree6 = pts[tree_start..]
            .iter()
            .filter(|p| p.class == class::BUILDING)
            .count();
        assert!(tree6 < 30, "{tree6} of 1500 tree points are building");
        let off_roof6 = pts[..tree_start]
            .iter()
            .filter(|p| !in_box(p.x, p.y) && p.class == class::BUILDING)
            .count();
        assert_eq!(off_roof6, 0, "ground points taken for building");
        assert!(report.vegetation > 1000, "{report:?}");
        assert_eq!(report.regions_kept, 1, "{report:?}");
    }

    #[test]
    fn pitched_roof_stays_one_region() {
        // A 45 degree gable roof, ridge along x at y = 16: rough along the ridge at the
        // neighbourhood's scale, which the ridge fill bridges.
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let gable = |x: f64, y: f64| {
            ((10.0..30.0).contains(&x) && (10.0..22.0).contains(&y))
                .then(|| 5.0 + 6.0 - (y - 16.0).abs())
        };
        let mut pts = ground(&mut rng, gable);
        let report = classify_buildings(&mut pts, &UnclassifiedParams::default()).unwrap();
        assert_eq!(report.regions_kept, 1, "{report:?}");
        let ridge: Vec<&LidarPoint> = pts
            .iter()
            .filter(|p| (12.0..28.0).contains(&p.x) && (p.y - 16.0).abs() < 0.5)
            .collect();
        let ridge6 = ridge.iter().filter(|p| p.class == class::BUILDING).count();
        assert!(
            ridge6 as f64 > 0.95 * ridge.len() as f64,
            "{ridge6} of {} ridge points",
            ridge.len()
        );
    }

    #[test]
    fn cloud_without_objects_has_no_buildings() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut pts = ground(&mut rng, |_, _| None);
        let report = classify_buildings(&mut pts, &UnclassifiedParams::default()).unwrap();
        assert_eq!(report.building, 0, "{report:?}");
        assert!(pts.iter().all(|p| p.class != class::BUILDING));
        assert!(report.ground > 35_000, "{report:?}");
    }

    #[test]
    fn degenerate_inputs_do_not_panic() {
        let cfg = UnclassifiedParams::default();
        assert_eq!(
            classify_buildings(&mut [], &cfg),
            Ok(ClassifyReport::default())
        );
        let mut nan = vec![
            point(f64::NAN, 0.0, 0.0, 1),
            point(0.0, f64::INFINITY, 1.0, 1),
            point(1.0, 1.0, f64::NAN, 1),
        ];
        let r = classify_buildings(&mut nan, &cfg).unwrap();
        assert_eq!(r.building, 0);
        assert!(nan.iter().all(|p| p.class == class::UNCLASSIFIED));
        // Two ground points span no triangle: no terrain, no buildings.
        let mut two = vec![point(0.0, 0.0, 0.0, 1), point(1.0, 0.0, 9.0, 1)];
        assert_eq!(
            classify_buildings(&mut two, &cfg).map(|r| r.building),
            Ok(0)
        );
        let bad = UnclassifiedParams {
            radius_m: f64::NAN,
            ..UnclassifiedParams::default()
        };
        assert!(matches!(
            classify_buildings(&mut two, &bad),
            Err(ClassifyError::Parameter(_))
        ));
    }
}
