//! The footprint's dominant directions and snapping to them: the reference the plane
//! stage regularizes sloped planes to and the line stage turns step edges to, so that
//! ridges and steps come out parallel (or square) to the walls.
//!
//! Angles are radians. A direction stands for itself and its three right angles, so
//! directions lie in `[0, pi/2)`. Called by [`super::planes`], [`super::lines`] and
//! `reconstruct`; depends on nothing else in `recon`.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use geo::MultiPolygon;

/// Dominant directions of the footprint edges (radians, in `[0, pi/2)`), strongest
/// first: at most two, the second only when it carries a fifth of the edge length.
///
/// Edge lengths are binned per degree (mod 90); the best 7-degree window wins and is
/// refined to the length-weighted mean of the edges within 5 degrees of it.
///
/// ```
/// use geo::{LineString, MultiPolygon, Polygon};
/// use tetto::recon::directions::dominant_directions;
///
/// // A 10 x 4 m rectangle turned by 30 degrees.
/// let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
/// let ring: Vec<(f64, f64)> = [(0.0, 0.0), (10.0, 0.0), (10.0, 4.0), (0.0, 4.0), (0.0, 0.0)]
///     .iter()
///     .map(|&(x, y)| (c * x - s * y, s * x + c * y))
///     .collect();
/// let fp = MultiPolygon(vec![Polygon::new(LineString::from(ring), vec![])]);
/// let dirs = dominant_directions(&fp);
/// assert_eq!(dirs.len(), 1);
/// assert!((dirs[0].to_degrees() - 30.0).abs() < 1e-9);
/// ```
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
                let a = dy.atan2(dx).rem_euclid(FRAC_PI_2);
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
            let q = FRAC_PI_2;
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
        out.push(dir.rem_euclid(FRAC_PI_2));
        for k in 0..21 {
            taken[(b + 90 + k - 10) % 90] = true;
        }
    }
    out
}

/// The footprint direction (or one of its right angles) closest to `theta`, when it
/// is within `snap` radians; all angles in radians.
pub fn snap_angle(theta: f64, directions: &[f64], snap: f64) -> Option<f64> {
    let mut best: Option<(f64, f64)> = None;
    for &d in directions {
        for k in 0..4 {
            let cand = d + k as f64 * FRAC_PI_2;
            let mut diff = (theta - cand).rem_euclid(TAU);
            if diff > PI {
                diff -= TAU;
            }
            if diff.abs() < snap && best.is_none_or(|(b, _)| diff.abs() < b) {
                best = Some((diff.abs(), cand));
            }
        }
    }
    best.map(|(_, c)| c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use geo::{LineString, Polygon};

    /// Angle between two directions modulo a right angle, radians.
    fn off_axis(a: f64, b: f64) -> f64 {
        let d = (a - b).rem_euclid(FRAC_PI_2);
        d.min(FRAC_PI_2 - d)
    }

    fn footprint(ring: &[(f64, f64)]) -> MultiPolygon<f64> {
        MultiPolygon(vec![Polygon::new(LineString::from(ring.to_vec()), vec![])])
    }

    #[test]
    fn an_l_shape_has_one_direction_for_all_its_right_angles() {
        let fp = footprint(&[
            (0.0, 0.0),
            (12.0, 0.0),
            (12.0, 5.0),
            (5.0, 5.0),
            (5.0, 10.0),
            (0.0, 10.0),
            (0.0, 0.0),
        ]);
        let dirs = dominant_directions(&fp);
        assert_eq!(dirs.len(), 1, "{dirs:?}");
        assert!(off_axis(dirs[0], 0.0) < 1e-9, "{dirs:?}");
    }

    #[test]
    fn a_long_skewed_edge_is_a_second_direction() {
        // A trapezoid: three edges on the axes, the fourth (about 11 m) at 25 degrees
        // off them.
        let end = (10.0, 4.0 + 10.0 * 25f64.to_radians().tan());
        let fp = footprint(&[(0.0, 0.0), (0.0, 4.0), end, (10.0, 0.0), (0.0, 0.0)]);
        let dirs = dominant_directions(&fp);
        assert_eq!(dirs.len(), 2, "{dirs:?}");
        assert!(off_axis(dirs[0], 0.0) < 1e-9, "{dirs:?}");
        assert!(off_axis(dirs[1], 25f64.to_radians()) < 1e-9, "{dirs:?}");
    }

    #[test]
    fn angles_snap_to_the_nearest_right_angle_of_a_direction_within_reach() {
        let d = [10f64.to_radians()];
        let snap = 5f64.to_radians();
        let got = snap_angle(98f64.to_radians(), &d, snap).expect("within 5 degrees");
        assert!(
            (got.to_degrees() - 100.0).abs() < 1e-9,
            "{}",
            got.to_degrees()
        );
        let got = snap_angle(-168f64.to_radians(), &d, snap).expect("within 5 degrees");
        assert!(
            (got.to_degrees() - 190.0).abs() < 1e-9,
            "{}",
            got.to_degrees()
        );
        assert_eq!(snap_angle(30f64.to_radians(), &d, snap), None);
        assert_eq!(snap_angle(0.0, &[], snap), None);
    }
}
