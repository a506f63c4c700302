//! Planes grown over a small step (stage 2, after detection): two roofs a few
//! decimetres apart in height are within the region-growing distance of a plane
//! halfway between them, so region growing can take both as one plane that fits
//! neither (two flat wings 0.3 m apart become one roof 0.15 m off both).
//!
//! The test is the plane's own points: split by the sign of their residual, a plane
//! with only noise gives two interleaved halves (about half of the 2D neighbour links
//! join the two halves), a plane over a step gives two regions that touch only along
//! the step. Such a plane is replaced by the two halves' own fits when each half has
//! the support of a plane and their heights differ by more than their noise.

use super::planes::{Planes, RoofPlane};

/// Settings of the split test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneSplitConfig {
    /// Fewest points of each half.
    pub min_points: usize,
    /// At most this share of the neighbour links inside the plane join the halves.
    pub max_mixing: f64,
    /// The halves' mean heights differ by at least this many of their RMS residuals.
    pub min_separation: f64,
    /// Planes flatter than this are refitted horizontal, degrees.
    pub flat_slope_deg: f64,
}

impl PlaneSplitConfig {
    /// Halves need the support of a plane (`min_points`, as the plane stage has it);
    /// at most 20 % of the links may join them, and their heights must differ by three
    /// times their noise.
    pub fn from_params(params: &super::Params, min_points: usize) -> Self {
        PlaneSplitConfig {
            min_points,
            max_mixing: 0.2,
            min_separation: 3.0,
            flat_slope_deg: params.flat_slope_deg,
        }
    }
}

/// Splits every plane of `pl` that spans a step into its two halves (appended as new
/// planes), relabelling their points; returns how many planes were split.
pub fn split_stepped_planes(pts: &[[f64; 3]], pl: &mut Planes, cfg: &PlaneSplitConfig) -> usize {
    let mut split = 0;
    for l in 0..pl.planes.len() {
        let plane = pl.planes[l].clone();
        if plane.inliers.len() < 2 * cfg.min_points {
            continue;
        }
        let above: Vec<bool> = plane
            .inliers
            .iter()
            .map(|&i| pts[i][2] > plane.z(pts[i][0], pts[i][1]))
            .collect();
        let (mut hi, mut lo) = (Vec::new(), Vec::new());
        for (&i, &a) in plane.inliers.iter().zip(&above) {
            if a {
                hi.push(i);
            } else {
                lo.push(i);
            }
        }
        if hi.len() < cfg.min_points || lo.len() < cfg.min_points {
            continue;
        }
        // Side of each inlier: 1 above the plane, 2 below, 0 not in this plane.
        let mut side = vec![0u8; pts.len()];
        for (&i, &a) in plane.inliers.iter().zip(&above) {
            side[i] = if a { 1 } else { 2 };
        }
        let (mut links, mut across) = (0usize, 0usize);
        for &i in &plane.inliers {
            for &j in &pl.neighbours[i] {
                if side[j] != 0 {
                    links += 1;
                    if side[j] != side[i] {
                        across += 1;
                    }
                }
            }
        }
        if links == 0 || across as f64 > cfg.max_mixing * links as f64 {
            continue;
        }
        let (Some(p_hi), Some(p_lo)) = (fit(pts, &hi, cfg), fit(pts, &lo, cfg)) else {
            continue;
        };
        let rms = |p: &RoofPlane| {
            (p.inliers
                .iter()
                .map(|&i| (pts[i][2] - p.z(pts[i][0], pts[i][1])).powi(2))
                .sum::<f64>()
                / p.inliers.len() as f64)
                .sqrt()
        };
        // Heights compared where each half is: the gap between the two fits at
        // their centroids.
        let (ch, cl) = (centroid(pts, &hi), centroid(pts, &lo));
        let gap = ((p_hi.z(cl[0], cl[1]) - p_lo.z(cl[0], cl[1])).abs()
            + (p_hi.z(ch[0], ch[1]) - p_lo.z(ch[0], ch[1])).abs())
            / 2.0;
        let noise = rms(&p_hi).max(rms(&p_lo)).max(1e-3);
        if gap < cfg.min_separation * noise {
            continue;
        }
        let new_id = pl.planes.len();
        for &i in &lo {
            pl.label[i] = new_id;
        }
        pl.planes[l] = p_hi;
        pl.planes.push(p_lo);
        split += 1;
    }
    split
}

fn centroid(pts: &[[f64; 3]], ids: &[usize]) -> [f64; 2] {
    let n = ids.len().max(1) as f64;
    [
        ids.iter().map(|&i| pts[i][0]).sum::<f64>() / n,
        ids.iter().map(|&i| pts[i][1]).sum::<f64>() / n,
    ]
}

/// Least-squares plane `z = a + b x + c y` through `ids` (horizontal when flatter
/// than `flat_slope_deg`), centred on their centroid.
fn fit(pts: &[[f64; 3]], ids: &[usize], cfg: &PlaneSplitConfig) -> Option<RoofPlane> {
    use nalgebra::{Matrix3, Vector3};
    let n = ids.len() as f64;
    let c = {
        let [x, y] = centroid(pts, ids);
        let z = ids.iter().map(|&i| pts[i][2]).sum::<f64>() / n;
        [x, y, z]
    };
    let mut m = Matrix3::zeros();
    let mut r = Vector3::zeros();
    for &i in ids {
        let v = Vector3::new(1.0, pts[i][0] - c[0], pts[i][1] - c[1]);
        m += v * v.transpose();
        r += v * (pts[i][2] - c[2]);
    }
    let s = m.lu().solve(&r)?;
    let mut p = RoofPlane {
        c: [c[0], c[1], c[2] + s[0]],
        g: [s[1], s[2]],
        inliers: ids.to_vec(),
    };
    if p.slope_deg() < cfg.flat_slope_deg {
        p.g = [0.0, 0.0];
        p.c[2] = c[2];
    }
    Some(p)
}
