//! [`GroundFromPoints`]: the ground of one building from the ground-class points around
//! its footprint, for areas without a DTM.
//!
//! Two forms:
//! - **flat** ([`GroundFromPoints::percentile`]): one height, the `percentile`-th
//!   percentile (default the 10th, linear between ranks) of the z of ground points within
//!   `radius_m` (default 10 m) of the footprint. A low percentile rather than the minimum
//!   resists low outliers (pits, multipath), and rather than the median it keeps the base
//!   at or below the lowest adjoining ground on a slope, so walls do not float.
//! - **TIN** ([`GroundFromPoints::tin`]): the same points triangulated and rasterised to
//!   a small grid around the footprint (cells outside the points' hull extended from
//!   their neighbours) and sampled as a [`DtmMosaic`], so bases follow slopes.

use geo::{Distance, Euclidean, Point, Polygon};

use super::mosaic::DtmMosaic;
use super::tin::{dtm_from_points, DtmOptions, Extent, OutsideHull};
use super::TerrainError;
use crate::geom::{class, Ground, LidarPoint};

/// Which points count and how the flat height is taken.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundPointsConfig {
    /// Ground points within this distance of the footprint (inside counts as 0), m.
    pub radius_m: f64,
    /// Percentile of their z for the flat ground, 0-100.
    pub percentile: f64,
    /// Fewer ground points than this is an error (the caller falls back or fails).
    pub min_points: usize,
    /// Cell size of the TIN variant's grid, m.
    pub cell_m: f64,
}

impl Default for GroundPointsConfig {
    fn default() -> Self {
        GroundPointsConfig {
            radius_m: 10.0,
            percentile: 10.0,
            min_points: 5,
            cell_m: 0.5,
        }
    }
}

/// The ground of one footprint, derived from ground-class points.
#[derive(Debug, Clone, PartialEq)]
pub enum GroundFromPoints {
    /// Level ground at the percentile height.
    Flat { height: f64, points_used: usize },
    /// A TIN of the points, rasterised.
    Tin {
        mosaic: DtmMosaic,
        points_used: usize,
    },
}

impl GroundFromPoints {
    /// Flat ground at the configured percentile of ground points near `footprint`.
    ///
    /// # Errors
    /// Fewer than `min_points` ground points within `radius_m`, or a percentile outside
    /// 0-100.
    pub fn percentile(
        points: &[LidarPoint],
        footprint: &Polygon<f64>,
        cfg: &GroundPointsConfig,
    ) -> Result<GroundFromPoints, TerrainError> {
        if !(0.0..=100.0).contains(&cfg.percentile) {
            return Err(TerrainError::Parameter(format!(
                "percentile {} must be within 0-100",
                cfg.percentile
            )));
        }
        let near = near_ground(points, footprint, cfg)?;
        let mut z: Vec<f64> = near.iter().map(|p| p.z).collect();
        z.sort_by(f64::total_cmp);
        let rank = cfg.percentile / 100.0 * (z.len() - 1) as f64;
        let (lo, frac) = (rank.floor() as usize, rank - rank.floor());
        let zl = z.get(lo).copied().unwrap_or(f64::NAN);
        let zh = z.get(lo + 1).copied().unwrap_or(zl);
        Ok(GroundFromPoints::Flat {
            height: zl + frac * (zh - zl),
            points_used: z.len(),
        })
    }

    /// Ground following the TIN of ground points near `footprint`, on a grid of
    /// `cfg.cell_m` covering the footprint plus `radius_m`.
    ///
    /// # Errors
    /// Fewer than `min_points` (or collinear) ground points within `radius_m`.
    pub fn tin(
        points: &[LidarPoint],
        footprint: &Polygon<f64>,
        cfg: &GroundPointsConfig,
    ) -> Result<GroundFromPoints, TerrainError> {
        let near = near_ground(points, footprint, cfg)?;
        let ext = bbox(footprint).ok_or_else(|| {
            TerrainError::Parameter("footprint has no finite vertices".to_string())
        })?;
        let extent = Extent {
            min_x: ext.min_x - cfg.radius_m,
            min_y: ext.min_y - cfg.radius_m,
            max_x: ext.max_x + cfg.radius_m,
            max_y: ext.max_y + cfg.radius_m,
        };
        let opts = DtmOptions {
            extent: Some(extent),
            outside_hull: OutsideHull::Extend,
        };
        let grid = dtm_from_points(&near, cfg.cell_m, &opts)?;
        Ok(GroundFromPoints::Tin {
            mosaic: DtmMosaic::new(vec![grid])?,
            points_used: near.len(),
        })
    }

    /// How many ground points went into it.
    pub fn points_used(&self) -> usize {
        match self {
            GroundFromPoints::Flat { points_used, .. }
            | GroundFromPoints::Tin { points_used, .. } => *points_used,
        }
    }
}

impl Ground for GroundFromPoints {
    fn height(&self, x: f64, y: f64) -> f64 {
        match self {
            GroundFromPoints::Flat { height, .. } => *height,
            GroundFromPoints::Tin { mosaic, .. } => mosaic.height(x, y),
        }
    }

    fn crossings(&self, a: [f64; 2], b: [f64; 2]) -> Vec<f64> {
        match self {
            GroundFromPoints::Flat { .. } => Vec::new(),
            GroundFromPoints::Tin { mosaic, .. } => mosaic.crossings(a, b),
        }
    }
}

fn bbox(footprint: &Polygon<f64>) -> Option<Extent> {
    Extent::around(
        footprint
            .exterior()
            .coords()
            .filter(|c| c.x.is_finite() && c.y.is_finite())
            .map(|c| (c.x, c.y)),
    )
}

/// Ground-class points within `radius_m` of the footprint.
fn near_ground(
    points: &[LidarPoint],
    footprint: &Polygon<f64>,
    cfg: &GroundPointsConfig,
) -> Result<Vec<LidarPoint>, TerrainError> {
    let r = cfg.radius_m;
    let near: Vec<LidarPoint> = match bbox(footprint) {
        Some(b) => points
            .iter()
            .filter(|p| p.class == class::GROUND && p.z.is_finite())
            .filter(|p| {
                p.x >= b.min_x - r && p.x <= b.max_x + r && p.y >= b.min_y - r && p.y <= b.max_y + r
            })
            .filter(|p| Euclidean.distance(&Point::new(p.x, p.y), footprint) <= r)
            .copied()
            .collect(),
        None => Vec::new(),
    };
    if near.len() < cfg.min_points.max(1) {
        return Err(TerrainError::TooFewGroundPoints {
            found: near.len(),
            needed: cfg.min_points.max(1),
            radius_m: r,
        });
    }
    Ok(near)
}

#[cfg(test)]
mod tests {
    use super::*;
    use geo::polygon;

    fn pt(x: f64, y: f64, z: f64, class: u8) -> LidarPoint {
        LidarPoint {
            x,
            y,
            z,
            class,
            return_number: 1,
            number_of_returns: 1,
        }
    }

    fn square() -> Polygon<f64> {
        polygon![(x: 0.0, y: 0.0), (x: 10.0, y: 0.0), (x: 10.0, y: 10.0), (x: 0.0, y: 10.0)]
    }

    #[test]
    fn percentile_takes_the_tenth_percentile_of_nearby_ground_points() {
        // 101 ground points at z = 0.00..1.00 around the footprint, plus far and non-ground ones.
        let mut pts: Vec<LidarPoint> = (0..=100)
            .map(|i| pt(-5.0 + 0.2 * i as f64, -3.0, i as f64 / 100.0, class::GROUND))
            .collect();
        pts.push(pt(50.0, 50.0, -20.0, class::GROUND));
        pts.push(pt(5.0, 5.0, -20.0, class::BUILDING));
        let g =
            GroundFromPoints::percentile(&pts, &square(), &GroundPointsConfig::default()).unwrap();
        assert_eq!(g.points_used(), 101);
        assert!(
            (g.height(3.0, 4.0) - 0.10).abs() < 1e-12,
            "{}",
            g.height(3.0, 4.0)
        );
        assert!(g.crossings([0.0, 0.0], [10.0, 10.0]).is_empty());
    }

    #[test]
    fn percentile_without_enough_ground_points_is_an_error() {
        let pts = vec![
            pt(1.0, 1.0, 0.0, class::GROUND),
            pt(30.0, 1.0, 0.0, class::GROUND),
        ];
        let e = GroundFromPoints::percentile(&pts, &square(), &GroundPointsConfig::default())
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "ground points: 1 ground points within 10 m of the footprint, need 5"
        );
    }

    #[test]
    fn tin_follows_a_slope_under_the_footprint() {
        let slope = |x: f64, y: f64| 5.0 + 0.2 * x + 0.1 * y;
        let mut pts = Vec::new();
        for i in -10..=20 {
            for j in -10..=20 {
                let (x, y) = (i as f64, j as f64);
                // No ground under the building itself.
                if !(0.0..=10.0).contains(&x) || !(0.0..=10.0).contains(&y) {
                    pts.push(pt(x, y, slope(x, y), class::GROUND));
                }
            }
        }
        let g = GroundFromPoints::tin(&pts, &square(), &GroundPointsConfig::default()).unwrap();
        for (x, y) in [(0.0, 0.0), (10.0, 10.0), (5.0, 5.0), (2.3, 8.9)] {
            assert!(
                (g.height(x, y) - slope(x, y)).abs() < 1e-6,
                "({x}, {y}): {}",
                g.height(x, y)
            );
        }
        // On a plane the straight edge is the surface: no vertex between the corners.
        assert!(g.crossings([0.0, 0.0], [10.0, 0.0]).is_empty());
    }
}
