//! Small geometric predicates and measures the stages share: signed ring area, point
//! in ring, segment-to-point distance and Newell's area vector.
//!
//! One copy of each, so that `recon`, `geom::validate`, `db` and `io` agree to the
//! last bit on what a ring's area or a face's normal is. Plain functions over plain
//! arrays and nalgebra points; no tolerances are hidden in them.

use nalgebra::{Point3, Unit, Vector3};

use super::Face;

/// Signed area of a ring of vertex ids into `verts` (open ring), in m2: positive when
/// the ring runs counter-clockwise.
///
/// ```
/// use tetto::geom::predicates::ring_area;
/// let verts = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]];
/// assert_eq!(ring_area(&[0, 1, 2, 3], &verts), 2.0);
/// assert_eq!(ring_area(&[3, 2, 1, 0], &verts), -2.0);
/// ```
pub fn ring_area(ring: &[usize], verts: &[[f64; 2]]) -> f64 {
    let mut a = 0.0;
    for i in 0..ring.len() {
        let p = verts[ring[i]];
        let q = verts[ring[(i + 1) % ring.len()]];
        a += p[0] * q[1] - q[0] * p[1];
    }
    a / 2.0
}

/// Whether `p` is inside the open ring `ring` (even-odd rule; a point on the boundary
/// may go either way).
///
/// ```
/// use tetto::geom::predicates::point_in_ring;
/// let square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
/// assert!(point_in_ring([0.5, 0.5], &square));
/// assert!(!point_in_ring([1.5, 0.5], &square));
/// ```
pub fn point_in_ring(p: [f64; 2], ring: &[[f64; 2]]) -> bool {
    let mut inside = false;
    let n = ring.len();
    for i in 0..n {
        let a = ring[i];
        let b = ring[(i + 1) % n];
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            if x > p[0] {
                inside = !inside;
            }
        }
    }
    inside
}

/// Parameter of the foot of `p` on the line through `a` and `b` (0 at `a`, 1 at `b`,
/// unclamped); 0 when `a` and `b` coincide.
pub fn seg_point_param(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l2 = dx * dx + dy * dy;
    if l2 > 0.0 {
        ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2
    } else {
        0.0
    }
}

/// Distance from `p` to the closed segment `a b`, in the units of the coordinates.
///
/// ```
/// use tetto::geom::predicates::seg_point_dist;
/// assert_eq!(seg_point_dist([1.0, 2.0], [0.0, 0.0], [3.0, 0.0]), 2.0);
/// assert_eq!(seg_point_dist([-3.0, 4.0], [0.0, 0.0], [3.0, 0.0]), 5.0);
/// ```
pub fn seg_point_dist(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let t = seg_point_param(p, a, b).clamp(0.0, 1.0);
    (p[0] - a[0] - t * dx).hypot(p[1] - a[1] - t * dy)
}

/// Distance from `p` to the closed segment `a b` in 3D, metres.
pub fn seg_point_dist3(p: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>) -> f64 {
    let d = b - a;
    let l2 = d.norm_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(&d) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + d * t)).norm()
}

/// Adds `(a - origin) x (b - origin)` over the edges of an open ring to `n`: twice its
/// area vector. Taking the cross products about a point near the ring keeps the digits.
fn add_cross_sum(n: &mut Vector3<f64>, ring: &[Point3<f64>], origin: Point3<f64>) {
    for i in 0..ring.len() {
        let a = ring[i] - origin;
        let b = ring[(i + 1) % ring.len()] - origin;
        *n += a.cross(&b);
    }
}

/// Newell's area vector of an open ring: its direction is the ring's normal (right-hand
/// rule, so a counter-clockwise ring seen from above points up) and its length is the
/// area enclosed, in m2. Any simple ring works, planar or nearly so.
///
/// ```
/// use nalgebra::Point3;
/// use tetto::geom::predicates::newell_area_vector;
/// let ring = [Point3::new(0., 0., 0.), Point3::new(2., 0., 0.), Point3::new(2., 1., 0.)];
/// assert_eq!(newell_area_vector(&ring), nalgebra::Vector3::new(0.0, 0.0, 1.0));
/// ```
pub fn newell_area_vector(ring: &[Point3<f64>]) -> Vector3<f64> {
    let mut n = Vector3::zeros();
    if let Some(&origin) = ring.first() {
        add_cross_sum(&mut n, ring, origin);
    }
    n * 0.5
}

/// Newell's unit normal of an open ring; `None` when the ring encloses no area.
pub fn newell_normal(ring: &[Point3<f64>]) -> Option<Unit<Vector3<f64>>> {
    Unit::try_new(newell_area_vector(ring), 1e-300)
}

/// The area vector of a face (Newell), holes subtracting: its length is the face's
/// area in m2 and its direction the face's outward normal.
pub fn face_area_vector(face: &Face) -> Vector3<f64> {
    let Some(&origin) = face.exterior.first() else {
        return Vector3::zeros();
    };
    let mut n = Vector3::zeros();
    for ring in std::iter::once(&face.exterior).chain(face.interiors.iter()) {
        add_cross_sum(&mut n, ring, origin);
    }
    n * 0.5
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::SurfaceKind;

    #[test]
    fn face_area_vector_subtracts_holes() {
        let p = |x: f64, y: f64| Point3::new(x, y, 3.0);
        let face = Face {
            kind: SurfaceKind::Roof,
            exterior: vec![p(0., 0.), p(4., 0.), p(4., 4.), p(0., 4.)],
            interiors: vec![vec![p(1., 1.), p(1., 2.), p(2., 2.), p(2., 1.)]],
        };
        assert_eq!(face_area_vector(&face), Vector3::new(0.0, 0.0, 15.0));
        let n = newell_normal(&face.exterior).expect("a square has a normal");
        assert_eq!(n.into_inner(), Vector3::new(0.0, 0.0, 1.0));
        assert!(newell_normal(&[p(0., 0.), p(1., 1.), p(2., 2.)]).is_none());
    }

    #[test]
    fn seg_point_param_is_unclamped() {
        assert_eq!(seg_point_param([3.0, 1.0], [0.0, 0.0], [2.0, 0.0]), 1.5);
        assert_eq!(seg_point_param([3.0, 1.0], [1.0, 1.0], [1.0, 1.0]), 0.0);
    }
}
