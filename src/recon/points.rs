//! Point selection (stage 1): which LiDAR returns are roof evidence.
//!
//! A classified cloud keeps building (6) and unclassified (1) returns; unclassified ones
//! only above `min_height_m` over the ground, which drops cars, hedges and the ground
//! the classifier left unlabelled. A cloud without any building or ground class is
//! filtered by height above ground and by return numbers (only single and last
//! returns: canopy gives first and intermediate returns); trees that survive are not
//! planar and the plane stage ignores them. Clouds denser than `thin_above_density`
//! are thinned on a grid, keeping the first point per cell (input order), so the
//! result does not depend on anything but the input.
//!
//! Ground evidence ([`ground_evidence`]) is kept apart: under a roof the scanner sees
//! no ground, so ground returns inside the footprint say that a part of it is open
//! (a yard, a passage). In a classified cloud these are the ground class (2); in an
//! unclassified one, the last returns within `min_height_m` of the terrain. They are
//! thinned like the roof evidence and only feed the selection's "no roof" label.

use std::collections::BTreeMap;

use geo::{Contains, Coord, MultiPolygon};

use crate::geom::{class, LidarPoint};

/// Settings of the selection (made from [`super::Params`] by `from_params` in
/// `recon/mod.rs`).
#[derive(Debug, Clone, Copy)]
pub struct PointsConfig {
    /// Unclassified returns count as roof only this far above the ground, m.
    pub min_height_m: f64,
    /// Clouds denser than this are thinned to it, points per m2.
    pub thin_above_density: f64,
    /// At most about this many points: larger buildings are thinned further, points.
    pub max_points: usize,
}

/// The evidence of stage 1, in local coordinates (metres; world = local + origin).
#[derive(Debug, Clone)]
pub struct Evidence {
    /// Roof evidence, thinned: inside the footprint and in the crop's buffer.
    pub roof: Vec<[f64; 3]>,
    /// The roof evidence inside the footprint.
    pub inside: Vec<[f64; 3]>,
    /// Ground evidence inside the footprint, thinned like the roof evidence.
    pub ground: Vec<[f64; 3]>,
    /// Roof returns inside the footprint before thinning.
    pub count_inside: usize,
    /// `count_inside` per m2 of footprint.
    pub density: f64,
    /// [`Self::inside`] per m2 of footprint (at least 1e-6): the density the
    /// point-count thresholds of the later stages scale with.
    pub roof_density: f64,
    /// Roof and ground evidence inside the footprint per m2 of footprint.
    pub return_density: f64,
}

/// Stage 1: the roof and ground evidence of `points` (world coordinates) for a
/// footprint of `area_m2` given in local coordinates (world minus `origin`);
/// `height_above` gives the height over the ground of a point. Both are thinned to
/// `thin_above_density`, or further to keep about `max_points`. `None` when no roof
/// evidence lies inside the footprint.
pub fn gather(
    points: &[LidarPoint],
    footprint: &MultiPolygon<f64>,
    origin: [f64; 2],
    area_m2: f64,
    height_above: impl Fn(&LidarPoint) -> f64,
    cfg: &PointsConfig,
) -> Option<Evidence> {
    let in_footprint = |i: usize| {
        let p = &points[i];
        footprint.contains(&Coord {
            x: p.x - origin[0],
            y: p.y - origin[1],
        })
    };
    let local = |&i: &usize| {
        let p = &points[i];
        [p.x - origin[0], p.y - origin[1], p.z]
    };
    let ids = select(points, cfg, &height_above);
    let count_inside = ids.iter().filter(|&&i| in_footprint(i)).count();
    if count_inside == 0 {
        return None;
    }
    let density = count_inside as f64 / area_m2;
    let thin_to = cfg.thin_above_density.min(cfg.max_points as f64 / area_m2);
    let roof: Vec<[f64; 3]> = thin(points, ids, density, thin_to)
        .iter()
        .map(local)
        .collect();
    let inside: Vec<[f64; 3]> = roof
        .iter()
        .copied()
        .filter(|p| footprint.contains(&Coord { x: p[0], y: p[1] }))
        .collect();
    let roof_density = (inside.len() as f64 / area_m2).max(1e-6);
    let ground_ids: Vec<usize> = ground_evidence(points, cfg, &height_above)
        .into_iter()
        .filter(|&i| in_footprint(i))
        .collect();
    let ground_density = ground_ids.len() as f64 / area_m2;
    let ground: Vec<[f64; 3]> = thin(points, ground_ids, ground_density, thin_to)
        .iter()
        .map(local)
        .collect();
    let return_density = (inside.len() + ground.len()) as f64 / area_m2;
    Some(Evidence {
        roof,
        inside,
        ground,
        count_inside,
        density,
        roof_density,
        return_density,
    })
}

/// Whether the cloud carries a classification at all.
pub fn is_classified(points: &[LidarPoint]) -> bool {
    points
        .iter()
        .any(|p| p.class == class::BUILDING || p.class == class::GROUND)
}

/// Keeps roof evidence; `height_above` gives the height over the ground of a point.
pub fn select(
    points: &[LidarPoint],
    cfg: &PointsConfig,
    height_above: impl Fn(&LidarPoint) -> f64,
) -> Vec<usize> {
    let classified = is_classified(points);
    points
        .iter()
        .enumerate()
        .filter(|(_, p)| p.x.is_finite() && p.y.is_finite() && p.z.is_finite())
        .filter(|(_, p)| {
            if classified {
                match p.class {
                    class::BUILDING => true,
                    class::UNCLASSIFIED => height_above(p) > cfg.min_height_m,
                    _ => false,
                }
            } else {
                let last = p.number_of_returns <= 1 || p.return_number >= p.number_of_returns;
                let bad = matches!(p.class, class::LOW_NOISE | class::HIGH_NOISE | class::WATER);
                !bad && last && height_above(p) > cfg.min_height_m
            }
        })
        .map(|(i, _)| i)
        .collect()
}

/// Ground returns: class 2 in a classified cloud, else the single and last returns
/// (not noise or water) at most `min_height_m` above the ground. The complement of
/// [`select`]'s height test, so no return is both roof and ground evidence.
pub fn ground_evidence(
    points: &[LidarPoint],
    cfg: &PointsConfig,
    height_above: impl Fn(&LidarPoint) -> f64,
) -> Vec<usize> {
    let classified = is_classified(points);
    points
        .iter()
        .enumerate()
        .filter(|(_, p)| p.x.is_finite() && p.y.is_finite() && p.z.is_finite())
        .filter(|(_, p)| {
            if classified {
                p.class == class::GROUND
            } else {
                let last = p.number_of_returns <= 1 || p.return_number >= p.number_of_returns;
                let bad = matches!(p.class, class::LOW_NOISE | class::HIGH_NOISE | class::WATER);
                !bad && last && height_above(p) <= cfg.min_height_m
            }
        })
        .map(|(i, _)| i)
        .collect()
}

/// Thins `ids` to about `target` points per m2 (one per grid cell), or returns them
/// unchanged when `density <= threshold`.
pub fn thin(points: &[LidarPoint], ids: Vec<usize>, density: f64, threshold: f64) -> Vec<usize> {
    if density <= threshold || threshold <= 0.0 {
        return ids;
    }
    let cell = (1.0 / threshold).sqrt();
    let mut seen: BTreeMap<(i64, i64), ()> = BTreeMap::new();
    ids.into_iter()
        .filter(|&i| {
            let p = &points[i];
            let k = ((p.x / cell).floor() as i64, (p.y / cell).floor() as i64);
            seen.insert(k, ()).is_none()
        })
        .collect()
}

/// The `q`-quantile (0..1) of `v` by nearest rank; `v` need not be sorted.
pub fn quantile(v: &[f64], q: f64) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let i = ((q.clamp(0.0, 1.0) * (s.len() - 1) as f64).round() as usize).min(s.len() - 1);
    Some(s[i])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pt(class: u8, z: f64, r: u8, n: u8) -> LidarPoint {
        LidarPoint {
            x: 0.0,
            y: 0.0,
            z,
            class,
            return_number: r,
            number_of_returns: n,
        }
    }

    #[test]
    fn classified_cloud_keeps_building_and_high_unclassified() {
        let pts = [
            pt(6, 5.0, 1, 1),
            pt(2, 0.0, 1, 1),
            pt(5, 8.0, 1, 2),
            pt(1, 0.5, 1, 1),
            pt(1, 4.0, 1, 1),
            pt(7, 9.0, 1, 1),
        ];
        let cfg = PointsConfig {
            min_height_m: 1.0,
            thin_above_density: 20.0,
            max_points: 300_000,
        };
        assert_eq!(select(&pts, &cfg, |p| p.z), vec![0, 4]);
    }

    #[test]
    fn unclassified_cloud_drops_low_and_first_of_many_returns() {
        let pts = [
            pt(1, 5.0, 1, 1),
            pt(1, 6.0, 1, 3),
            pt(1, 4.0, 3, 3),
            pt(1, 0.3, 1, 1),
        ];
        let cfg = PointsConfig {
            min_height_m: 1.0,
            thin_above_density: 20.0,
            max_points: 300_000,
        };
        assert_eq!(select(&pts, &cfg, |p| p.z), vec![0, 2]);
        assert_eq!(ground_evidence(&pts, &cfg, |p| p.z), vec![3]);
    }

    #[test]
    fn classified_ground_evidence_is_the_ground_class_only() {
        let pts = [
            pt(6, 5.0, 1, 1),
            pt(2, 0.0, 1, 1),
            pt(1, 0.5, 1, 1),
            pt(2, 0.1, 2, 2),
        ];
        let cfg = PointsConfig {
            min_height_m: 1.0,
            thin_above_density: 20.0,
            max_points: 300_000,
        };
        assert_eq!(ground_evidence(&pts, &cfg, |p| p.z), vec![1, 3]);
    }

    #[test]
    fn gather_keeps_the_evidence_inside_in_local_coordinates_or_none() {
        use geo::{LineString, Polygon};
        let ring = vec![(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0), (0.0, 0.0)];
        let fp = MultiPolygon(vec![Polygon::new(LineString::from(ring), vec![])]);
        let at = |x: f64, y: f64, class: u8, z: f64| LidarPoint {
            x: x + 100.0,
            y: y + 200.0,
            ..pt(class, z, 1, 1)
        };
        // Two roof returns inside, one in the buffer, one ground return inside and one
        // outside.
        let pts = [
            at(1.0, 1.0, 6, 5.0),
            at(3.0, 3.0, 6, 6.0),
            at(4.25, 1.0, 6, 5.5),
            at(2.0, 2.0, 2, 0.0),
            at(4.25, 2.0, 2, 0.0),
        ];
        let cfg = PointsConfig {
            min_height_m: 1.0,
            thin_above_density: 20.0,
            max_points: 300_000,
        };
        let ev = gather(&pts, &fp, [100.0, 200.0], 16.0, |p| p.z, &cfg).expect("evidence");
        assert_eq!(
            ev.roof,
            vec![[1.0, 1.0, 5.0], [3.0, 3.0, 6.0], [4.25, 1.0, 5.5]]
        );
        assert_eq!(ev.inside, vec![[1.0, 1.0, 5.0], [3.0, 3.0, 6.0]]);
        assert_eq!(ev.ground, vec![[2.0, 2.0, 0.0]]);
        assert_eq!(ev.count_inside, 2);
        assert_eq!(ev.density, 2.0 / 16.0);
        assert_eq!(ev.return_density, 3.0 / 16.0);
        let outside = [at(4.25, 1.0, 6, 5.5), at(2.0, 2.0, 2, 0.0)];
        assert!(gather(&outside, &fp, [100.0, 200.0], 16.0, |p| p.z, &cfg).is_none());
    }
}
