//! The result model every layer speaks: the measured attributes of a face
//! ([`FaceAttributes`], computed once by [`face_attributes`]) and a stored building
//! as the exporters read it ([`ExportBuilding`]).
//!
//! `recon` measures the faces of the best solid, `db` stores those measurements in
//! `tetto.surface` and reads buildings back as [`ExportBuilding`]s, and `io::cityjson`
//! and `io::obj` write them; none of them needs to know the others.
//!
//! Conventions (those of `tetto.surface`): area in m2 with holes subtracted; slope in
//! degrees from horizontal, 0..=90, whichever way the face looks (a roof, a wall and a
//! base alike); azimuth in degrees clockwise from north of the direction the face looks
//! (downhill for a roof), `None` when the face is flatter than [`FLAT_SLOPE_DEG`].

use geo::MultiPolygon;
use serde_json::{Map, Value};

use super::validate::area_vector;
use super::{Face, Solid, SurfaceKind};

/// Below this slope (degrees) a face is horizontal and has no azimuth.
pub const FLAT_SLOPE_DEG: f64 = 0.1;

/// Area, slope and orientation of one face.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaceAttributes {
    pub kind: SurfaceKind,
    /// m2, holes subtracted.
    pub area: f64,
    /// Degrees from horizontal, 0..=90.
    pub slope_deg: f64,
    /// Direction the face looks, degrees clockwise from north; `None` when it is
    /// flatter than [`FLAT_SLOPE_DEG`].
    pub azimuth_deg: Option<f64>,
}

/// Measures a planar face from its area vector (Newell's method, so any simple ring
/// works). A degenerate face has area 0, slope 0 and no azimuth.
pub fn face_attributes(face: &Face) -> FaceAttributes {
    let a = area_vector(face);
    let area = a.norm();
    let (slope_deg, azimuth_deg) = if area > 0.0 {
        let n = a / area;
        let slope = n.z.abs().min(1.0).acos().to_degrees();
        let azimuth =
            (slope >= FLAT_SLOPE_DEG).then(|| n.x.atan2(n.y).to_degrees().rem_euclid(360.0));
        (slope, azimuth)
    } else {
        (0.0, None)
    };
    FaceAttributes {
        kind: face.kind,
        area,
        slope_deg,
        azimuth_deg,
    }
}

/// The semantic kind a face of a stored 2.5D solid has by its outward normal: facing
/// up is roof, facing down is ground, (nearly) vertical or degenerate is wall.
pub fn kind_by_normal(face: &Face) -> SurfaceKind {
    let a = area_vector(face);
    let len = a.norm();
    if len == 0.0 {
        return SurfaceKind::Wall;
    }
    let nz = a.z / len;
    if nz > 0.1 {
        SurfaceKind::Roof
    } else if nz < -0.1 {
        SurfaceKind::Ground
    } else {
        SurfaceKind::Wall
    }
}

/// A stored building as the exporters see it: the footprint, its ground height, the
/// solids reconstructed for it and its attributes.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportBuilding {
    /// `tetto.footprint.id`.
    pub id: i64,
    /// `tetto.footprint.ref`, the CityObject id. Unique within a file.
    pub reference: String,
    pub footprint: MultiPolygon<f64>,
    /// Height of the LoD0 footprint surface.
    pub ground_z: f64,
    /// `(lod, solid)`, e.g. `("2.2", solid)`, in output order.
    pub lods: Vec<(String, Solid)>,
    pub attributes: Map<String, Value>,
    /// Faces whose measurements are written with them (e.g. roof slope and azimuth).
    pub face_attributes: Vec<LodFaceAttributes>,
}

/// The measurements of one face of one LoD's solid.
#[derive(Debug, Clone, PartialEq)]
pub struct LodFaceAttributes {
    /// The LoD as in [`ExportBuilding::lods`].
    pub lod: String,
    /// Index into that solid's faces.
    pub face: usize,
    pub attributes: FaceAttributes,
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point3;

    fn face(kind: SurfaceKind, pts: &[[f64; 3]]) -> Face {
        Face {
            kind,
            exterior: pts.iter().map(|p| Point3::new(p[0], p[1], p[2])).collect(),
            interiors: Vec::new(),
        }
    }

    #[test]
    fn a_south_facing_roof_has_its_slope_and_azimuth() {
        // Rises northwards by 1 m over 1 m: 45 degrees, downhill towards the south.
        let f = face(
            SurfaceKind::Roof,
            &[
                [0.0, 0.0, 0.0],
                [2.0, 0.0, 0.0],
                [2.0, 1.0, 1.0],
                [0.0, 1.0, 1.0],
            ],
        );
        let s = face_attributes(&f);
        assert!((s.area - 2.0 * 2f64.sqrt()).abs() < 1e-9, "{s:?}");
        assert!((s.slope_deg - 45.0).abs() < 1e-9, "{s:?}");
        assert!((s.azimuth_deg.unwrap() - 180.0).abs() < 1e-9, "{s:?}");
        assert_eq!(kind_by_normal(&f), SurfaceKind::Roof);
    }

    #[test]
    fn a_flat_face_has_no_azimuth_and_holes_reduce_its_area() {
        let mut f = face(
            SurfaceKind::Ground,
            &[
                [0.0, 0.0, 5.0],
                [0.0, 4.0, 5.0],
                [4.0, 4.0, 5.0],
                [4.0, 0.0, 5.0],
            ],
        );
        f.interiors.push(
            [
                [1.0, 1.0, 5.0],
                [2.0, 1.0, 5.0],
                [2.0, 2.0, 5.0],
                [1.0, 2.0, 5.0],
            ]
            .iter()
            .map(|p| Point3::new(p[0], p[1], p[2]))
            .collect(),
        );
        let s = face_attributes(&f);
        assert_eq!(s.azimuth_deg, None);
        assert!(s.slope_deg.abs() < 1e-9);
        assert!((s.area - 15.0).abs() < 1e-9);
        assert_eq!(kind_by_normal(&f), SurfaceKind::Ground);
    }

    #[test]
    fn a_base_tilted_with_the_terrain_measures_its_slope_from_horizontal() {
        // A base (clockwise seen from above, so looking down) on terrain rising 1 m
        // over 10 m to the east: slope atan(0.1) from horizontal, its normal leaning
        // east.
        let f = face(
            SurfaceKind::Ground,
            &[
                [0.0, 0.0, 0.0],
                [0.0, 10.0, 0.0],
                [10.0, 10.0, 1.0],
                [10.0, 0.0, 1.0],
            ],
        );
        let s = face_attributes(&f);
        assert!(
            (s.slope_deg - 0.1f64.atan().to_degrees()).abs() < 1e-9,
            "{s:?}"
        );
        assert!((s.azimuth_deg.unwrap() - 90.0).abs() < 1e-9, "{s:?}");
    }

    #[test]
    fn a_wall_is_vertical_and_looks_out() {
        let f = face(
            SurfaceKind::Wall,
            &[
                [0.0, 0.0, 0.0],
                [0.0, 0.0, 3.0],
                [0.0, 2.0, 3.0],
                [0.0, 2.0, 0.0],
            ],
        );
        let s = face_attributes(&f);
        assert!((s.slope_deg - 90.0).abs() < 1e-9, "{s:?}");
        assert!((s.azimuth_deg.unwrap() - 270.0).abs() < 1e-9, "{s:?}");
        assert!((s.area - 6.0).abs() < 1e-9, "{s:?}");
        assert_eq!(kind_by_normal(&f), SurfaceKind::Wall);
    }
}
