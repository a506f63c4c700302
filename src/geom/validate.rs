//! Validation of solids as val3dity 2.6 validates a `Solid`'s shell, with its error
//! numbers and its default tolerances ([`Tolerances::default`]).
//!
//! What is mirrored, read from val3dity's source (`Surface::validate_2d_primitives`,
//! `geomtools.cpp`, `validate_shell.cpp`) and its error documentation:
//! - **Vertices** closer than the snap tolerance (0.001 m) are one vertex; the first
//!   vertex met keeps its coordinates, as val3dity's `add_point` does.
//! - **Rings**: fewer than 3 vertices is 101; two consecutive vertices that are one
//!   vertex is 102; a ring whose projection is not simple (edges meet, or a vertex
//!   repeats) or has no area is 104. A face that fails here is not looked at further.
//! - **Polygons**: every vertex within 0.01 m of the least-squares plane through all of
//!   the face's vertices (203; skipped for triangles, as val3dity skips them); the
//!   rings are projected on that plane: rings that meet are 201, a hole running the
//!   same way as the exterior is 208.
//! - **Normals** (204): each face is triangulated (constrained triangulation of its
//!   projection, holes kept: [`super::triangulate::polygon`]) and the unit normals of
//!   its triangles, from their 3D vertices, are compared. val3dity compares each
//!   triangle with the first one its triangulation lists; which triangle that is
//!   depends on CGAL's face order, so here the test is order-free: the largest angle
//!   between any two triangles of the face must stay within 20 degrees, which is
//!   exactly "val3dity passes whichever triangle comes first". Like val3dity, only
//!   faces with more than one triangle can fail, and only faces valid so far are tried.
//! - **Shell**: fewer than 4 faces is 301; an edge used once (or an odd number of
//!   times) is 302; an edge used more than twice is 303 (val3dity's code for it, not
//!   the 304 its documentation lists); an edge used twice the same way, or a shell
//!   whose faces point inwards, is 307; faces in more than one edge-connected group are
//!   305.
//! - **Self-intersection** (306) is the cheap test: every edge of a face against every
//!   other face that shares no vertex with it, which finds the intersections 2.5D
//!   solids can have (a wall through a roof, a roof below the base), not coplanar
//!   overlaps. val3dity intersects all triangles (CGAL).
//!
//! Not mirrored: 202, 205, 206, 207 (GEOS's polygon validity: duplicated rings, a
//! disconnected interior, holes outside or nested), 303 at vertices (a vertex whose
//! faces form two umbrellas) and 309; the reconstruction builds none of these. val3dity
//! stops at the first level that fails (rings and polygons, then the shell); this
//! reports every level, so the same solids pass.
//!
//! Called by `recon` on every solid it returns and usable on any solid. Coordinates
//! are taken as given; a file written with millimetre integers (CityJSON's transform)
//! is what val3dity reads, and [`quantized`] gives that solid.

use std::collections::BTreeMap;
use std::fmt;

use nalgebra::{Matrix3, Point3, SymmetricEigen, Vector3};
use rustc_hash::FxHashMap;

use super::predicates::{face_area_vector, seg_point_dist};
use super::triangulate;
use super::{Face, Solid};

/// The area vector of a face (Newell), holes subtracting; its length is the area.
pub use super::predicates::face_area_vector as area_vector;

/// val3dity's tolerances, named as its options are.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// `--snap_tol`: vertices closer than this are one vertex, metres.
    pub snap_m: f64,
    /// `--planarity_d2p_tol`: largest distance of a vertex to its face's fitted plane
    /// (203), metres.
    pub planarity_d2p_m: f64,
    /// `--planarity_n_tol`: largest angle between the normals of two triangles of a
    /// face (204), degrees.
    pub planarity_n_deg: f64,
}

impl Default for Tolerances {
    /// val3dity 2.6's defaults: 0.001 m, 0.01 m, 20 degrees.
    fn default() -> Self {
        Tolerances {
            snap_m: 1e-3,
            planarity_d2p_m: 1e-2,
            planarity_n_deg: 20.0,
        }
    }
}

/// One validation error, numbered as val3dity numbers them.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidationError {
    /// val3dity error number (101, 102, 104, 201, 203, 204, 208, 301, 302, 303, 305,
    /// 306, 307).
    pub code: u16,
    /// The face the error is about, when it is about one.
    pub face: Option<usize>,
    /// What is wrong, naming vertices or edges.
    pub message: String,
    /// Where in plan (x, y) the error is, when it is at one edge: its midpoint.
    pub at: Option<[f64; 2]>,
}

impl fmt::Display for ValidationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.face {
            Some(i) => write!(f, "{} face {}: {}", self.code, i, self.message),
            None => write!(f, "{} {}", self.code, self.message),
        }
    }
}

fn fmt_pt(p: &Point3<f64>) -> String {
    format!("({:.3}, {:.3}, {:.3})", p.x, p.y, p.z)
}

fn face_error(code: u16, fi: usize, message: String) -> ValidationError {
    ValidationError {
        code,
        face: Some(fi),
        message,
        at: None,
    }
}

/// Signed volume of a closed shell (positive when faces point outwards), in m3.
pub fn signed_volume(solid: &Solid) -> f64 {
    let origin = match solid.faces.iter().find_map(|f| f.exterior.first()) {
        Some(p) => *p,
        None => return 0.0,
    };
    solid
        .faces
        .iter()
        .filter_map(|f| {
            let p = f.exterior.first()?;
            Some(face_area_vector(f).dot(&(p - origin)) / 3.0)
        })
        .sum()
}

/// The solid as a file with integer coordinates at `scale` metres holds it (CityJSON's
/// transform; 0.001 is millimetres): every coordinate rounded to a multiple of `scale`.
/// val3dity reads and snaps these, so validate this to see what it sees.
pub fn quantized(solid: &Solid, scale: f64) -> Solid {
    let q = |p: &Point3<f64>| p.map(|c| (c / scale).round() * scale);
    Solid {
        faces: solid
            .faces
            .iter()
            .map(|f| Face {
                kind: f.kind,
                exterior: f.exterior.iter().map(q).collect(),
                interiors: f
                    .interiors
                    .iter()
                    .map(|r| r.iter().map(q).collect())
                    .collect(),
            })
            .collect(),
    }
}

/// The solid's vertices after snapping, and its faces' rings as ids into them.
struct Snapped {
    points: Vec<Point3<f64>>,
    /// Per face, per ring (exterior first), vertex ids.
    rings: Vec<Vec<Vec<usize>>>,
    /// Each vertex's place in (x, y, z) order, and the vertex at each place.
    rank: Vec<usize>,
    by_rank: Vec<usize>,
}

/// Merges vertices closer than `tol` (the first one met is kept), as val3dity does
/// while it reads a shell.
fn snap(solid: &Solid, tol: f64) -> Snapped {
    let mut points: Vec<Point3<f64>> = Vec::new();
    let mut grid: FxHashMap<[i64; 3], Vec<usize>> = FxHashMap::default();
    let cell = |p: &Point3<f64>| -> [i64; 3] {
        [
            (p.x / tol).floor() as i64,
            (p.y / tol).floor() as i64,
            (p.z / tol).floor() as i64,
        ]
    };
    let mut add = |p: &Point3<f64>| -> usize {
        let c = cell(p);
        let mut found: Option<usize> = None;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let Some(ids) = grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) else {
                        continue;
                    };
                    for &i in ids {
                        if (points[i] - p).norm_squared() <= tol * tol
                            && found.is_none_or(|f| i < f)
                        {
                            found = Some(i);
                        }
                    }
                }
            }
        }
        found.unwrap_or_else(|| {
            points.push(*p);
            grid.entry(c).or_default().push(points.len() - 1);
            points.len() - 1
        })
    };
    let rings = solid
        .faces
        .iter()
        .map(|f| {
            std::iter::once(&f.exterior)
                .chain(f.interiors.iter())
                .map(|r| r.iter().map(&mut add).collect())
                .collect()
        })
        .collect();
    let mut by_rank: Vec<usize> = (0..points.len()).collect();
    by_rank.sort_by(|&a, &b| {
        let (p, q) = (&points[a], &points[b]);
        p.x.total_cmp(&q.x)
            .then(p.y.total_cmp(&q.y))
            .then(p.z.total_cmp(&q.z))
    });
    let mut rank = vec![0; points.len()];
    for (r, &i) in by_rank.iter().enumerate() {
        rank[i] = r;
    }
    Snapped {
        points,
        rings,
        rank,
        by_rank,
    }
}

/// The least-squares plane through `pts`: centroid and unit normal (the direction of
/// least spread), the normal turned towards `towards`.
fn fitted_plane(pts: &[Point3<f64>], towards: &Vector3<f64>) -> (Point3<f64>, Vector3<f64>) {
    let n = pts.len().max(1) as f64;
    let c = pts.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / n;
    let mut m = Matrix3::zeros();
    for p in pts {
        let d = p.coords - c;
        m += d * d.transpose();
    }
    let eig = SymmetricEigen::new(m);
    let k = eig.eigenvalues.imin();
    let mut normal: Vector3<f64> = eig.eigenvectors.column(k).into_owned();
    if normal.dot(towards) < 0.0 {
        normal = -normal;
    }
    (Point3::from(c), normal)
}

/// An orthonormal basis of the plane with normal `n`, so that (u, v, n) is
/// right-handed: a ring counter-clockwise about `n` is counter-clockwise in (u, v).
fn plane_basis(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let helper = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let u = helper.cross(n).normalize();
    let v = n.cross(&u);
    (u, v)
}

fn signed_area_2d(ring: &[[f64; 2]]) -> f64 {
    let mut a = 0.0;
    for i in 0..ring.len() {
        let (p, q) = (ring[i], ring[(i + 1) % ring.len()]);
        a += p[0] * q[1] - q[0] * p[1];
    }
    a / 2.0
}

/// Checks one face's rings and polygon (101 to 208) on the snapped vertices; returns
/// its projected rings when it passes, for the normals test.
fn check_face(
    fi: usize,
    ids: &[Vec<usize>],
    pts: &[Point3<f64>],
    tol: &Tolerances,
    errors: &mut Vec<ValidationError>,
) -> Option<Vec<Vec<[f64; 2]>>> {
    if let Some(r) = ids.iter().find(|r| r.len() < 3) {
        errors.push(face_error(
            101,
            fi,
            format!("ring has {} points, needs 3", r.len()),
        ));
        return None;
    }
    for r in ids {
        for i in 0..r.len() {
            let (a, b) = (r[i], r[(i + 1) % r.len()]);
            if a == b {
                errors.push(face_error(
                    102,
                    fi,
                    format!("consecutive points at {} are the same", fmt_pt(&pts[a])),
                ));
                return None;
            }
        }
    }
    let all: Vec<Point3<f64>> = ids.iter().flatten().map(|&i| pts[i]).collect();
    let ext: Vec<Point3<f64>> = ids[0].iter().map(|&i| pts[i]).collect();
    let newell = super::predicates::newell_area_vector(&ext);
    let (centre, normal) = fitted_plane(&all, &newell);
    if all.len() > 3 {
        let worst = all
            .iter()
            .map(|p| normal.dot(&(p - centre)).abs())
            .fold(0.0, f64::max);
        if worst > tol.planarity_d2p_m {
            errors.push(face_error(
                203,
                fi,
                format!("polygon is not planar: a vertex lies {worst:.4} m off its fitted plane"),
            ));
            return None;
        }
    }
    let (u, v) = plane_basis(&normal);
    let rings2d: Vec<Vec<[f64; 2]>> = ids
        .iter()
        .map(|r| {
            r.iter()
                .map(|&i| {
                    let d = pts[i] - centre;
                    [d.dot(&u), d.dot(&v)]
                })
                .collect()
        })
        .collect();
    for (ri, r) in rings2d.iter().enumerate() {
        if signed_area_2d(r) == 0.0 || !ring_is_simple(&ids[ri], r) {
            errors.push(face_error(
                104,
                fi,
                format!(
                    "ring {ri} self-intersects or is collapsed to a line (from {})",
                    fmt_pt(&pts[ids[ri][0]])
                ),
            ));
            return None;
        }
    }
    if ids.len() > 1 {
        let outer = signed_area_2d(&rings2d[0]) > 0.0;
        if rings2d[1..]
            .iter()
            .any(|h| (signed_area_2d(h) > 0.0) == outer)
        {
            errors.push(face_error(
                208,
                fi,
                "an interior ring runs the same way as the exterior".to_string(),
            ));
            return None;
        }
        for i in 0..rings2d.len() {
            for j in (i + 1)..rings2d.len() {
                if rings_meet(&rings2d[i], &rings2d[j]) {
                    errors.push(face_error(201, fi, format!("rings {i} and {j} intersect")));
                    return None;
                }
            }
        }
    }
    Some(rings2d)
}

/// Whether a projected ring is simple: no vertex repeats and no two edges that are not
/// neighbours touch.
fn ring_is_simple(ids: &[usize], ring: &[[f64; 2]]) -> bool {
    let mut seen = ids.to_vec();
    seen.sort_unstable();
    seen.dedup();
    if seen.len() != ids.len() {
        return false;
    }
    let n = ring.len();
    for i in 0..n {
        for j in (i + 1)..n {
            if j == i + 1 || (i == 0 && j == n - 1) {
                continue;
            }
            let (a, b) = (ring[i], ring[(i + 1) % n]);
            let (c, d) = (ring[j], ring[(j + 1) % n]);
            if boxes_apart(a, b, c, d) {
                continue;
            }
            if segments_touch(a, b, c, d) {
                return false;
            }
        }
    }
    true
}

/// Whether two rings have a point in common.
fn rings_meet(r: &[[f64; 2]], s: &[[f64; 2]]) -> bool {
    for i in 0..r.len() {
        let (a, b) = (r[i], r[(i + 1) % r.len()]);
        for j in 0..s.len() {
            let (c, d) = (s[j], s[(j + 1) % s.len()]);
            if !boxes_apart(a, b, c, d) && segments_touch(a, b, c, d) {
                return true;
            }
        }
    }
    false
}

fn boxes_apart(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    a[0].max(b[0]) < c[0].min(d[0])
        || c[0].max(d[0]) < a[0].min(b[0])
        || a[1].max(b[1]) < c[1].min(d[1])
        || c[1].max(d[1]) < a[1].min(b[1])
}

/// The triangles of a small face without a triangulation.
#[derive(Debug)]
enum SmallTriangles {
    /// Those [`triangulate::polygon`] gives.
    Exact(Vec<[usize; 3]>),
    /// A quad with nearly cocircular corners (a rectangle): either diagonal is
    /// Delaunay, and the triangulation takes one of the two.
    EitherDiagonal([[usize; 3]; 2], [[usize; 3]; 2]),
}

/// The triangles [`triangulate::polygon`] gives a ring of three vertices or a strictly
/// convex ring of four, without building a triangulation (most faces are wall quads
/// and triangles; the constrained triangulation was a tenth of reconstruction), or
/// `None` for any other ring. The triangles are counter-clockwise, as the
/// triangulation's are.
fn small_polygon_triangles(rings2d: &[Vec<[f64; 2]>]) -> Option<SmallTriangles> {
    let [ring] = rings2d else { return None };
    // Turns smaller than this, against the ring's extent, count as straight.
    let extent = ring
        .iter()
        .flat_map(|p| [(p[0] - ring[0][0]).abs(), (p[1] - ring[0][1]).abs()])
        .fold(0.0, f64::max);
    let eps = 1e-9 * extent * extent;
    match ring.len() {
        3 => {
            let c = orient(ring[0], ring[1], ring[2]);
            if c > eps {
                Some(SmallTriangles::Exact(vec![[0, 1, 2]]))
            } else if c < -eps {
                Some(SmallTriangles::Exact(vec![[0, 2, 1]]))
            } else {
                None
            }
        }
        4 => {
            let turns: Vec<f64> = (0..4)
                .map(|i| orient(ring[i], ring[(i + 1) % 4], ring[(i + 2) % 4]))
                .collect();
            let ccw = if turns.iter().all(|&t| t > eps) {
                true
            } else if turns.iter().all(|&t| t < -eps) {
                false
            } else {
                return None;
            };
            // In-circle determinant of p3 against (p0, p1, p2), positive inside when
            // (p0, p1, p2) is counter-clockwise.
            let [a, b, c, d] = [ring[0], ring[1], ring[2], ring[3]];
            let row = |p: [f64; 2]| {
                let (x, y) = (p[0] - d[0], p[1] - d[1]);
                (x, y, x * x + y * y)
            };
            let (ax, ay, aw) = row(a);
            let (bx, by, bw) = row(b);
            let (cx, cy, cw) = row(c);
            let det =
                ax * (by * cw - bw * cy) - ay * (bx * cw - bw * cx) + aw * (bx * cy - by * cx);
            let det = if ccw { det } else { -det };
            let size = [a, b, c]
                .iter()
                .map(|p| (p[0] - d[0]).powi(2) + (p[1] - d[1]).powi(2))
                .fold(0.0, f64::max);
            let oriented = |tris: [[usize; 3]; 2]| {
                if ccw {
                    tris
                } else {
                    tris.map(|t| [t[0], t[2], t[1]])
                }
            };
            let (across_13, across_02) = (
                oriented([[0, 1, 3], [1, 2, 3]]),
                oriented([[0, 1, 2], [0, 2, 3]]),
            );
            Some(if det.abs() <= 1e-6 * size * size {
                SmallTriangles::EitherDiagonal(across_13, across_02)
            } else if det > 0.0 {
                // p3 inside the circle of (p0, p1, p2): the diagonal is 1-3.
                SmallTriangles::Exact(across_13.to_vec())
            } else {
                SmallTriangles::Exact(across_02.to_vec())
            })
        }
        _ => None,
    }
}

/// The largest angle between the unit normals of two triangles of a face, in degrees
/// (204); `None` when the projection does not triangulate. For a quad whose two
/// diagonals are both Delaunay, the larger of the two angles when it is within
/// `within_deg` (then so is the triangulation's, and the check passes either way);
/// beyond it, the triangulation's.
fn normals_deviation(
    ids: &[Vec<usize>],
    rings2d: &[Vec<[f64; 2]>],
    pts: &[Point3<f64>],
    within_deg: f64,
) -> Option<f64> {
    let flat: Vec<usize> = ids.iter().flatten().copied().collect();
    let worst_deg = |tris: &[[usize; 3]]| {
        let normals: Vec<Vector3<f64>> = tris
            .iter()
            .filter_map(|t| {
                let [a, b, c] = t.map(|k| pts[flat[k]]);
                (b - a).cross(&(c - a)).try_normalize(0.0)
            })
            .collect();
        let mut worst: f64 = 0.0;
        for i in 0..normals.len() {
            for j in (i + 1)..normals.len() {
                let (p, q) = (normals[i], normals[j]);
                worst = worst.max(p.cross(&q).norm().atan2(p.dot(&q)));
            }
        }
        worst.to_degrees()
    };
    let tris = match small_polygon_triangles(rings2d) {
        Some(SmallTriangles::Exact(t)) => t,
        Some(SmallTriangles::EitherDiagonal(a, b)) => {
            let worst = worst_deg(&a).max(worst_deg(&b));
            if worst <= within_deg {
                return Some(worst);
            }
            triangulate::polygon(rings2d).ok()?
        }
        None => triangulate::polygon(rings2d).ok()?,
    };
    Some(worst_deg(&tris))
}

/// Face geometry prepared for the pairwise intersection test (306).
struct Prepared {
    normal: Vector3<f64>,
    point: Point3<f64>,
    min: Point3<f64>,
    max: Point3<f64>,
    /// Projection axes: the two coordinates kept when dropping the dominant normal axis.
    axes: (usize, usize),
    rings2d: Vec<Vec<[f64; 2]>>,
    /// The face's snapped vertex ids, sorted.
    ids: Vec<usize>,
}

fn prepare(face: &Face, ids: &[Vec<usize>]) -> Option<Prepared> {
    let n = face_area_vector(face);
    let len = n.norm();
    if len < 1e-12 {
        return None;
    }
    let normal = n / len;
    let drop = (0..3)
        .max_by(|&a, &b| normal[a].abs().total_cmp(&normal[b].abs()))
        .unwrap_or(2);
    let axes = match drop {
        0 => (1, 2),
        1 => (2, 0),
        _ => (0, 1),
    };
    let mut min = Point3::new(f64::MAX, f64::MAX, f64::MAX);
    let mut max = Point3::new(f64::MIN, f64::MIN, f64::MIN);
    let mut rings2d = Vec::new();
    for ring in std::iter::once(&face.exterior).chain(face.interiors.iter()) {
        let mut r = Vec::with_capacity(ring.len());
        for p in ring {
            for k in 0..3 {
                min[k] = min[k].min(p[k]);
                max[k] = max[k].max(p[k]);
            }
            r.push([p[axes.0], p[axes.1]]);
        }
        rings2d.push(r);
    }
    let mut ids: Vec<usize> = ids.iter().flatten().copied().collect();
    ids.sort_unstable();
    ids.dedup();
    Some(Prepared {
        normal,
        point: face.exterior[0],
        min,
        max,
        axes,
        rings2d,
        ids,
    })
}

fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// Whether closed segments `ab` and `cd` share a point.
fn segments_touch(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let eps = 1e-12;
    let d1 = orient(a, b, c);
    let d2 = orient(a, b, d);
    let d3 = orient(c, d, a);
    let d4 = orient(c, d, b);
    if ((d1 > eps && d2 < -eps) || (d1 < -eps && d2 > eps))
        && ((d3 > eps && d4 < -eps) || (d3 < -eps && d4 > eps))
    {
        return true;
    }
    let on = |p: [f64; 2], q: [f64; 2], r: [f64; 2], o: f64| {
        o.abs() <= eps
            && r[0] >= p[0].min(q[0]) - 1e-9
            && r[0] <= p[0].max(q[0]) + 1e-9
            && r[1] >= p[1].min(q[1]) - 1e-9
            && r[1] <= p[1].max(q[1]) + 1e-9
    };
    on(a, b, c, d1) || on(a, b, d, d2) || on(c, d, a, d3) || on(c, d, b, d4)
}

/// Whether `p` lies strictly inside the polygon (exterior + holes), at least `tol` from
/// its boundary.
fn strictly_inside(p: [f64; 2], rings: &[Vec<[f64; 2]>], tol: f64) -> bool {
    let mut inside = false;
    for ring in rings {
        let n = ring.len();
        for i in 0..n {
            let a = ring[i];
            let b = ring[(i + 1) % n];
            if seg_point_dist(p, a, b) < tol {
                return false;
            }
            if (a[1] > p[1]) != (b[1] > p[1]) {
                let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
                if x > p[0] {
                    inside = !inside;
                }
            }
        }
    }
    inside
}

/// Whether an edge of face `a` pierces the interior of face `b`.
fn edge_pierces(fa: &Face, b: &Prepared) -> Option<Point3<f64>> {
    for ring in std::iter::once(&fa.exterior).chain(fa.interiors.iter()) {
        for i in 0..ring.len() {
            let p = ring[i];
            let q = ring[(i + 1) % ring.len()];
            let dp = b.normal.dot(&(p - b.point));
            let dq = b.normal.dot(&(q - b.point));
            if !((dp > 1e-6 && dq < -1e-6) || (dp < -1e-6 && dq > 1e-6)) {
                continue;
            }
            let t = dp / (dp - dq);
            let x = p + (q - p) * t;
            let x2 = [x[b.axes.0], x[b.axes.1]];
            if strictly_inside(x2, &b.rings2d, 1e-6) {
                return Some(x);
            }
        }
    }
    None
}

/// Validates one solid with val3dity's default tolerances; an empty list means valid.
///
/// # Examples
///
/// ```
/// use tetto::geom::{validate::validate, Face, Solid, SurfaceKind};
/// use nalgebra::Point3;
/// let p = |x: f64, y: f64, z: f64| Point3::new(x, y, z);
/// let quad = |kind, v: [Point3<f64>; 4]| Face { kind, exterior: v.to_vec(), interiors: vec![] };
/// let (a, b, c, d) = (p(0., 0., 0.), p(1., 0., 0.), p(1., 1., 0.), p(0., 1., 0.));
/// let (e, f, g, h) = (p(0., 0., 1.), p(1., 0., 1.), p(1., 1., 1.), p(0., 1., 1.));
/// let cube = Solid { faces: vec![
///     quad(SurfaceKind::Ground, [a, d, c, b]), quad(SurfaceKind::Roof, [e, f, g, h]),
///     quad(SurfaceKind::Wall, [a, b, f, e]), quad(SurfaceKind::Wall, [b, c, g, f]),
///     quad(SurfaceKind::Wall, [c, d, h, g]), quad(SurfaceKind::Wall, [d, a, e, h]),
/// ]};
/// assert!(validate(&cube).is_empty());
/// let mut open = cube.clone();
/// open.faces.pop();
/// assert!(validate(&open).iter().any(|e| e.code == 302));
/// ```
pub fn validate(solid: &Solid) -> Vec<ValidationError> {
    validate_with(solid, &Tolerances::default())
}

/// Validates one solid with the given tolerances; an empty list means valid.
pub fn validate_with(solid: &Solid, tol: &Tolerances) -> Vec<ValidationError> {
    let snapped = snap(solid, tol.snap_m);
    let mut errors = Vec::new();
    for (fi, ids) in snapped.rings.iter().enumerate() {
        let Some(rings2d) = check_face(fi, ids, &snapped.points, tol, &mut errors) else {
            continue;
        };
        if let Some(dev) = normals_deviation(ids, &rings2d, &snapped.points, tol.planarity_n_deg) {
            if dev > tol.planarity_n_deg {
                errors.push(face_error(
                    204,
                    fi,
                    format!(
                        "normals of two triangles deviate {dev:.1} degrees (tolerance {})",
                        tol.planarity_n_deg
                    ),
                ));
            }
        }
    }
    if solid.faces.len() < 4 {
        errors.push(ValidationError {
            code: 301,
            face: None,
            message: format!("shell has {} faces, needs 4", solid.faces.len()),
            at: None,
        });
        return errors;
    }
    check_edges(&snapped, &mut errors);
    check_components(&snapped, &mut errors);
    let prepared: Vec<Option<Prepared>> = solid
        .faces
        .iter()
        .zip(&snapped.rings)
        .map(|(f, ids)| prepare(f, ids))
        .collect();
    check_intersections(solid, &prepared, &mut errors);
    if errors.is_empty() {
        let v = signed_volume(solid);
        if v <= 0.0 {
            errors.push(ValidationError {
                code: 307,
                face: None,
                message: format!(
                    "wrong orientation: faces point inwards (signed volume {v:.3} m3)"
                ),
                at: None,
            });
        }
    }
    errors
}

/// Undirected edge, as the vertices' ranks in (x, y, z) order -> (face, runs from the
/// lower rank?) per use. The order is the coordinates', so the first error reported
/// at an edge does not depend on the order the faces came in.
type EdgeUses = BTreeMap<(usize, usize), Vec<(usize, bool)>>;

fn edge_uses(snapped: &Snapped) -> EdgeUses {
    let rank = &snapped.rank;
    let mut edges: EdgeUses = BTreeMap::new();
    for (fi, rings) in snapped.rings.iter().enumerate() {
        for ring in rings {
            for i in 0..ring.len() {
                let (a, b) = (rank[ring[i]], rank[ring[(i + 1) % ring.len()]]);
                if a == b {
                    continue;
                }
                let (k, fwd) = if a < b {
                    ((a, b), true)
                } else {
                    ((b, a), false)
                };
                edges.entry(k).or_default().push((fi, fwd));
            }
        }
    }
    edges
}

/// 302, 303 and 307 from how often, and which way, each edge is used.
fn check_edges(snapped: &Snapped, errors: &mut Vec<ValidationError>) {
    for ((a, b), uses) in &edge_uses(snapped) {
        let (pa, pb) = (
            &snapped.points[snapped.by_rank[*a]],
            &snapped.points[snapped.by_rank[*b]],
        );
        let n = uses.len();
        // A good edge (two uses, opposite ways) is most of them: no name to format.
        if n == 2 && uses[0].1 != uses[1].1 {
            continue;
        }
        let mid = Some([(pa.x + pb.x) / 2.0, (pa.y + pb.y) / 2.0]);
        let name = format!("{}-{}", fmt_pt(pa), fmt_pt(pb));
        let fwd = uses.iter().filter(|u| u.1).count();
        let (code, face, message) = match n {
            2 => (
                307,
                uses[1].0,
                format!(
                    "wrong orientation: edge {name} runs the same way in faces {} and {}",
                    uses[0].0, uses[1].0
                ),
            ),
            1 => (
                302,
                uses[0].0,
                format!("shell not closed: edge {name} used once"),
            ),
            n if n % 2 == 1 => (
                302,
                uses[0].0,
                format!("shell not closed: edge {name} used {n} times"),
            ),
            n if fwd * 2 != n => (
                307,
                uses[0].0,
                format!("wrong orientation: edge {name} used {n} times, {fwd} forward"),
            ),
            n => (
                303,
                uses[0].0,
                format!("non-manifold: edge {name} used {n} times"),
            ),
        };
        errors.push(ValidationError {
            code,
            face: Some(face),
            message,
            at: mid,
        });
    }
}

/// 305: faces that no chain of shared edges connects to face 0.
fn check_components(snapped: &Snapped, errors: &mut Vec<ValidationError>) {
    let nf = snapped.rings.len();
    let mut sets = super::union_find::UnionFind::new(nf);
    for uses in edge_uses(snapped).values() {
        for w in uses.windows(2) {
            sets.union(w[0].0, w[1].0);
        }
    }
    let groups = (0..nf).filter(|&i| sets.find(i) == i).count();
    if groups > 1 {
        errors.push(ValidationError {
            code: 305,
            face: None,
            message: format!("shell has {groups} connected components"),
            at: None,
        });
    }
}

/// 306, the cheap way: edges of one face piercing another face it shares no vertex with.
fn check_intersections(
    solid: &Solid,
    prepared: &[Option<Prepared>],
    errors: &mut Vec<ValidationError>,
) {
    for i in 0..prepared.len() {
        let Some(pi) = &prepared[i] else { continue };
        for (j, pj) in prepared.iter().enumerate() {
            if i == j {
                continue;
            }
            let Some(pj) = pj else { continue };
            if (0..3).any(|k| pi.max[k] < pj.min[k] - 1e-9 || pj.max[k] < pi.min[k] - 1e-9) {
                continue;
            }
            if shares_id(&pi.ids, &pj.ids) {
                continue;
            }
            if let Some(x) = edge_pierces(&solid.faces[i], pj) {
                errors.push(ValidationError {
                    code: 306,
                    face: Some(j),
                    message: format!(
                        "shell self-intersects: an edge of face {i} crosses it at {}",
                        fmt_pt(&x)
                    ),
                    at: None,
                });
                break;
            }
        }
    }
}

fn shares_id(a: &[usize], b: &[usize]) -> bool {
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        match a[i].cmp(&b[j]) {
            std::cmp::Ordering::Less => i += 1,
            std::cmp::Ordering::Greater => j += 1,
            std::cmp::Ordering::Equal => return true,
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::SurfaceKind;

    /// Triangles as sets of counter-clockwise index triples, each rotated to start
    /// at its smallest index.
    fn canonical(tris: &[[usize; 3]]) -> Vec<[usize; 3]> {
        let mut out: Vec<[usize; 3]> = tris
            .iter()
            .map(|t| {
                let k = (0..3).min_by_key(|&k| t[k]).unwrap_or(0);
                [t[k], t[(k + 1) % 3], t[(k + 2) % 3]]
            })
            .collect();
        out.sort_unstable();
        out
    }

    #[test]
    fn small_faces_get_the_triangles_of_the_constrained_triangulation() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let (mut quads_decided, mut rectangles) = (0, 0);
        for case in 0..4000 {
            let n = 3 + case % 2;
            // Corners at increasing angles around a centre (convex), at random radii
            // (not always convex), in either orientation; a rectangle now and then.
            let mut ring: Vec<[f64; 2]> = if case % 50 == 0 {
                vec![[0.0, 0.0], [7.5, 0.0], [7.5, 3.2], [0.0, 3.2]]
            } else {
                let mut angles: Vec<f64> = (0..n)
                    .map(|_| rng.random::<f64>() * std::f64::consts::TAU)
                    .collect();
                angles.sort_by(f64::total_cmp);
                angles
                    .iter()
                    .map(|a| {
                        let r = 1.0 + 9.0 * rng.random::<f64>();
                        [85_000.0 + r * a.cos(), 446_000.0 + r * a.sin()]
                    })
                    .collect()
            };
            if case % 3 == 0 {
                ring.reverse();
            }
            let rings = vec![ring];
            let cdt = || canonical(&triangulate::polygon(&rings).expect("a simple ring"));
            match small_polygon_triangles(&rings) {
                Some(SmallTriangles::Exact(fast)) => {
                    quads_decided += usize::from(n == 4);
                    assert_eq!(canonical(&fast), cdt(), "case {case}: {rings:?}");
                }
                Some(SmallTriangles::EitherDiagonal(a, b)) => {
                    rectangles += 1;
                    let got = cdt();
                    assert!(
                        got == canonical(&a) || got == canonical(&b),
                        "case {case}: {rings:?}"
                    );
                }
                None => {}
            }
        }
        assert!(
            quads_decided > 1000,
            "{quads_decided} quads took the fast path"
        );
        assert_eq!(rectangles, 80, "the rectangles have two Delaunay diagonals");
    }

    fn p(x: f64, y: f64, z: f64) -> Point3<f64> {
        Point3::new(x, y, z)
    }

    fn face(kind: SurfaceKind, v: &[Point3<f64>]) -> Face {
        Face {
            kind,
            exterior: v.to_vec(),
            interiors: vec![],
        }
    }

    fn cube() -> Solid {
        let (a, b, c, d) = (p(0., 0., 0.), p(1., 0., 0.), p(1., 1., 0.), p(0., 1., 0.));
        let (e, f, g, h) = (p(0., 0., 1.), p(1., 0., 1.), p(1., 1., 1.), p(0., 1., 1.));
        Solid {
            faces: vec![
                face(SurfaceKind::Ground, &[a, d, c, b]),
                face(SurfaceKind::Roof, &[e, f, g, h]),
                face(SurfaceKind::Wall, &[a, b, f, e]),
                face(SurfaceKind::Wall, &[b, c, g, f]),
                face(SurfaceKind::Wall, &[c, d, h, g]),
                face(SurfaceKind::Wall, &[d, a, e, h]),
            ],
        }
    }

    #[test]
    fn unit_cube_is_valid_with_volume_one() {
        assert!(validate(&cube()).is_empty());
        assert!((signed_volume(&cube()) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn inverted_cube_is_307() {
        let mut s = cube();
        for f in &mut s.faces {
            f.exterior.reverse();
        }
        let e = validate(&s);
        assert_eq!(e.len(), 1);
        assert_eq!(e[0].code, 307);
    }

    #[test]
    fn one_flipped_face_is_307() {
        let mut s = cube();
        s.faces[3].exterior.reverse();
        assert!(validate(&s).iter().all(|e| e.code == 307));
        assert!(!validate(&s).is_empty());
    }

    #[test]
    fn missing_face_is_302_naming_the_edge() {
        let mut s = cube();
        s.faces.remove(5);
        let e = validate(&s);
        assert!(e.iter().all(|e| e.code == 302));
        assert_eq!(e.len(), 4);
        assert!(e[0].to_string().starts_with("302 face"));
        assert!(e[0].to_string().contains("used once"));
        // The edge is named by its two end points (cargo mutants: an empty point
        // format went unnoticed).
        for err in &e {
            let text = err.to_string();
            assert!(text.contains("edge (") && text.contains(")-("), "{text}");
            assert!(text.contains(".000, "), "{text}");
        }
    }

    #[test]
    fn bent_roof_is_203_beyond_a_centimetre_from_its_fitted_plane() {
        // One corner up by d puts every corner d/4 off the least-squares plane.
        let mut s = cube();
        s.faces[1].exterior[2].z = 1.03;
        assert!(!validate(&s).iter().any(|e| e.code == 203));
        s.faces[1].exterior[2].z = 1.05;
        assert!(validate(&s)
            .iter()
            .any(|e| e.code == 203 && e.face == Some(1)));
    }

    /// A 10 x 10 m roof at z = 1 whose front edge has a vertex 2 cm from its neighbours,
    /// `bulge` metres out of line and `lift` metres above the plane.
    fn roof_with_kink(bulge: f64, lift: f64) -> Face {
        face(
            SurfaceKind::Roof,
            &[
                p(0., 0., 1.),
                p(4.98, 0., 1.),
                p(5.0, -bulge, 1.0 + lift),
                p(5.02, 0., 1.),
                p(10., 0., 1.),
                p(10., 10., 1.),
                p(0., 10., 1.),
            ],
        )
    }

    #[test]
    fn a_near_collinear_vertex_off_the_plane_is_204_not_203() {
        let codes = |f: Face| -> Vec<u16> {
            let mut s = cube();
            s.faces[1] = f;
            validate(&s)
                .into_iter()
                .filter(|e| e.face == Some(1) && e.code < 300)
                .map(|e| e.code)
                .collect()
        };
        // 0.8 mm above the plane, 0.5 mm out of line: the sliver tilts ~58 degrees.
        assert_eq!(codes(roof_with_kink(5e-4, 8e-4)), vec![204]);
        // The same kink in the plane, or well out of line, is fine.
        assert!(codes(roof_with_kink(5e-4, 0.0)).is_empty());
        assert!(codes(roof_with_kink(0.05, 8e-4)).is_empty());
    }

    #[test]
    fn vertices_within_the_snap_tolerance_are_one_vertex() {
        let mut s = cube();
        s.faces[1].exterior.insert(1, p(0.0005, 0., 1.));
        assert!(validate(&s)
            .iter()
            .any(|e| e.code == 102 && e.face == Some(1)));
        let tight = Tolerances {
            snap_m: 1e-4,
            ..Tolerances::default()
        };
        assert!(!validate_with(&s, &tight).iter().any(|e| e.code == 102));
    }

    #[test]
    fn vertices_within_the_snap_tolerance_merge_across_a_grid_cell_boundary() {
        // The corner at (1, 1, 1) as the roof has it, 0.7 mm from the walls' copy and in
        // the neighbouring 1 mm grid cell (cargo mutants: looking up the wrong
        // neighbour cells left the two apart and survived).
        let mut s = cube();
        let (roof, wall) = (p(0.9996, 1., 1.), p(1.0003, 1., 1.));
        for (i, f) in s.faces.iter_mut().enumerate() {
            for v in &mut f.exterior {
                if *v == p(1., 1., 1.) {
                    *v = if i == 1 { roof } else { wall };
                }
            }
        }
        assert!(validate(&s).is_empty(), "{:?}", validate(&s));
    }

    #[test]
    fn holes_touching_or_running_the_wrong_way_are_201_and_208() {
        let ground = |hole: Vec<Point3<f64>>| -> Vec<u16> {
            let mut s = cube();
            s.faces[1].interiors = vec![hole];
            validate(&s)
                .into_iter()
                .filter(|e| e.face == Some(1) && e.code < 300)
                .map(|e| e.code)
                .collect()
        };
        let cw = vec![
            p(0.2, 0.2, 1.),
            p(0.2, 0.4, 1.),
            p(0.4, 0.4, 1.),
            p(0.4, 0.2, 1.),
        ];
        assert!(ground(cw.clone()).is_empty());
        let ccw: Vec<Point3<f64>> = cw.iter().rev().copied().collect();
        assert_eq!(ground(ccw), vec![208]);
        let touching = vec![
            p(0.0, 0.2, 1.),
            p(0.2, 0.4, 1.),
            p(0.4, 0.4, 1.),
            p(0.4, 0.2, 1.),
        ];
        assert_eq!(ground(touching), vec![201]);
    }

    #[test]
    fn two_separate_cubes_are_305() {
        let mut s = cube();
        let mut t = cube();
        for f in &mut t.faces {
            for v in &mut f.exterior {
                *v += Vector3::new(3.0, 0.0, 0.0);
            }
        }
        s.faces.extend(t.faces);
        let e = validate(&s);
        assert_eq!(e.iter().map(|e| e.code).collect::<Vec<_>>(), vec![305]);
    }

    #[test]
    fn bow_tie_is_104_and_duplicate_is_102() {
        let mut s = cube();
        s.faces[1].exterior = vec![p(0., 0., 1.), p(1., 1., 1.), p(1., 0., 1.), p(0., 0.5, 1.)];
        assert!(validate(&s).iter().any(|e| e.code == 104));
        let mut s = cube();
        s.faces[1].exterior.insert(1, p(0., 0., 1.));
        assert!(validate(&s).iter().any(|e| e.code == 102));
        let mut s = cube();
        s.faces[1].exterior.truncate(2);
        assert!(validate(&s).iter().any(|e| e.code == 101));
        assert!(validate(&Solid {
            faces: vec![cube().faces[0].clone()]
        })
        .iter()
        .any(|e| e.code == 301));
    }

    #[test]
    fn two_cubes_through_each_other_are_306() {
        let mut s = cube();
        let mut t = cube();
        for f in &mut t.faces {
            for v in &mut f.exterior {
                *v += Vector3::new(0.5, 0.5, 0.5);
            }
        }
        s.faces.extend(t.faces);
        assert!(validate(&s).iter().any(|e| e.code == 306));
    }
}
