//! Attributes of a reconstructed solid: point-to-model distances, roof type, per-face
//! area, slope and azimuth.

use nalgebra::{Point3, Vector3};

use crate::geom::predicates::{face_area_vector, seg_point_dist3};
use crate::geom::{Face, Solid, SurfaceKind};

/// Per-face area, slope and azimuth: the one measurement `db` stores and the
/// exporters write.
pub use crate::geom::model::{face_attributes, FaceAttributes};

/// The roof shape, as 3D BAG names them (also the synthetic towns' truth).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum RoofType {
    Flat,
    Shed,
    Gable,
    Hip,
    Pyramid,
    Complex,
}

impl RoofType {
    /// `flat`, `shed`, `gable`, `hip`, `pyramid` or `complex`.
    pub fn as_str(self) -> &'static str {
        match self {
            RoofType::Flat => "flat",
            RoofType::Shed => "shed",
            RoofType::Gable => "gable",
            RoofType::Hip => "hip",
            RoofType::Pyramid => "pyramid",
            RoofType::Complex => "complex",
        }
    }
}

/// A face prepared for distance queries.
struct FaceGeom {
    n: Vector3<f64>,
    p0: Point3<f64>,
    u: Vector3<f64>,
    v: Vector3<f64>,
    rings2d: Vec<Vec<[f64; 2]>>,
    edges: Vec<(Point3<f64>, Point3<f64>)>,
    lo: Point3<f64>,
    hi: Point3<f64>,
}

fn prepare(f: &Face) -> Option<FaceGeom> {
    let a = face_area_vector(f);
    let len = a.norm();
    if len < 1e-12 {
        return None;
    }
    let n = a / len;
    let p0 = *f.exterior.first()?;
    let helper = if n.z.abs() < 0.9 {
        Vector3::new(0.0, 0.0, 1.0)
    } else {
        Vector3::new(1.0, 0.0, 0.0)
    };
    let u = n.cross(&helper).normalize();
    let v = n.cross(&u);
    let mut rings2d = Vec::new();
    let mut edges = Vec::new();
    let mut lo = Point3::new(f64::MAX, f64::MAX, f64::MAX);
    let mut hi = Point3::new(f64::MIN, f64::MIN, f64::MIN);
    for ring in std::iter::once(&f.exterior).chain(f.interiors.iter()) {
        rings2d.push(
            ring.iter()
                .map(|p| [(p - p0).dot(&u), (p - p0).dot(&v)])
                .collect(),
        );
        for i in 0..ring.len() {
            edges.push((ring[i], ring[(i + 1) % ring.len()]));
            for k in 0..3 {
                lo[k] = lo[k].min(ring[i][k]);
                hi[k] = hi[k].max(ring[i][k]);
            }
        }
    }
    Some(FaceGeom {
        n,
        p0,
        u,
        v,
        rings2d,
        edges,
        lo,
        hi,
    })
}

fn inside(p: [f64; 2], rings: &[Vec<[f64; 2]>]) -> bool {
    let mut c = false;
    for ring in rings {
        let n = ring.len();
        for i in 0..n {
            let (a, b) = (ring[i], ring[(i + 1) % n]);
            if (a[1] > p[1]) != (b[1] > p[1])
                && a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]) > p[0]
            {
                c = !c;
            }
        }
    }
    c
}

fn bbox_dist(p: &Point3<f64>, lo: &Point3<f64>, hi: &Point3<f64>) -> f64 {
    let mut s = 0.0;
    for k in 0..3 {
        let d = (lo[k] - p[k]).max(0.0).max(p[k] - hi[k]);
        s += d * d;
    }
    s.sqrt()
}

impl FaceGeom {
    /// The distance of `p` to the face, or `best` when the distance to the face's
    /// plane, a lower bound, is already no less.
    fn dist_below(&self, p: &Point3<f64>, best: f64) -> f64 {
        let d = p - self.p0;
        let h = d.dot(&self.n);
        if h.abs() >= best {
            return best;
        }
        let q = [d.dot(&self.u), d.dot(&self.v)];
        if inside(q, &self.rings2d) {
            return h.abs();
        }
        self.edges
            .iter()
            .map(|(a, b)| seg_point_dist3(p, a, b))
            .fold(f64::MAX, f64::min)
    }
}

/// 3D distance of each point to the nearest face of the solid (walls included).
pub fn distances(solid: &Solid, points: &[Point3<f64>]) -> Vec<f64> {
    // Roofs first: they are usually nearest, which prunes the rest by bounding box.
    let (roofs, others): (Vec<&Face>, Vec<&Face>) = solid
        .faces
        .iter()
        .partition(|f| f.kind == SurfaceKind::Roof);
    let geoms: Vec<FaceGeom> = roofs
        .into_iter()
        .chain(others)
        .filter_map(prepare)
        .collect();
    points
        .iter()
        .map(|p| {
            let mut best = f64::MAX;
            for g in &geoms {
                if bbox_dist(p, &g.lo, &g.hi) >= best {
                    continue;
                }
                best = best.min(g.dist_below(p, best));
            }
            best
        })
        .collect()
}

/// Root mean square of the distances, 0 for none.
pub fn rms(d: &[f64]) -> f64 {
    if d.is_empty() {
        0.0
    } else {
        (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt()
    }
}

/// One roof plane as the classifier sees it: its roof area, slope and downhill
/// azimuth (degrees clockwise from north).
#[derive(Debug, Clone, Copy)]
pub struct PlaneShape {
    pub area: f64,
    pub slope_deg: f64,
    pub azimuth_deg: f64,
}

fn az_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d)
}

/// Roof type from the planes used by the roof and the solid's roof faces.
///
/// Planes under 3% of the roof area are ignored (chimneys, dormers' cheeks). A
/// pyramid and a hip both have four sloped planes in two opposite pairs; a pyramid's
/// highest roof vertices sit at one spot, a hip's along a ridge.
pub fn roof_type(planes: &[PlaneShape], roof: &Solid, flat_slope_deg: f64) -> RoofType {
    let total: f64 = planes.iter().map(|p| p.area).sum();
    let main: Vec<&PlaneShape> = planes.iter().filter(|p| p.area >= 0.03 * total).collect();
    if main.is_empty() || main.iter().all(|p| p.slope_deg < flat_slope_deg) {
        return RoofType::Flat;
    }
    if main.iter().any(|p| p.slope_deg < flat_slope_deg) {
        return RoofType::Complex;
    }
    match main.len() {
        1 => RoofType::Shed,
        2 if az_diff(main[0].azimuth_deg, main[1].azimuth_deg) > 160.0 => RoofType::Gable,
        4 => {
            let mut az: Vec<f64> = main.iter().map(|p| p.azimuth_deg).collect();
            az.sort_by(f64::total_cmp);
            let quarter = (0..4).all(|i| (az_diff(az[i], az[(i + 1) % 4]) - 90.0).abs() < 20.0);
            if !quarter {
                return RoofType::Complex;
            }
            let tops: Vec<Point3<f64>> = roof
                .faces
                .iter()
                .filter(|f| f.kind == SurfaceKind::Roof)
                .flat_map(|f| f.exterior.iter().copied())
                .collect();
            let zmax = tops.iter().map(|p| p.z).fold(f64::MIN, f64::max);
            let high: Vec<&Point3<f64>> = tops.iter().filter(|p| p.z > zmax - 0.1).collect();
            let spread = high
                .iter()
                .flat_map(|a| high.iter().map(move |b| (a.x - b.x).hypot(a.y - b.y)))
                .fold(0.0, f64::max);
            if spread < 0.5 {
                RoofType::Pyramid
            } else {
                RoofType::Hip
            }
        }
        _ => RoofType::Complex,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_opposite_slopes_are_a_gable() {
        let side = |azimuth_deg| PlaneShape {
            area: 50.0,
            slope_deg: 35.0,
            azimuth_deg,
        };
        let planes = [side(90.0), side(270.0)];
        assert_eq!(roof_type(&planes, &Solid::default(), 10.0), RoofType::Gable);
        // A chimney's cheek under 3 % of the roof does not make it complex.
        let cheek = PlaneShape {
            area: 1.0,
            slope_deg: 80.0,
            azimuth_deg: 0.0,
        };
        let with_cheek = [side(90.0), side(270.0), cheek];
        assert_eq!(
            roof_type(&with_cheek, &Solid::default(), 10.0),
            RoofType::Gable
        );
        let flat = [PlaneShape {
            area: 80.0,
            slope_deg: 2.0,
            azimuth_deg: 0.0,
        }];
        assert_eq!(roof_type(&flat, &Solid::default(), 10.0), RoofType::Flat);
    }

    #[test]
    fn a_roof_rising_to_the_east_at_30_degrees_faces_west() {
        let t = 30f64.to_radians().tan();
        let f = Face {
            kind: SurfaceKind::Roof,
            exterior: vec![
                Point3::new(0.0, 0.0, 0.0),
                Point3::new(2.0, 0.0, 2.0 * t),
                Point3::new(2.0, 3.0, 2.0 * t),
                Point3::new(0.0, 3.0, 0.0),
            ],
            interiors: vec![],
        };
        let a = face_attributes(&f);
        assert_eq!(a.kind, SurfaceKind::Roof);
        assert!((a.slope_deg - 30.0).abs() < 1e-9, "{}", a.slope_deg);
        let az = a.azimuth_deg.expect("a sloped face has an azimuth");
        assert!((az - 270.0).abs() < 1e-9, "{az}");
        assert!((a.area - 6.0 / 30f64.to_radians().cos()).abs() < 1e-9);
        let mut level = f.clone();
        for p in &mut level.exterior {
            p.z = 1.0;
        }
        assert_eq!(face_attributes(&level).azimuth_deg, None);
    }
}
