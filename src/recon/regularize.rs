//! Plane regularization as one quadratic program (stage 2, [`Regularization::Qp`]),
//! the MEDUSA form of what [`super::planes`] otherwise does plane by plane
//! ([`Regularization::Snap`]).
//!
//! Each sloped plane is written about its inliers' centroid `c`,
//! `z = h + g . (x - c)`, with three variables: the gradient `g` and the height `h` at
//! `c`. The objective is the sum over the planes of the squared residuals of their
//! inliers, as the change from each plane's own fit in the metric of its normal
//! equations (a 3 x 3 positive semi-definite block per plane), plus a weak pull to the
//! own fit, which keeps the program strictly convex when a plane's points are nearly
//! collinear. The constraints are linear equalities, found by tolerance on the planes
//! as detected:
//!
//! - **aligned**: a gradient within `snap_angle_deg` of a dominant footprint direction
//!   (or a right angle of it) has no component across that direction;
//! - **symmetric** (the two sides of a gable, a hip's opposite faces): opposite
//!   azimuths within `snap_angle_deg` and slopes within [`EQUAL_SLOPE_DEG`] give
//!   `g_a = -g_b`;
//! - **parallel**: equal azimuths and slopes give `g_a = g_b`, and when the two planes
//!   are also within `coplanar_m` of each other (with their mean gradient), one plane
//!   (`h_a - g_a . c_a = h_b - g_b . c_b`);
//! - **equal slopes**: two aligned planes (a hip's faces at right angles, the gables of
//!   an L's two wings) with slopes within [`EQUAL_SLOPE_DEG`] have `u_a . g_a =
//!   u_b . g_b`, `u` their directions.
//!
//! Near-flat planes are made horizontal before (they take no variables), which is the
//! "horizontal" constraint solved in closed form. Ties join planes through union-find,
//! so a group of `k` tied planes gives `k - 1` ties; the remaining dependent rows (an
//! aligned pair that is also symmetric) are dropped by Gram-Schmidt, and the solver
//! (clarabel, the equalities as its zero cone) sees orthonormal constraint rows. The
//! interior-point answer meets them to about 1e-9; it is then projected onto them, so
//! that tied gradients agree to rounding (1e-12 in the tests).
//! Everything is in plane order and single-threaded, so the result is deterministic.
//!
//! Not in the program: ridge collinearity across wings and equal eave heights (both
//! are bilinear in slope and offset, so not a QP in these variables).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use super::directions::snap_angle;

/// Sloped planes whose slopes differ by less than this are given equal slopes when
/// their azimuths are tied (symmetric, parallel, or both aligned), degrees.
pub const EQUAL_SLOPE_DEG: f64 = 2.0;

/// Weight of the pull of each plane to its own fit, m2 per point: against the
/// residuals' `sum t t^T` (metres squared per point over a plane's extent) it only
/// matters where a plane's points leave a direction undetermined.
const PULL_M2: f64 = 1e-4;

/// A constraint row whose remainder, after removing the rows before it, is shorter
/// than this share of its length depends on them and is dropped.
const DEPENDENT_ROW: f64 = 1e-9;

/// How stage 2 regularizes its sloped planes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Regularization {
    /// Plane by plane: the downhill direction snapped to a footprint direction, the
    /// slope refitted by least squares with the centroid fixed.
    #[default]
    Snap,
    /// All planes jointly, as the quadratic program of this module; snapping when the
    /// solver fails.
    Qp,
}

impl Regularization {
    /// `snap` or `qp`.
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "snap" => Some(Regularization::Snap),
            "qp" => Some(Regularization::Qp),
            _ => None,
        }
    }
}

/// Tolerances of the program.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QpConfig {
    /// Azimuths within this of a footprint direction, or of each other (or of the
    /// opposite), are tied, degrees.
    pub snap_angle_deg: f64,
    /// Parallel planes within this of each other (with their mean gradient) are one
    /// plane, m.
    pub coplanar_m: f64,
}

/// One sloped plane as detected: `z = c.z + g . (x - c)` and its inlier indices.
#[derive(Debug, Clone, Copy)]
pub struct SlopedPlane<'a> {
    pub c: [f64; 3],
    pub g: [f64; 2],
    pub inliers: &'a [usize],
}

/// A plane after the program: gradient and height at its centroid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Regularized {
    pub g: [f64; 2],
    pub h: f64,
}

/// Why the program gave no answer (the caller snaps instead).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum QpError {
    #[error("regularization: clarabel refused the program: {0}")]
    Setup(String),
    #[error("regularization: clarabel ended with {0}")]
    Status(String),
    #[error("regularization: the solution is not finite")]
    NotFinite,
}

/// Solves the program for `planes` (all sloped) over the points `pts`; `directions`
/// are the footprint's dominant directions (radians, mod a right angle).
///
/// # Errors
/// When clarabel refuses the program or does not reach a solution.
pub fn solve(
    pts: &[[f64; 3]],
    planes: &[SlopedPlane],
    directions: &[f64],
    cfg: &QpConfig,
) -> Result<Vec<Regularized>, QpError> {
    let n = 3 * planes.len();
    if n == 0 {
        return Ok(Vec::new());
    }
    let (p_upper, q) = objective(pts, planes);
    let rows = independent(constraints(planes, directions, cfg), n);

    let p_dense: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| if j >= i { p_upper[i][j] } else { 0.0 })
                .collect()
        })
        .collect();
    let p = CscMatrix::from(&p_dense);
    let a = if rows.is_empty() {
        CscMatrix::zeros((0, n))
    } else {
        CscMatrix::from(&rows)
    };
    let b = vec![0.0; rows.len()];
    let cones = if rows.is_empty() {
        Vec::new()
    } else {
        vec![SupportedConeT::ZeroConeT(rows.len())]
    };
    let settings = DefaultSettings {
        verbose: false,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings)
        .map_err(|e| QpError::Setup(e.to_string()))?;
    solver.solve();
    if solver.solution.status != SolverStatus::Solved {
        return Err(QpError::Status(format!("{:?}", solver.solution.status)));
    }
    let mut x = solver.solution.x.clone();
    // Onto the constraints exactly: the rows are orthonormal.
    for r in &rows {
        let d: f64 = r.iter().zip(&x).map(|(a, b)| a * b).sum();
        for (xi, ri) in x.iter_mut().zip(r) {
            *xi -= d * ri;
        }
    }
    if x.iter().any(|v| !v.is_finite()) {
        return Err(QpError::NotFinite);
    }
    Ok(x.chunks_exact(3)
        .map(|v| Regularized {
            g: [v[0], v[1]],
            h: v[2],
        })
        .collect())
}

/// `P` (upper triangle meaningful, dense, block diagonal) and `q` of
/// `1/2 x'Px + q'x`: per plane `(x - x0)' (H + pull) (x - x0)`, `x0` its own fit and
/// `H` the normal equations of its vertical residuals scaled to orthogonal ones
/// (`1 / (1 + |g0|^2)`), all over the total number of inliers so that the program's
/// scale does not grow with the cloud. Centred on the own fit rather than on the
/// vertical least-squares fit, a plane without ties keeps its fit exactly: on a
/// steep plane of a few noisy points the two differ by degrees.
fn objective(pts: &[[f64; 3]], planes: &[SlopedPlane]) -> (Vec<Vec<f64>>, Vec<f64>) {
    let n = 3 * planes.len();
    let total = planes.iter().map(|p| p.inliers.len()).sum::<usize>().max(1) as f64;
    let mut p_mat = vec![vec![0.0; n]; n];
    let mut q = vec![0.0; n];
    for (k, pl) in planes.iter().enumerate() {
        // Normal equations of z ~ h + g . t, t = xy - c.xy.
        let mut m = [[0.0; 3]; 3];
        for &i in pl.inliers {
            let v = [pts[i][0] - pl.c[0], pts[i][1] - pl.c[1], 1.0];
            for a in 0..3 {
                for b in 0..3 {
                    m[a][b] += v[a] * v[b];
                }
            }
        }
        let count = pl.inliers.len() as f64;
        let orthogonal = 1.0 / (1.0 + pl.g[0] * pl.g[0] + pl.g[1] * pl.g[1]);
        let own = [pl.g[0], pl.g[1], pl.c[2]];
        for a in 0..3 {
            for b in 0..3 {
                let pull = if a == b { PULL_M2 * count } else { 0.0 };
                p_mat[3 * k + a][3 * k + b] = 2.0 * (orthogonal * m[a][b] + pull) / total;
            }
        }
        for a in 0..3 {
            q[3 * k + a] = -(0..3)
                .map(|b| p_mat[3 * k + a][3 * k + b] * own[b])
                .sum::<f64>();
        }
    }
    (p_mat, q)
}

/// The equality rows (each `row . x = 0`) the planes call for.
fn constraints(planes: &[SlopedPlane], directions: &[f64], cfg: &QpConfig) -> Vec<Vec<f64>> {
    let n = 3 * planes.len();
    let snap = cfg.snap_angle_deg.to_radians();
    let equal_slope = EQUAL_SLOPE_DEG;
    let azimuth: Vec<f64> = planes.iter().map(|p| p.g[1].atan2(p.g[0])).collect();
    let slope: Vec<f64> = planes
        .iter()
        .map(|p| p.g[0].hypot(p.g[1]).atan().to_degrees())
        .collect();
    // The footprint direction each gradient is aligned to, as a unit vector.
    let aligned: Vec<Option<[f64; 2]>> = azimuth
        .iter()
        .map(|&t| snap_angle(t, directions, snap).map(|d| [d.cos(), d.sin()]))
        .collect();
    let mut rows = Vec::new();
    let row = || vec![0.0; n];
    for (k, u) in aligned.iter().enumerate() {
        if let Some(u) = u {
            let mut r = row();
            r[3 * k] = -u[1];
            r[3 * k + 1] = u[0];
            rows.push(r);
        }
    }
    // Gradient ties g_a = sign g_b, as a union-find with the sign to the root.
    let mut tied = SignedSets::new(planes.len());
    let mut coplanar = SignedSets::new(planes.len());
    let mut slopes = SignedSets::new(planes.len());
    for a in 0..planes.len() {
        for b in a + 1..planes.len() {
            if (slope[a] - slope[b]).abs() >= equal_slope {
                continue;
            }
            let turn = angle_between(azimuth[a], azimuth[b]);
            let sign = if turn < snap {
                1.0
            } else if turn > std::f64::consts::PI - snap {
                -1.0
            } else {
                0.0
            };
            if sign != 0.0 && tied.join(a, b, sign) {
                for d in 0..2 {
                    let mut r = row();
                    r[3 * a + d] = 1.0;
                    r[3 * b + d] = -sign;
                    rows.push(r);
                }
            }
            if sign > 0.0
                && one_plane(&planes[a], &planes[b], cfg.coplanar_m)
                && coplanar.join(a, b, 1.0)
            {
                // h_a - g_a . c_a = h_b - g_b . c_b.
                let mut r = row();
                r[3 * a] = -planes[a].c[0];
                r[3 * a + 1] = -planes[a].c[1];
                r[3 * a + 2] = 1.0;
                r[3 * b] = planes[b].c[0];
                r[3 * b + 1] = planes[b].c[1];
                r[3 * b + 2] = -1.0;
                rows.push(r);
            }
            if let (Some(ua), Some(ub)) = (aligned[a], aligned[b]) {
                if slopes.join(a, b, 1.0) {
                    let mut r = row();
                    r[3 * a] = ua[0];
                    r[3 * a + 1] = ua[1];
                    r[3 * b] = -ub[0];
                    r[3 * b + 1] = -ub[1];
                    rows.push(r);
                }
            }
        }
    }
    rows
}

/// Angle between two azimuths, radians in `[0, pi]`.
fn angle_between(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d)
}

/// Whether two parallel planes are one: with their mean gradient through their own
/// centroids, within `tol` of each other (their own gradients would put pieces of one
/// face a few metres apart decimetres apart for a degree of noise).
fn one_plane(a: &SlopedPlane, b: &SlopedPlane, tol: f64) -> bool {
    let g = [(a.g[0] + b.g[0]) / 2.0, (a.g[1] + b.g[1]) / 2.0];
    let offset = |p: &SlopedPlane| p.c[2] - g[0] * p.c[0] - g[1] * p.c[1];
    (offset(a) - offset(b)).abs() < tol
}

/// `rows` reduced to an orthonormal basis of their span (modified Gram-Schmidt, twice
/// per row), in order, the dependent ones dropped.
fn independent(rows: Vec<Vec<f64>>, n: usize) -> Vec<Vec<f64>> {
    let mut basis: Vec<Vec<f64>> = Vec::new();
    for mut r in rows {
        debug_assert_eq!(r.len(), n);
        let len0 = r.iter().map(|v| v * v).sum::<f64>().sqrt();
        if len0 == 0.0 {
            continue;
        }
        for _ in 0..2 {
            for e in &basis {
                let d: f64 = e.iter().zip(&r).map(|(a, b)| a * b).sum();
                for (ri, ei) in r.iter_mut().zip(e) {
                    *ri -= d * ei;
                }
            }
        }
        let len = r.iter().map(|v| v * v).sum::<f64>().sqrt();
        if len > DEPENDENT_ROW * len0 {
            r.iter_mut().for_each(|v| *v /= len);
            basis.push(r);
        }
    }
    basis
}

/// Disjoint sets whose members carry a sign relative to their root, so that ties
/// `a = sign b` that follow from earlier ones (or contradict them) are not added.
struct SignedSets {
    parent: Vec<usize>,
    /// Sign of each member relative to its parent.
    sign: Vec<f64>,
}

impl SignedSets {
    fn new(n: usize) -> Self {
        SignedSets {
            parent: (0..n).collect(),
            sign: vec![1.0; n],
        }
    }

    /// Root of `a` and the sign of `a` relative to it.
    fn find(&self, mut a: usize) -> (usize, f64) {
        let mut s = 1.0;
        while self.parent[a] != a {
            s *= self.sign[a];
            a = self.parent[a];
        }
        (a, s)
    }

    /// Joins `a = sign b`; false when they are already in one set.
    fn join(&mut self, a: usize, b: usize, sign: f64) -> bool {
        let ((ra, sa), (rb, sb)) = (self.find(a), self.find(b));
        if ra == rb {
            return false;
        }
        // a = sa ra, b = sb rb, a = sign b  =>  ra = sa sign sb rb.
        self.parent[ra] = rb;
        self.sign[ra] = sa * sign * sb;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn cfg() -> QpConfig {
        QpConfig {
            snap_angle_deg: 10.0,
            coplanar_m: 0.1,
        }
    }

    /// Noisy samples of `z = z0 + g . (x - o)` over the rectangle `[x0, x1] x [y0, y1]`
    /// turned by `turn` radians about the origin, 0.35 m apart, appended to `pts`; the
    /// plane as a detection would start from it: centroid, `g` turned by `off` radians
    /// and scaled by `scale`.
    #[allow(clippy::too_many_arguments)]
    fn sample(
        pts: &mut Vec<[f64; 3]>,
        rng: &mut rand_chacha::ChaCha8Rng,
        rect: [f64; 4],
        turn: f64,
        g_local: [f64; 2],
        z0: f64,
        off: f64,
        scale: f64,
    ) -> ([f64; 3], [f64; 2], Vec<usize>) {
        let (c, s) = (turn.cos(), turn.sin());
        let g = [
            c * g_local[0] - s * g_local[1],
            s * g_local[0] + c * g_local[1],
        ];
        let start = pts.len();
        let mut x = rect[0] + 0.1;
        while x < rect[1] {
            let mut y = rect[2] + 0.1;
            while y < rect[3] {
                let p = [c * x - s * y, s * x + c * y];
                let noise = 0.04 * (rng.random::<f64>() - 0.5) * 3.4;
                pts.push([p[0], p[1], z0 + g[0] * p[0] + g[1] * p[1] + noise]);
                y += 0.35;
            }
            x += 0.35;
        }
        let inliers: Vec<usize> = (start..pts.len()).collect();
        let m = inliers.len() as f64;
        let mut cen = [0.0; 3];
        for &i in &inliers {
            for k in 0..3 {
                cen[k] += pts[i][k] / m;
            }
        }
        let (co, so) = (off.cos(), off.sin());
        let g0 = [
            scale * (co * g[0] - so * g[1]),
            scale * (so * g[0] + co * g[1]),
        ];
        (cen, g0, inliers)
    }

    fn solve_all(
        pts: &[[f64; 3]],
        fits: &[([f64; 3], [f64; 2], Vec<usize>)],
        directions: &[f64],
    ) -> Vec<Regularized> {
        let planes: Vec<SlopedPlane> = fits
            .iter()
            .map(|(c, g, inl)| SlopedPlane {
                c: *c,
                g: *g,
                inliers: inl,
            })
            .collect();
        solve(pts, &planes, directions, &cfg()).expect("solved")
    }

    #[test]
    fn a_noisy_gable_comes_out_symmetric_and_square_to_the_footprint() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let turn = 20f64.to_radians();
        let mut pts = Vec::new();
        // 12 x 9 m, ridge along the local x axis at y = 4.5, slopes 0.6.
        let fits = vec![
            sample(
                &mut pts,
                &mut rng,
                [0.0, 12.0, 0.0, 4.5],
                turn,
                [0.0, 0.6],
                3.0,
                0.05,
                1.04,
            ),
            sample(
                &mut pts,
                &mut rng,
                [0.0, 12.0, 4.5, 9.0],
                turn,
                [0.0, -0.6],
                8.4,
                -0.08,
                0.97,
            ),
        ];
        let out = solve_all(&pts, &fits, &[turn]);
        let (a, b) = (out[0].g, out[1].g);
        assert!(
            (a[0] + b[0]).abs() < 1e-12 && (a[1] + b[1]).abs() < 1e-12,
            "{a:?} {b:?}"
        );
        // No component along the ridge (the footprint direction).
        let along = a[0] * turn.cos() + a[1] * turn.sin();
        assert!(along.abs() < 1e-12, "{along}");
        let slope = a[0].hypot(a[1]);
        assert!((slope - 0.6).abs() < 0.005, "{slope}");
        // The ridge: both planes meet at the same height along it.
        let mid = [-(4.5 * turn.sin()), 4.5 * turn.cos()];
        let z = |k: usize| {
            let (c, g) = (fits[k].0, out[k].g);
            out[k].h + g[0] * (mid[0] - c[0]) + g[1] * (mid[1] - c[1])
        };
        assert!((z(0) - z(1)).abs() < 0.02, "{} {}", z(0), z(1));
        assert!((z(0) - 5.7).abs() < 0.02, "{}", z(0));
    }

    #[test]
    fn an_l_shaped_building_gets_square_azimuths_and_one_slope() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut pts = Vec::new();
        // Two sheds: one wing falling to -y, the other to -x, both slope 0.5, fitted
        // 4 and 6 degrees off and with slopes 0.5 degrees apart.
        let fits = vec![
            sample(
                &mut pts,
                &mut rng,
                [0.0, 12.0, 0.0, 6.0],
                0.0,
                [0.0, 0.5],
                3.0,
                4f64.to_radians(),
                1.01,
            ),
            sample(
                &mut pts,
                &mut rng,
                [0.0, 6.0, 6.0, 16.0],
                0.0,
                [0.5, 0.0],
                3.0,
                -6f64.to_radians(),
                0.99,
            ),
        ];
        let out = solve_all(&pts, &fits, &[0.0]);
        let (a, b) = (out[0].g, out[1].g);
        assert!((a[0] * b[0] + a[1] * b[1]).abs() < 1e-12, "{a:?} {b:?}");
        assert!(a[0].abs() < 1e-12 && b[1].abs() < 1e-12, "{a:?} {b:?}");
        assert!((a[1] - b[0]).abs() < 1e-12, "{a:?} {b:?}");
        assert!((a[1] - 0.5).abs() < 0.005, "{a:?}");
    }

    #[test]
    fn planes_beyond_the_tolerances_keep_their_own_fits() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut pts = Vec::new();
        // Opposite azimuths but slopes of 0.4 and 0.6 (21.8 and 31.0 degrees), and a
        // footprint direction 30 degrees away from both azimuths; the own fits a
        // degree off the truth.
        let (lower, upper) = ([0.0, 10.0, 0.0, 5.0], [0.0, 10.0, 5.0, 9.0]);
        let fits = vec![
            sample(&mut pts, &mut rng, lower, 0.0, [0.0, 0.4], 3.0, 0.02, 1.02),
            sample(
                &mut pts,
                &mut rng,
                upper,
                0.0,
                [0.0, -0.6],
                8.0,
                -0.02,
                0.98,
            ),
        ];
        let out = solve_all(&pts, &fits, &[30f64.to_radians()]);
        for (k, (c, g0, _)) in fits.iter().enumerate() {
            let g = out[k].g;
            assert!(
                (g[0] - g0[0]).abs() < 1e-6 && (g[1] - g0[1]).abs() < 1e-6,
                "{k}: {g:?} {g0:?}"
            );
            assert!((out[k].h - c[2]).abs() < 1e-6, "{k}: {} {}", out[k].h, c[2]);
        }
    }

    #[test]
    fn parallel_planes_at_one_height_become_one_plane() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut pts = Vec::new();
        // One roof face interrupted by a dormer: two pieces of the same plane.
        let fits = vec![
            sample(
                &mut pts,
                &mut rng,
                [0.0, 4.0, 0.0, 5.0],
                0.0,
                [0.0, 0.7],
                3.0,
                0.02,
                1.0,
            ),
            sample(
                &mut pts,
                &mut rng,
                [7.0, 11.0, 0.0, 5.0],
                0.0,
                [0.0, 0.7],
                3.0,
                -0.02,
                1.0,
            ),
        ];
        let out = solve_all(&pts, &fits, &[]);
        let offset = |k: usize| out[k].h - out[k].g[0] * fits[k].0[0] - out[k].g[1] * fits[k].0[1];
        let (a, b) = (out[0].g, out[1].g);
        assert!(
            (a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12,
            "{a:?} {b:?}"
        );
        assert!(
            (offset(0) - offset(1)).abs() < 1e-9,
            "{} {}",
            offset(0),
            offset(1)
        );
        assert!((offset(0) - 3.0).abs() < 0.02, "{}", offset(0));
    }

    #[test]
    fn ties_that_follow_from_others_are_not_added_again() {
        let mut s = SignedSets::new(3);
        assert!(s.join(0, 1, -1.0));
        assert!(s.join(1, 2, -1.0));
        assert!(!s.join(0, 2, 1.0));
        assert_eq!(s.find(0).1 * s.find(2).1, 1.0);
        assert_eq!(s.find(0).1 * s.find(1).1, -1.0);
        let rows = independent(vec![vec![1.0, 0.0], vec![2.0, 0.0], vec![1.0, 1.0]], 2);
        assert_eq!(rows.len(), 2);
    }
}
