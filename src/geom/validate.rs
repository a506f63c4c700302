//! Validation of solids with val3dity's error numbers.
//!
//! [`validate`] checks one [`Solid`] (one outer shell) the way val3dity checks a
//! `Solid`'s shell: rings (101, 102, 104), polygons (203), then the shell (301, 302,
//! 303, 306, 307). Vertices are identified by their coordinates rounded to
//! [`SNAP_TOL`]; the reconstruction writes bitwise identical coordinates for shared
//! vertices, so nothing is snapped silently. The self-intersection test (306) is the
//! cheap one: every edge of a face against every other face that shares no vertex
//! with it, which finds the intersections 2.5D solids can have (a wall through a
//! roof, a roof below the base), not coplanar overlaps.
//!
//! Called by `recon` on every solid it returns and usable on any solid.

use std::collections::BTreeMap;
use std::fmt;

use nalgebra::{Point3, Vector3};

use super::{Face, Solid};

/// Distance under which two vertices are the same vertex, in metres.
pub const SNAP_TOL: f64 = 1e-6;
/// Consecutive vertices closer than this are reported as 102, in metres.
pub const DUPLICATE_TOL: f64 = 1e-4;
/// Largest distance of a vertex to the face's fitted plane (203), in metres.
pub const PLANARITY_TOL: f64 = 1e-3;

/// One validation error, numbered as val3dity numbers them.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidationError {
    /// val3dity error number (101, 102, 104, 203, 301, 302, 303, 306, 307).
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

type Key = (i64, i64, i64);

fn key(p: &Point3<f64>) -> Key {
    (
        (p.x / SNAP_TOL).round() as i64,
        (p.y / SNAP_TOL).round() as i64,
        (p.z / SNAP_TOL).round() as i64,
    )
}

/// The area vector of a face (Newell), holes subtracting; its length is the area.
pub fn area_vector(face: &Face) -> Vector3<f64> {
    let origin = match face.exterior.first() {
        Some(p) => *p,
        None => return Vector3::zeros(),
    };
    let mut n = Vector3::zeros();
    for ring in std::iter::once(&face.exterior).chain(face.interiors.iter()) {
        for i in 0..ring.len() {
            let a = ring[i] - origin;
            let b = ring[(i + 1) % ring.len()] - origin;
            n += a.cross(&b);
        }
    }
    n * 0.5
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
            Some(area_vector(f).dot(&(p - origin)) / 3.0)
        })
        .sum()
}

/// Face geometry prepared for the pairwise tests.
struct Prepared {
    normal: Vector3<f64>,
    point: Point3<f64>,
    min: Point3<f64>,
    max: Point3<f64>,
    /// Projection axes: the two coordinates kept when dropping the dominant normal axis.
    axes: (usize, usize),
    rings2d: Vec<Vec<[f64; 2]>>,
    keys: Vec<Key>,
}

fn prepare(face: &Face) -> Option<Prepared> {
    let n = area_vector(face);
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
    let mut keys = Vec::new();
    let mut rings2d = Vec::new();
    for ring in std::iter::once(&face.exterior).chain(face.interiors.iter()) {
        let mut r = Vec::with_capacity(ring.len());
        for p in ring {
            for k in 0..3 {
                min[k] = min[k].min(p[k]);
                max[k] = max[k].max(p[k]);
            }
            keys.push(key(p));
            r.push([p[axes.0], p[axes.1]]);
        }
        rings2d.push(r);
    }
    keys.sort_unstable();
    keys.dedup();
    Some(Prepared {
        normal,
        point: face.exterior[0],
        min,
        max,
        axes,
        rings2d,
        keys,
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

fn seg_point_dist(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((p[0] - a[0] - t * dx).powi(2) + (p[1] - a[1] - t * dy).powi(2)).sqrt()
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

fn check_ring(ring: &[Point3<f64>], fi: usize, errors: &mut Vec<ValidationError>) -> bool {
    if ring.len() < 3 {
        errors.push(ValidationError {
            code: 101,
            face: Some(fi),
            message: format!("ring has {} points, needs 3", ring.len()),
            at: None,
        });
        return false;
    }
    let mut ok = true;
    for i in 0..ring.len() {
        let a = &ring[i];
        let b = &ring[(i + 1) % ring.len()];
        if (a - b).norm() < DUPLICATE_TOL {
            errors.push(ValidationError {
                code: 102,
                face: Some(fi),
                message: format!(
                    "consecutive points {} and {} are the same",
                    fmt_pt(a),
                    fmt_pt(b)
                ),
                at: None,
            });
            ok = false;
        }
    }
    ok
}

fn check_self_intersection(prep: &Prepared, face: &Face, fi: usize) -> Option<ValidationError> {
    let rings3d: Vec<&Vec<Point3<f64>>> = std::iter::once(&face.exterior)
        .chain(face.interiors.iter())
        .collect();
    let mut segs: Vec<([f64; 2], [f64; 2], usize, usize)> = Vec::new();
    for (ri, ring) in prep.rings2d.iter().enumerate() {
        for i in 0..ring.len() {
            segs.push((ring[i], ring[(i + 1) % ring.len()], ri, i));
        }
    }
    for i in 0..segs.len() {
        for j in (i + 1)..segs.len() {
            let (a, b, ri, ii) = segs[i];
            let (c, d, rj, jj) = segs[j];
            if ri == rj {
                let n = prep.rings2d[ri].len();
                if jj == (ii + 1) % n || ii == (jj + 1) % n {
                    continue;
                }
            }
            if a[0].max(b[0]) < c[0].min(d[0])
                || c[0].max(d[0]) < a[0].min(b[0])
                || a[1].max(b[1]) < c[1].min(d[1])
                || c[1].max(d[1]) < a[1].min(b[1])
            {
                continue;
            }
            if segments_touch(a, b, c, d) {
                let p = rings3d[ri][ii];
                let q = rings3d[rj][jj];
                return Some(ValidationError {
                    code: 104,
                    face: Some(fi),
                    message: format!(
                        "ring self-intersects: edges from {} and {} meet",
                        fmt_pt(&p),
                        fmt_pt(&q)
                    ),
                    at: None,
                });
            }
        }
    }
    None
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

/// Validates one solid; an empty list means valid.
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
    let mut errors = Vec::new();
    let mut prepared: Vec<Option<Prepared>> = Vec::with_capacity(solid.faces.len());
    for (fi, face) in solid.faces.iter().enumerate() {
        let mut rings_ok = true;
        for ring in std::iter::once(&face.exterior).chain(face.interiors.iter()) {
            rings_ok &= check_ring(ring, fi, &mut errors);
        }
        let prep = if rings_ok { prepare(face) } else { None };
        match &prep {
            None if rings_ok => errors.push(ValidationError {
                code: 203,
                face: Some(fi),
                message: "polygon is degenerate (zero area)".to_string(),
                at: None,
            }),
            Some(pr) => {
                let worst = std::iter::once(&face.exterior)
                    .chain(face.interiors.iter())
                    .flatten()
                    .map(|p| pr.normal.dot(&(p - pr.point)).abs())
                    .fold(0.0, f64::max);
                // The plane through the first vertex may sit off the best fit by up to
                // `worst / 2`; the fitted plane halves the spread.
                let spread = {
                    let ds: Vec<f64> = std::iter::once(&face.exterior)
                        .chain(face.interiors.iter())
                        .flatten()
                        .map(|p| pr.normal.dot(&(p - pr.point)))
                        .collect();
                    let lo = ds.iter().cloned().fold(f64::MAX, f64::min);
                    let hi = ds.iter().cloned().fold(f64::MIN, f64::max);
                    (hi - lo) / 2.0
                };
                if spread.min(worst) > PLANARITY_TOL {
                    errors.push(ValidationError {
                        code: 203,
                        face: Some(fi),
                        message: format!(
                            "polygon is not planar: a vertex lies {:.4} m off its plane",
                            spread
                        ),
                        at: None,
                    });
                }
                if let Some(e) = check_self_intersection(pr, face, fi) {
                    errors.push(e);
                }
            }
            None => {}
        }
        prepared.push(prep);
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

    // Edge use: undirected edge -> (face, forward?) per use.
    let mut edges: BTreeMap<(Key, Key), Vec<(usize, bool)>> = BTreeMap::new();
    let mut coords: BTreeMap<Key, Point3<f64>> = BTreeMap::new();
    for (fi, face) in solid.faces.iter().enumerate() {
        for ring in std::iter::once(&face.exterior).chain(face.interiors.iter()) {
            for i in 0..ring.len() {
                let a = key(&ring[i]);
                let b = key(&ring[(i + 1) % ring.len()]);
                if a == b {
                    continue;
                }
                coords.entry(a).or_insert(ring[i]);
                let (k, fwd) = if a < b {
                    ((a, b), true)
                } else {
                    ((b, a), false)
                };
                edges.entry(k).or_default().push((fi, fwd));
            }
        }
    }
    for ((a, b), uses) in &edges {
        let (pa, pb) = (coords.get(a), coords.get(b));
        let mid = match (pa, pb) {
            (Some(pa), Some(pb)) => Some([(pa.x + pb.x) / 2.0, (pa.y + pb.y) / 2.0]),
            _ => None,
        };
        let name = match (pa, pb) {
            (Some(pa), Some(pb)) => format!("{}-{}", fmt_pt(pa), fmt_pt(pb)),
            _ => "?".to_string(),
        };
        match uses.len() {
            1 => errors.push(ValidationError {
                code: 302,
                face: Some(uses[0].0),
                message: format!("shell not closed: edge {name} used once"),
                at: mid,
            }),
            2 => {
                if uses[0].1 == uses[1].1 {
                    errors.push(ValidationError {
                        code: 307,
                        face: Some(uses[1].0),
                        message: format!(
                            "wrong orientation: edge {name} runs the same way in faces {} and {}",
                            uses[0].0, uses[1].0
                        ),
                        at: mid,
                    });
                }
            }
            n => {
                let fwd = uses.iter().filter(|u| u.1).count();
                if n % 2 == 1 {
                    errors.push(ValidationError {
                        code: 302,
                        face: Some(uses[0].0),
                        message: format!("shell not closed: edge {name} used {n} times"),
                        at: mid,
                    });
                } else if fwd * 2 != n {
                    errors.push(ValidationError {
                        code: 307,
                        face: Some(uses[0].0),
                        message: format!(
                            "wrong orientation: edge {name} used {n} times, {fwd} forward"
                        ),
                        at: mid,
                    });
                } else {
                    errors.push(ValidationError {
                        code: 303,
                        face: Some(uses[0].0),
                        message: format!("non-manifold: edge {name} used {n} times"),
                        at: mid,
                    });
                }
            }
        }
    }

    // Cheap self-intersection: edges of one face piercing another face.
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
            if shares_key(&pi.keys, &pj.keys) {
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

fn shares_key(a: &[Key], b: &[Key]) -> bool {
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
    }

    #[test]
    fn bent_roof_is_203() {
        let mut s = cube();
        s.faces[1].exterior[2].z = 1.01;
        assert!(validate(&s)
            .iter()
            .any(|e| e.code == 203 && e.face == Some(1)));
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
