//! Roof plane detection (stage 2): normals by local PCA, region growing with
//! least-squares refits, merging of near-coplanar neighbours, regularization.
//!
//! Input: roof points in local coordinates (metres). Output: [`RoofPlane`]s with their
//! inlier indices and the k-nearest-neighbour graph the line stage reuses. Planes
//! steeper than [`MAX_ROOF_SLOPE_DEG`] are walls or noise and are dropped; planes
//! flatter than `flat_slope_deg` become exactly horizontal, and sloped planes whose
//! downhill direction lies within `snap_angle_deg` of a dominant footprint direction
//! are refitted with that direction, so that ridges come out parallel to the walls.

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

use super::grid::PointGrid;
use super::regularize::{self, QpConfig, Regularization, SlopedPlane};

/// Steeper planes are not roofs.
pub const MAX_ROOF_SLOPE_DEG: f64 = 70.0;

/// A non-vertical plane `z = c.z + g.x (x - c.x) + g.y (y - c.y)` with its points.
#[derive(Debug, Clone, PartialEq)]
pub struct RoofPlane {
    /// A point on the plane (the inliers' centroid), local coordinates.
    pub c: [f64; 3],
    /// Gradient (dz/dx, dz/dy).
    pub g: [f64; 2],
    /// Indices of the inlier points.
    pub inliers: Vec<usize>,
}

impl RoofPlane {
    /// A horizontal plane at height `z`.
    pub fn flat(z: f64) -> Self {
        RoofPlane {
            c: [0.0, 0.0, z],
            g: [0.0, 0.0],
            inliers: Vec::new(),
        }
    }
    /// Height at `(x, y)`.
    pub fn z(&self, x: f64, y: f64) -> f64 {
        self.c[2] + self.g[0] * (x - self.c[0]) + self.g[1] * (y - self.c[1])
    }
    /// Slope in degrees.
    pub fn slope_deg(&self) -> f64 {
        (self.g[0].hypot(self.g[1])).atan().to_degrees()
    }
    /// Unit normal pointing up.
    pub fn normal(&self) -> Vector3<f64> {
        Vector3::new(-self.g[0], -self.g[1], 1.0).normalize()
    }
    /// Orthogonal distance of a point to the plane.
    pub fn dist(&self, p: [f64; 3]) -> f64 {
        (p[2] - self.z(p[0], p[1])) / (1.0 + self.g[0] * self.g[0] + self.g[1] * self.g[1]).sqrt()
    }
}

/// Settings of the plane stage (made from [`super::Params`] by `from_params` in
/// `recon/mod.rs`, which scales `min_points` with the density).
#[derive(Debug, Clone, Copy)]
pub struct PlaneConfig {
    /// Neighbours per point for normals and region growing.
    pub k: usize,
    /// Largest point-to-plane distance in region growing, m.
    pub epsilon_m: f64,
    /// Largest normal deviation in region growing, degrees.
    pub normal_angle_deg: f64,
    /// Fewest inliers of a plane, points.
    pub min_points: usize,
    /// Neighbouring planes closer than this in orientation are merged, degrees.
    pub merge_angle_deg: f64,
    /// Planes flatter than this become horizontal, degrees.
    pub flat_slope_deg: f64,
    /// Plane directions within this of a footprint direction snap to it, degrees.
    pub snap_angle_deg: f64,
    /// Sloped planes one by one, or jointly ([`regularize::solve`]).
    pub regularization: Regularization,
}

/// Why stage 2 found no roof plane.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlaneError {
    #[error("planes: {points} roof points, fewer than the {min_points} a plane needs")]
    TooFewPoints { points: usize, min_points: usize },
    #[error("planes: no roof plane found")]
    NoPlane,
}

/// The detected planes, a plane label per point (`usize::MAX` for none) and the 2D
/// neighbour lists of the points region growing labelled (empty for the others; the
/// points of a superstructure top that merging left out keep theirs, and every user
/// skips unlabelled ends).
#[derive(Debug, Clone)]
pub struct Planes {
    pub planes: Vec<RoofPlane>,
    pub label: Vec<usize>,
    pub neighbours: Neighbours,
}

pub const NONE: usize = usize::MAX;

/// Every point's neighbour list in one allocation (compressed rows: point `i`'s
/// neighbours are `items[start[i]..start[i + 1]]`), instead of one allocation per
/// point and query.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Neighbours {
    start: Vec<usize>,
    items: Vec<usize>,
}

impl Neighbours {
    /// Empty lists with room for `rows` points and `items` links in all.
    fn with_capacity(rows: usize, items: usize) -> Self {
        let mut start = Vec::with_capacity(rows + 1);
        start.push(0);
        Neighbours {
            start,
            items: Vec::with_capacity(items),
        }
    }
    /// Appends the next point's neighbours.
    fn push_row(&mut self, row: impl IntoIterator<Item = usize>) {
        self.items.extend(row);
        self.start.push(self.items.len());
    }
    /// Each point's neighbours, in point order.
    pub fn iter(&self) -> impl Iterator<Item = &[usize]> + '_ {
        self.start.windows(2).map(|w| &self.items[w[0]..w[1]])
    }
}

impl std::ops::Index<usize> for Neighbours {
    type Output = [usize];
    fn index(&self, i: usize) -> &[usize] {
        &self.items[self.start[i]..self.start[i + 1]]
    }
}

impl Planes {
    /// Share of the points that lie on a plane, 0 to 1 (0 without points).
    pub fn inlier_fraction(&self) -> f64 {
        self.label.iter().filter(|&&l| l != NONE).count() as f64 / self.label.len().max(1) as f64
    }
}

/// k nearest neighbours in the xy plane (the point itself excluded), nearest first,
/// ties by index.
pub fn knn(pts: &[[f64; 3]], k: usize) -> Neighbours {
    knn_by(pts, k, false)
}

/// k nearest neighbours in 3D (the point itself excluded), nearest first, ties by index.
pub fn knn3(pts: &[[f64; 3]], k: usize) -> Neighbours {
    knn_by(pts, k, true)
}

fn knn_by(pts: &[[f64; 3]], k: usize, use_z: bool) -> Neighbours {
    let grid = PointGrid::new(pts);
    let mut best = Vec::with_capacity(4 * k + 16);
    let mut out = Vec::with_capacity(k);
    let mut nb = Neighbours::with_capacity(pts.len(), pts.len() * k);
    for i in 0..pts.len() {
        grid.knn_into(pts, i, k, use_z, &mut best, &mut out);
        nb.push_row(out.iter().copied());
    }
    nb
}

/// Least-squares plane of a point set: (centroid, unit normal with z >= 0, smallest
/// eigenvalue / sum, i.e. 0 for a perfect plane).
fn pca(
    pts: &[[f64; 3]],
    idx: impl Iterator<Item = usize> + Clone,
) -> Option<([f64; 3], Vector3<f64>, f64)> {
    let mut n = 0.0;
    let mut c = [0.0; 3];
    for i in idx.clone() {
        for k in 0..3 {
            c[k] += pts[i][k];
        }
        n += 1.0;
    }
    if n < 3.0 {
        return None;
    }
    for v in &mut c {
        *v /= n;
    }
    // Upper triangle of the scatter matrix: xx, xy, xz, yy, yz, zz.
    let mut m = [0.0; 6];
    for i in idx {
        let d = [pts[i][0] - c[0], pts[i][1] - c[1], pts[i][2] - c[2]];
        m[0] += d[0] * d[0];
        m[1] += d[0] * d[1];
        m[2] += d[0] * d[2];
        m[3] += d[1] * d[1];
        m[4] += d[1] * d[2];
        m[5] += d[2] * d[2];
    }
    let (vmin, mut nrm, sum) = smallest_eigen(m);
    if nrm.z < 0.0 {
        nrm = -nrm;
    }
    Some((c, nrm, vmin.max(0.0) / sum.max(1e-12)))
}

/// Smallest eigenvalue of the symmetric 3 x 3 matrix `m` (upper triangle
/// `[xx, xy, xz, yy, yz, zz]`), its unit eigenvector and the eigenvalue sum (the trace).
///
/// Closed form (trigonometric solution of the characteristic cubic, eigenvector from
/// the cross products of two rows of `m - l I`), ten times cheaper than the iterative
/// solver. When the smallest eigenvalue is (nearly) repeated the cross products lose
/// their meaning and the iterative solver answers instead.
fn smallest_eigen(m: [f64; 6]) -> (f64, Vector3<f64>, f64) {
    let [a, b, c, d, e, f] = m;
    let trace = a + d + f;
    let off = b * b + c * c + e * e;
    let q = trace / 3.0;
    let p2 = (a - q).powi(2) + (d - q).powi(2) + (f - q).powi(2) + 2.0 * off;
    let p = (p2 / 6.0).sqrt();
    if p > 0.0 && p.is_finite() {
        let (ba, bd, bf, bb, bc, be) = ((a - q) / p, (d - q) / p, (f - q) / p, b / p, c / p, e / p);
        let det = ba * (bd * bf - be * be) - bb * (bb * bf - be * bc) + bc * (bb * be - bd * bc);
        let r = (det / 2.0).clamp(-1.0, 1.0);
        let phi = r.acos() / 3.0;
        let largest = q + 2.0 * p * phi.cos();
        let smallest = q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos();
        let middle = trace - largest - smallest;
        let r0 = Vector3::new(a - smallest, b, c);
        let r1 = Vector3::new(b, d - smallest, e);
        let r2 = Vector3::new(c, e, f - smallest);
        let cands = [r0.cross(&r1), r0.cross(&r2), r1.cross(&r2)];
        let (mut best, mut best_n2) = (cands[0], cands[0].norm_squared());
        for v in &cands[1..] {
            let n2 = v.norm_squared();
            if n2 > best_n2 {
                best = *v;
                best_n2 = n2;
            }
        }
        // Well separated: the cross product's length is about the product of the two
        // other eigenvalue gaps.
        let gap = middle - smallest;
        if gap > 1e-6 * p && best_n2 > (1e-6 * p * gap).powi(2) && best_n2.is_finite() {
            return (smallest, best / best_n2.sqrt(), trace);
        }
    }
    let mat = Matrix3::new(a, b, c, b, d, e, c, e, f);
    let eig = SymmetricEigen::new(mat);
    let (mut imin, mut vmin) = (0, f64::MAX);
    for k in 0..3 {
        if eig.eigenvalues[k] < vmin {
            vmin = eig.eigenvalues[k];
            imin = k;
        }
    }
    (
        vmin,
        eig.eigenvectors.column(imin).into(),
        eig.eigenvalues.sum(),
    )
}

fn explicit(c: [f64; 3], n: Vector3<f64>) -> Option<RoofPlane> {
    if n.z < (MAX_ROOF_SLOPE_DEG.to_radians()).cos() {
        return None;
    }
    Some(RoofPlane {
        c,
        g: [-n.x / n.z, -n.y / n.z],
        inliers: Vec::new(),
    })
}

fn refit(pts: &[[f64; 3]], inl: &[usize]) -> Option<(RoofPlane, Vector3<f64>)> {
    let (c, n, _) = pca(pts, inl.iter().copied())?;
    let mut p = explicit(c, n)?;
    p.inliers = inl.to_vec();
    Some((p, n))
}

/// Stage 2: the roof planes of `pts` ([`detect`]), or why there are none: fewer points
/// than a plane needs (at least 3), or no plane found.
pub fn detect_roof(
    pts: &[[f64; 3]],
    cfg: &PlaneConfig,
    directions: &[f64],
) -> Result<Planes, PlaneError> {
    if pts.len() < cfg.min_points.max(3) {
        return Err(PlaneError::TooFewPoints {
            points: pts.len(),
            min_points: cfg.min_points,
        });
    }
    let pl = detect(pts, cfg, directions);
    if pl.planes.is_empty() {
        return Err(PlaneError::NoPlane);
    }
    Ok(pl)
}

/// Detects roof planes by region growing on the k-nearest-neighbour graph.
pub fn detect(pts: &[[f64; 3]], cfg: &PlaneConfig, directions: &[f64]) -> Planes {
    // 3D neighbours for normals and growing: 2D ones would mix the two levels of a step.
    let neighbours = knn3(pts, cfg.k);
    let n = pts.len();
    let mut normals = vec![Vector3::new(0.0, 0.0, 1.0); n];
    let mut curv = vec![1.0; n];
    for i in 0..n {
        if let Some((_, nrm, c)) = pca(pts, std::iter::once(i).chain(neighbours[i].iter().copied()))
        {
            normals[i] = nrm;
            curv[i] = c;
        }
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| curv[a].total_cmp(&curv[b]).then(a.cmp(&b)));
    let cos_t = cfg.normal_angle_deg.to_radians().cos();
    let mut label = vec![NONE; n];
    let mut tried = vec![false; n];
    let mut planes: Vec<RoofPlane> = Vec::new();
    for &seed in &order {
        if label[seed] != NONE || tried[seed] || curv[seed] > 0.05 {
            continue;
        }
        tried[seed] = true;
        let id = planes.len();
        let mut c = pts[seed];
        let mut nrm = normals[seed];
        let mut region = vec![seed];
        label[seed] = id;
        let mut next_refit = 8;
        let mut head = 0;
        while head < region.len() {
            let p = region[head];
            head += 1;
            for &q in &neighbours[p] {
                if label[q] != NONE {
                    continue;
                }
                let d = (pts[q][0] - c[0]) * nrm.x
                    + (pts[q][1] - c[1]) * nrm.y
                    + (pts[q][2] - c[2]) * nrm.z;
                if d.abs() < cfg.epsilon_m && normals[q].dot(&nrm).abs() > cos_t {
                    label[q] = id;
                    region.push(q);
                }
            }
            if region.len() >= next_refit {
                if let Some((cc, nn, _)) = pca(pts, region.iter().copied()) {
                    c = cc;
                    nrm = nn;
                }
                next_refit = region.len() * 2;
            }
        }
        let fitted = if region.len() >= cfg.min_points.max(3) {
            refit(pts, &region)
        } else {
            None
        };
        match fitted {
            Some((p, _)) => planes.push(p),
            None => {
                for &q in &region {
                    label[q] = NONE;
                    tried[q] = true;
                }
            }
        }
    }
    let mut out = Planes {
        planes,
        label,
        neighbours,
    };
    expand(pts, &mut out, cfg.epsilon_m);
    // From here on neighbours are 2D links between labelled points: they join planes
    // across steps, which is where the lines are.
    let labelled: Vec<usize> = (0..n).filter(|&i| out.label[i] != NONE).collect();
    let sub: Vec<[f64; 3]> = labelled.iter().map(|&i| pts[i]).collect();
    let sub_nb = knn(&sub, cfg.k);
    let mut nb2 = Neighbours::with_capacity(n, sub_nb.items.len());
    let mut next_labelled = 0;
    for i in 0..n {
        if labelled.get(next_labelled) == Some(&i) {
            nb2.push_row(sub_nb[next_labelled].iter().map(|&j| labelled[j]));
            next_labelled += 1;
        } else {
            nb2.push_row([]);
        }
    }
    out.neighbours = nb2;
    merge_coplanar(pts, &mut out, cfg);
    regularize(pts, &mut out, cfg, directions);
    out
}

/// Grows every plane over unlabelled neighbours that lie within `eps` of it, whatever
/// their normal: points next to ridges and steps have normals mixing both sides, and
/// without them the two planes would not touch and no line would be found between them.
fn expand(pts: &[[f64; 3]], pl: &mut Planes, eps: f64) {
    let mut queue: std::collections::VecDeque<usize> =
        (0..pts.len()).filter(|&i| pl.label[i] != NONE).collect();
    while let Some(p) = queue.pop_front() {
        let l = pl.label[p];
        for k in 0..pl.neighbours[p].len() {
            let q = pl.neighbours[p][k];
            if pl.label[q] == NONE && pl.planes[l].dist(pts[q]).abs() < eps {
                pl.label[q] = l;
                pl.planes[l].inliers.push(q);
                queue.push_back(q);
            }
        }
    }
    for p in &mut pl.planes {
        p.inliers.sort_unstable();
    }
}

/// Number of neighbour links between each pair of planes, as sorted (a, b, count), a < b.
pub fn adjacency(pl: &Planes) -> Vec<(usize, usize, usize)> {
    let mut m: std::collections::BTreeMap<(usize, usize), usize> =
        std::collections::BTreeMap::new();
    for (i, ns) in pl.neighbours.iter().enumerate() {
        let a = pl.label[i];
        if a == NONE {
            continue;
        }
        for &j in ns {
            let b = pl.label[j];
            if b == NONE || b == a {
                continue;
            }
            *m.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    m.into_iter().map(|((a, b), c)| (a, b, c)).collect()
}

/// A plane whose own points lie farther from the joint plane than from their own, by
/// more than this factor (plus `MERGE_RESIDUAL_FLOOR_M` a point), is not part of it:
/// the two are parallel but offset (two flat roofs a step apart, a hip face and the
/// parallel face of a lower wing) or tilted apart. The mean residual over both parts
/// alone hides a small or offset part behind a large one.
const MERGE_RESIDUAL_GROWTH: f64 = 1.5;

/// Residuals that small are exact planes, whose ratio is rounding, m a point.
const MERGE_RESIDUAL_FLOOR_M: f64 = 0.001;

/// A plane with fewer inliers than this many times `min_points` counts as small when
/// two planes disagree (`MERGE_RESIDUAL_GROWTH`): the ratio of a small sample's
/// residuals says little (at 2 pts/m2 a hip face of a wing has few points), so a
/// small plane that disagrees still merges, except under `SUPERSTRUCTURE_MAX_RATIO`.
const SMALL_PLANE_FACTOR: usize = 6;

/// A small plane whose neighbour has at least this many times its inliers, and that
/// disagrees with it, is taken for the top of a roof box or chimney on it: its points
/// are left unlabelled, since the LoD2.2 roof leaves such superstructures out.
/// Merged, they pulled the roof's height towards the box; kept, they took cells
/// beyond the box. The side is not checked: a small part just below a large one (a
/// porch) is left out too, where it merged before, and its cells take the large
/// plane or a neighbour's either way. Dropping only the parts above cost
/// Amsterdam-West 0.208 -> 0.211 m median and the legacy stock 42.2 -> 43.2 mm mean.
const SUPERSTRUCTURE_MAX_RATIO: usize = 4;

/// Sum of the absolute distances of the points `ids` to `plane`, m.
fn residual_sum(pts: &[[f64; 3]], ids: &[usize], plane: &RoofPlane) -> f64 {
    ids.iter().map(|&i| plane.dist(pts[i]).abs()).sum()
}

/// Merges neighbouring planes of nearly the same orientation whose joint fit is within
/// half the plane distance on average and, for each, not much worse than its own
/// (`MERGE_RESIDUAL_GROWTH`); drops the small tops of superstructures
/// (`SUPERSTRUCTURE_MAX_RATIO`) that disagree with the plane they stand on. Pairs are
/// taken in `adjacency` order (sorted), so a small plane that agrees with one
/// neighbour and disagrees with another may be dropped before it would merge; the
/// order is fixed, so the result is still deterministic. A plane's own residuals
/// include the points `expand` gave it, up to the plane distance away, so they are
/// if anything large, which makes a disagreement less likely, not more.
fn merge_coplanar(pts: &[[f64; 3]], pl: &mut Planes, cfg: &PlaneConfig) {
    let cos_m = cfg.merge_angle_deg.to_radians().cos();
    let small = SMALL_PLANE_FACTOR * cfg.min_points;
    loop {
        let mut merged = false;
        for (a, b, count) in adjacency(pl) {
            if count < 2 {
                continue;
            }
            let (pa, pb) = (&pl.planes[a], &pl.planes[b]);
            if pa.normal().dot(&pb.normal()) < cos_m {
                continue;
            }
            let mut all = pa.inliers.clone();
            all.extend_from_slice(&pb.inliers);
            all.sort_unstable();
            let Some((p, _)) = refit(pts, &all) else {
                continue;
            };
            let mean = residual_sum(pts, &all, &p) / all.len() as f64;
            if mean > cfg.epsilon_m / 2.0 {
                continue;
            }
            let (na, nb) = (pa.inliers.len(), pb.inliers.len());
            let (fewer, n_fewer, n_more) = if na < nb { (a, na, nb) } else { (b, nb, na) };
            let disagree = [pa, pb].iter().any(|q| {
                let floor = MERGE_RESIDUAL_FLOOR_M * q.inliers.len() as f64;
                residual_sum(pts, &q.inliers, &p)
                    > MERGE_RESIDUAL_GROWTH * residual_sum(pts, &q.inliers, q) + floor
            });
            if disagree {
                if n_fewer >= small {
                    continue;
                }
                if n_fewer * SUPERSTRUCTURE_MAX_RATIO <= n_more {
                    for &i in &pl.planes[fewer].inliers {
                        pl.label[i] = NONE;
                    }
                    pl.planes[fewer].inliers.clear();
                    merged = true;
                    break;
                }
            }
            for &i in &pl.planes[b].inliers {
                pl.label[i] = a;
            }
            pl.planes[a] = p;
            pl.planes[b].inliers.clear();
            merged = true;
            break;
        }
        if !merged {
            break;
        }
    }
    // Drop emptied planes, renumbering labels in order.
    let mut remap = vec![NONE; pl.planes.len()];
    let mut kept = Vec::new();
    for (i, p) in pl.planes.iter().enumerate() {
        if !p.inliers.is_empty() {
            remap[i] = kept.len();
            kept.push(p.clone());
        }
    }
    for l in &mut pl.label {
        if *l != NONE {
            *l = remap[*l];
        }
    }
    pl.planes = kept;
}

/// Whether making `p` horizontal moves its inliers by at most twice their RMS scatter
/// about it: the RMS height change of levelling (slope times the inliers' spread
/// downhill) against the plane's own RMS residual. A tilt that noise explains goes; a
/// shallow shed, or a flat roof with a real drainage fall, keeps it (levelled, a
/// 2 degree lean-to 9 m deep is 0.09 m RMS off its points where the noise is 0.04).
/// Twice, not once: on Delft, a tilt between the two left a face whose eave carries
/// vertices 2 mm apart (val3dity 204 once rounded to millimetres).
fn levelling_fits(pts: &[[f64; 3]], p: &RoofPlane) -> bool {
    let (mut change, mut residual) = (0.0, 0.0);
    for &i in &p.inliers {
        let [x, y, z] = pts[i];
        let d = p.z(x, y) - p.c[2];
        change += d * d;
        let r = z - p.z(x, y);
        residual += r * r;
    }
    change <= 4.0 * residual
}

/// Makes near-flat planes horizontal (where levelling fits their points), then regularizes the sloped ones as
/// `cfg.regularization` says: jointly ([`regularize::solve`], snapping when the solver
/// fails) or by snapping each downhill direction to the footprint's dominant
/// directions (angles in radians, mod pi/2).
fn regularize(pts: &[[f64; 3]], pl: &mut Planes, cfg: &PlaneConfig, directions: &[f64]) {
    for p in &mut pl.planes {
        if p.slope_deg() < cfg.flat_slope_deg && levelling_fits(pts, p) {
            let z = p.inliers.iter().map(|&i| pts[i][2]).sum::<f64>() / p.inliers.len() as f64;
            p.g = [0.0, 0.0];
            p.c[2] = z;
        }
    }
    let sloped: Vec<usize> = (0..pl.planes.len())
        .filter(|&k| pl.planes[k].slope_deg() >= cfg.flat_slope_deg)
        .collect();
    if cfg.regularization == Regularization::Qp {
        let input: Vec<SlopedPlane> = sloped
            .iter()
            .map(|&k| SlopedPlane {
                c: pl.planes[k].c,
                g: pl.planes[k].g,
                inliers: &pl.planes[k].inliers,
            })
            .collect();
        let qp = QpConfig {
            snap_angle_deg: cfg.snap_angle_deg,
            coplanar_m: cfg.epsilon_m / 2.0,
        };
        if let Ok(solved) = regularize::solve(pts, &input, directions, &qp) {
            for (&k, r) in sloped.iter().zip(solved) {
                pl.planes[k].g = r.g;
                pl.planes[k].c[2] = r.h;
            }
            return;
        }
    }
    let snap = cfg.snap_angle_deg.to_radians();
    for &k in &sloped {
        let p = &mut pl.planes[k];
        let inl = &p.inliers;
        let theta = p.g[1].atan2(p.g[0]);
        if let Some(dir) = super::directions::snap_angle(theta, directions, snap) {
            // z = c + s * (u . (x - cx)): least squares in s with the centroid fixed.
            let u = [dir.cos(), dir.sin()];
            let (mut num, mut den) = (0.0, 0.0);
            for &i in inl {
                let t = u[0] * (pts[i][0] - p.c[0]) + u[1] * (pts[i][1] - p.c[1]);
                num += t * (pts[i][2] - p.c[2]);
                den += t * t;
            }
            if den > 1e-9 {
                let s = num / den;
                p.g = [s * u[0], s * u[1]];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> PlaneConfig {
        PlaneConfig {
            k: 10,
            epsilon_m: 0.2,
            normal_angle_deg: 20.0,
            min_points: 15,
            merge_angle_deg: 10.0,
            flat_slope_deg: 4.0,
            snap_angle_deg: 10.0,
            regularization: Regularization::Snap,
        }
    }

    #[test]
    fn closed_form_eigen_matches_the_iterative_solver() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        for case in 0..2000 {
            // Flat-ish scatter matrices as roof neighbourhoods give, plus isotropic,
            // degenerate (collinear, repeated) and arbitrary ones.
            let scale = [
                1.0,
                1.0 + rng.random::<f64>(),
                1e-4 + rng.random::<f64>() * 0.1,
            ];
            let m = match case % 4 {
                0 => [scale[0], 0.0, 0.0, scale[1], 0.0, scale[2]],
                1 => [1.0, 0.0, 0.0, 1.0, 0.0, 1.0],
                2 => [1.0, 1.0, 0.0, 1.0, 0.0, 0.0],
                _ => [
                    rng.random::<f64>() + 2.0,
                    rng.random::<f64>() - 0.5,
                    rng.random::<f64>() * 0.1,
                    rng.random::<f64>() + 2.0,
                    rng.random::<f64>() * 0.1,
                    rng.random::<f64>() * 0.05,
                ],
            };
            // Rotate the diagonal cases so the eigenvectors are not the axes.
            let r = nalgebra::Rotation3::from_euler_angles(
                rng.random::<f64>(),
                rng.random::<f64>(),
                rng.random::<f64>(),
            );
            let mat = Matrix3::new(m[0], m[1], m[2], m[1], m[3], m[4], m[2], m[4], m[5]);
            let rot = r.matrix() * mat * r.matrix().transpose();
            let m = [
                rot[(0, 0)],
                rot[(0, 1)],
                rot[(0, 2)],
                rot[(1, 1)],
                rot[(1, 2)],
                rot[(2, 2)],
            ];
            let (l, v, sum) = smallest_eigen(m);
            let eig = SymmetricEigen::new(rot);
            let lmin = eig.eigenvalues.min();
            assert!((l - lmin).abs() < 1e-9, "case {case}: {l} vs {lmin}");
            assert!((sum - eig.eigenvalues.sum()).abs() < 1e-9);
            // v is an eigenvector of the smallest eigenvalue: |A v - l v| small.
            assert!((rot * v - v * l).norm() < 1e-7, "case {case}");
            assert!((v.norm() - 1.0).abs() < 1e-9);
        }
    }

    /// A 12 x 9 m flat roof on a 0.3 m grid at `z(x, y)`, with uniform noise of
    /// +-7 cm (4 cm standard deviation) from a fixed seed.
    fn noisy_roof(z: impl Fn(f64, f64) -> f64) -> Vec<[f64; 3]> {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut pts = Vec::new();
        for i in 0..40 {
            for j in 0..30 {
                let (x, y) = (i as f64 * 0.3, j as f64 * 0.3);
                pts.push([x, y, z(x, y) + 0.07 * (2.0 * rng.random::<f64>() - 1.0)]);
            }
        }
        pts
    }

    #[test]
    fn two_flat_roofs_a_step_apart_stay_two_planes_at_their_heights() {
        // Their joint plane is within half the plane distance on average (the mean
        // alone merged them, at the height in between), but each side's points lie
        // several centimetres farther from it (it tilts across the step) than the
        // 0.035 m from their own, beyond 1.5 times that.
        let pts = noisy_roof(|x, _| if x < 6.0 { 10.0 } else { 10.3 });
        let pl = detect(&pts, &cfg(), &[0.0]);
        // Steep slivers along the step may come too; the roofs are the large planes.
        let mut heights: Vec<f64> = pl
            .planes
            .iter()
            .filter(|p| p.inliers.len() >= 100)
            .map(|p| p.z(3.0, 4.5))
            .collect();
        heights.sort_by(f64::total_cmp);
        assert_eq!(heights.len(), 2, "{heights:?}");
        assert!((heights[0] - 10.0).abs() < 0.01, "{heights:?}");
        assert!((heights[1] - 10.3).abs() < 0.01, "{heights:?}");
    }

    #[test]
    fn a_shallow_shed_keeps_its_fall_and_a_noisy_flat_roof_is_levelled() {
        // 2 degrees over 12 m is 0.42 m of fall, under the 4 degrees that level a
        // plane by slope alone; levelled, it would sit 0.12 m RMS off its points.
        let fall = 2f64.to_radians().tan();
        let pl = detect(&noisy_roof(|x, _| 10.0 + fall * x), &cfg(), &[0.0]);
        assert_eq!(pl.planes.len(), 1);
        assert!(
            (pl.planes[0].slope_deg() - 2.0).abs() < 0.2,
            "{}",
            pl.planes[0].slope_deg()
        );
        let pl = detect(&noisy_roof(|_, _| 10.0), &cfg(), &[0.0]);
        assert_eq!(pl.planes.len(), 1);
        assert_eq!(pl.planes[0].g, [0.0, 0.0]);
    }

    #[test]
    fn a_roof_box_top_is_left_out_of_the_roof_it_stands_on() {
        // A 1.5 x 1.5 m box 1.2 m above the roof: 25 points, under a small plane's 90
        // (6 x `min_points`) and under a quarter of the roof's ~1175.
        let on_box = |x: f64, y: f64| (4.4..5.9).contains(&x) && (3.5..5.0).contains(&y);
        let pts = noisy_roof(|x, y| if on_box(x, y) { 11.2 } else { 10.0 });
        let pl = detect(&pts, &cfg(), &[0.0]);
        assert_eq!(pl.planes.len(), 1);
        assert!((pl.planes[0].z(0.0, 0.0) - 10.0).abs() < 0.005);
        for (i, p) in pts.iter().enumerate() {
            if on_box(p[0], p[1]) {
                assert_eq!(pl.label[i], NONE, "box point {i} on the roof");
            }
        }
    }

    #[test]
    fn gable_gives_two_planes_with_exact_slopes() {
        let mut pts = Vec::new();
        for i in 0..40 {
            for j in 0..30 {
                let (x, y) = (i as f64 * 0.3 + 0.01 * (j % 3) as f64, j as f64 * 0.3);
                let z = 10.0 - 0.5 * (x - 6.0).abs();
                pts.push([x, y, z]);
            }
        }
        let pl = detect(&pts, &cfg(), &[0.0]);
        assert_eq!(pl.planes.len(), 2);
        for p in &pl.planes {
            assert!(
                (p.slope_deg() - 0.5f64.atan().to_degrees()).abs() < 0.5,
                "{}",
                p.slope_deg()
            );
            assert!(p.g[1].abs() < 1e-9);
        }
    }
}
