//! (E)WKB encoding of tetto's geometries for PostGIS, and decoding of footprints.
//!
//! Writers produce little-endian EWKB: the SRID flag `0x20000000` with the SRID on
//! the outer geometry only, the Z flag `0x80000000` for 3D. Rings are written closed
//! (the first vertex repeated at the end) whether or not the input repeats it, so
//! [`Face`]'s open rings and geo's closed rings give the same bytes.
//!
//! - [`face_to_ewkb`]: one [`Face`] as `POLYGON Z`.
//! - [`solid_to_ewkb`] / [`faces_to_ewkb`]: a solid's faces as `MULTIPOLYGON Z`
//!   (the `tetto.building.geom` contract; see DESIGN.md §4).
//! - [`polygon_to_ewkb`] / [`multipolygon_to_ewkb`]: 2D footprints.
//!
//! [`read_multipolygon`] decodes WKB, EWKB and ISO WKB (`Polygon`, `MultiPolygon`,
//! with Z, M or ZM, which are dropped) of either byte order into a
//! [`geo::MultiPolygon`]. It is used for GeoPackage geometries and for footprints
//! read back from PostGIS (`ST_AsBinary`/`ST_AsEWKB`). Counts are checked against
//! the bytes left before anything is allocated, so hostile input cannot make it
//! allocate more than its own size.

use geo::{Coord, LineString, MultiPolygon, Polygon};
use nalgebra::Point3;

use crate::geom::{Face, Solid};

const WKB_POLYGON: u32 = 3;
const WKB_MULTIPOLYGON: u32 = 6;
const EWKB_Z: u32 = 0x8000_0000;
const EWKB_M: u32 = 0x4000_0000;
const EWKB_SRID: u32 = 0x2000_0000;

/// Why WKB bytes could not be decoded; `offset` is the byte position.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WkbError {
    #[error("wkb: ends at byte {offset}, {needed} more bytes needed")]
    Truncated { offset: usize, needed: usize },
    #[error("wkb: invalid byte order marker {marker} at byte {offset}")]
    ByteOrder { offset: usize, marker: u8 },
    #[error("wkb: geometry type {type_code} at byte {offset} is not a polygon or multipolygon")]
    UnsupportedType { offset: usize, type_code: u32 },
    #[error("wkb: {count} {what} at byte {offset} cannot fit in the {left} bytes left")]
    CountTooLarge {
        offset: usize,
        count: u32,
        what: &'static str,
        left: usize,
    },
    #[error("wkb: {extra} bytes left over after the geometry")]
    TrailingBytes { extra: usize },
}

/// One face as an EWKB `POLYGON Z`, with the SRID when given.
pub fn face_to_ewkb(face: &Face, srid: Option<i32>) -> Vec<u8> {
    let mut out = Vec::with_capacity(face_len(face) + 9);
    header(&mut out, WKB_POLYGON | EWKB_Z, srid);
    face_body(&mut out, face);
    out
}

/// A solid's faces as an EWKB `MULTIPOLYGON Z`.
pub fn solid_to_ewkb(solid: &Solid, srid: Option<i32>) -> Vec<u8> {
    faces_to_ewkb(&solid.faces, srid)
}

/// Faces as an EWKB `MULTIPOLYGON Z` (one polygon per face, in order).
pub fn faces_to_ewkb(faces: &[Face], srid: Option<i32>) -> Vec<u8> {
    let body: usize = faces.iter().map(|f| face_len(f) + 5).sum();
    let mut out = Vec::with_capacity(body + 13);
    header(&mut out, WKB_MULTIPOLYGON | EWKB_Z, srid);
    put_u32(&mut out, faces.len() as u32);
    for face in faces {
        header(&mut out, WKB_POLYGON | EWKB_Z, None);
        face_body(&mut out, face);
    }
    out
}

/// A 2D polygon as EWKB `POLYGON`.
pub fn polygon_to_ewkb(polygon: &Polygon<f64>, srid: Option<i32>) -> Vec<u8> {
    let mut out = Vec::new();
    header(&mut out, WKB_POLYGON, srid);
    polygon_body(&mut out, polygon);
    out
}

/// A 2D multipolygon as EWKB `MULTIPOLYGON`.
pub fn multipolygon_to_ewkb(mp: &MultiPolygon<f64>, srid: Option<i32>) -> Vec<u8> {
    let mut out = Vec::new();
    header(&mut out, WKB_MULTIPOLYGON, srid);
    put_u32(&mut out, mp.0.len() as u32);
    for p in &mp.0 {
        header(&mut out, WKB_POLYGON, None);
        polygon_body(&mut out, p);
    }
    out
}

/// Decodes a (E)WKB `Polygon` or `MultiPolygon` into a multipolygon (a polygon
/// becomes a multipolygon of one), with the EWKB SRID if the bytes carry one.
/// Z and M values are read and dropped.
pub fn read_multipolygon(bytes: &[u8]) -> Result<(MultiPolygon<f64>, Option<i32>), WkbError> {
    let mut r = WkbReader { bytes, pos: 0 };
    let (kind, dims, srid, le) = r.geometry_header()?;
    let mp = match kind {
        WKB_POLYGON => MultiPolygon(vec![r.polygon_body(dims, le)?]),
        WKB_MULTIPOLYGON => {
            let n = r.count(le, 9, "polygons")?;
            let mut polygons = Vec::with_capacity(n);
            for _ in 0..n {
                let offset = r.pos;
                let (k, d, _, le) = r.geometry_header()?;
                if k != WKB_POLYGON {
                    return Err(WkbError::UnsupportedType {
                        offset,
                        type_code: k,
                    });
                }
                polygons.push(r.polygon_body(d, le)?);
            }
            MultiPolygon(polygons)
        }
        other => {
            return Err(WkbError::UnsupportedType {
                offset: 0,
                type_code: other,
            })
        }
    };
    if r.pos != bytes.len() {
        return Err(WkbError::TrailingBytes {
            extra: bytes.len() - r.pos,
        });
    }
    Ok((mp, srid))
}

/// The rings of every polygon of a 3D `Polygon`/`MultiPolygon` (WKB, EWKB or ISO),
/// as read back from `tetto.building` for exports. Rings come as stored: closed.
/// Geometries without Z are an error ([`WkbError::UnsupportedType`]).
pub fn read_polygons_z(bytes: &[u8]) -> Result<Vec<Vec<Vec<Point3<f64>>>>, WkbError> {
    let mut r = WkbReader { bytes, pos: 0 };
    let (kind, dims, _, le, has_z) = r.geometry_header_z()?;
    let polygons = match kind {
        WKB_POLYGON if has_z => vec![r.polygon_body_z(dims, le)?],
        WKB_MULTIPOLYGON if has_z => {
            let n = r.count(le, 9, "polygons")?;
            let mut polygons = Vec::with_capacity(n);
            for _ in 0..n {
                let offset = r.pos;
                let (k, d, _, le, z) = r.geometry_header_z()?;
                if k != WKB_POLYGON || !z {
                    return Err(WkbError::UnsupportedType {
                        offset,
                        type_code: k,
                    });
                }
                polygons.push(r.polygon_body_z(d, le)?);
            }
            polygons
        }
        other => {
            return Err(WkbError::UnsupportedType {
                offset: 0,
                type_code: other,
            })
        }
    };
    if r.pos != bytes.len() {
        return Err(WkbError::TrailingBytes {
            extra: bytes.len() - r.pos,
        });
    }
    Ok(polygons)
}

fn header(out: &mut Vec<u8>, type_code: u32, srid: Option<i32>) {
    out.push(1);
    match srid {
        Some(s) => {
            put_u32(out, type_code | EWKB_SRID);
            out.extend_from_slice(&s.to_le_bytes());
        }
        None => put_u32(out, type_code),
    }
}

fn put_u32(out: &mut Vec<u8>, v: u32) {
    out.extend_from_slice(&v.to_le_bytes());
}

fn put_f64(out: &mut Vec<u8>, v: f64) {
    out.extend_from_slice(&v.to_le_bytes());
}

/// Ring length once closed: open rings get their first vertex appended.
fn closed_len<T: PartialEq>(ring: &[T]) -> usize {
    match (ring.first(), ring.last()) {
        (Some(a), Some(b)) if ring.len() > 1 && a != b => ring.len() + 1,
        _ => ring.len(),
    }
}

fn face_len(face: &Face) -> usize {
    4 + std::iter::once(&face.exterior)
        .chain(&face.interiors)
        .map(|r| 4 + 24 * closed_len(r))
        .sum::<usize>()
}

fn face_body(out: &mut Vec<u8>, face: &Face) {
    put_u32(out, 1 + face.interiors.len() as u32);
    for ring in std::iter::once(&face.exterior).chain(&face.interiors) {
        ring3(out, ring);
    }
}

fn ring3(out: &mut Vec<u8>, ring: &[Point3<f64>]) {
    put_u32(out, closed_len(ring) as u32);
    for p in ring {
        put_f64(out, p.x);
        put_f64(out, p.y);
        put_f64(out, p.z);
    }
    if closed_len(ring) > ring.len() {
        if let Some(p) = ring.first() {
            put_f64(out, p.x);
            put_f64(out, p.y);
            put_f64(out, p.z);
        }
    }
}

fn polygon_body(out: &mut Vec<u8>, p: &Polygon<f64>) {
    let rings: Vec<&LineString<f64>> = std::iter::once(p.exterior())
        .chain(p.interiors())
        .filter(|r| !r.0.is_empty())
        .collect();
    put_u32(out, rings.len() as u32);
    for ring in rings {
        let n = closed_len(&ring.0);
        put_u32(out, n as u32);
        for c in &ring.0 {
            put_f64(out, c.x);
            put_f64(out, c.y);
        }
        if n > ring.0.len() {
            if let Some(c) = ring.0.first() {
                put_f64(out, c.x);
                put_f64(out, c.y);
            }
        }
    }
}

struct WkbReader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl WkbReader<'_> {
    fn take<const N: usize>(&mut self) -> Result<[u8; N], WkbError> {
        let end = self.pos + N;
        let slice = self
            .bytes
            .get(self.pos..end)
            .ok_or_else(|| WkbError::Truncated {
                offset: self.pos,
                needed: end.saturating_sub(self.bytes.len()),
            })?;
        let mut a = [0u8; N];
        a.copy_from_slice(slice);
        self.pos = end;
        Ok(a)
    }

    fn u32(&mut self, le: bool) -> Result<u32, WkbError> {
        let b = self.take::<4>()?;
        Ok(if le {
            u32::from_le_bytes(b)
        } else {
            u32::from_be_bytes(b)
        })
    }

    fn f64(&mut self, le: bool) -> Result<f64, WkbError> {
        let b = self.take::<8>()?;
        Ok(if le {
            f64::from_le_bytes(b)
        } else {
            f64::from_be_bytes(b)
        })
    }

    /// A count of items each at least `min_size` bytes, checked against what is left.
    fn count(&mut self, le: bool, min_size: usize, what: &'static str) -> Result<usize, WkbError> {
        let offset = self.pos;
        let n = self.u32(le)?;
        let left = self.bytes.len() - self.pos;
        if (n as usize).saturating_mul(min_size) > left {
            return Err(WkbError::CountTooLarge {
                offset,
                count: n,
                what,
                left,
            });
        }
        Ok(n as usize)
    }

    /// Byte order, base type, coordinate dimension, SRID.
    fn geometry_header(&mut self) -> Result<(u32, usize, Option<i32>, bool), WkbError> {
        let offset = self.pos;
        let [marker] = self.take::<1>()?;
        let le = match marker {
            0 => false,
            1 => true,
            m => return Err(WkbError::ByteOrder { offset, marker: m }),
        };
        let raw = self.u32(le)?;
        let srid = if raw & EWKB_SRID != 0 {
            Some(self.u32(le)? as i32)
        } else {
            None
        };
        let mut dims = 2;
        if raw & EWKB_Z != 0 {
            dims += 1;
        }
        if raw & EWKB_M != 0 {
            dims += 1;
        }
        let iso = raw & 0x0fff_ffff;
        let (base, iso_dims) = match iso / 1000 {
            0 => (iso, 0),
            1 | 2 => (iso % 1000, 1),
            3 => (iso % 1000, 2),
            _ => {
                return Err(WkbError::UnsupportedType {
                    offset,
                    type_code: raw,
                })
            }
        };
        Ok((base, dims + iso_dims, srid, le))
    }

    /// [`Self::geometry_header`] plus whether the third ordinate is Z (not M).
    fn geometry_header_z(&mut self) -> Result<(u32, usize, Option<i32>, bool, bool), WkbError> {
        let start = self.pos;
        let (base, dims, srid, le) = self.geometry_header()?;
        let raw_at = start + 1;
        let raw_bytes: [u8; 4] = self
            .bytes
            .get(raw_at..raw_at + 4)
            .and_then(|b| b.try_into().ok())
            .unwrap_or([0; 4]);
        let raw = if le {
            u32::from_le_bytes(raw_bytes)
        } else {
            u32::from_be_bytes(raw_bytes)
        };
        let iso = (raw & 0x0fff_ffff) / 1000;
        let has_z = raw & EWKB_Z != 0 || iso == 1 || iso == 3;
        Ok((base, dims, srid, le, has_z))
    }

    fn polygon_body_z(&mut self, dims: usize, le: bool) -> Result<Vec<Vec<Point3<f64>>>, WkbError> {
        let n_rings = self.count(le, 4, "rings")?;
        let mut rings = Vec::with_capacity(n_rings);
        for _ in 0..n_rings {
            let n = self.count(le, 8 * dims, "points")?;
            let mut ring = Vec::with_capacity(n);
            for _ in 0..n {
                let (x, y, z) = (self.f64(le)?, self.f64(le)?, self.f64(le)?);
                for _ in 3..dims {
                    self.f64(le)?;
                }
                ring.push(Point3::new(x, y, z));
            }
            rings.push(ring);
        }
        Ok(rings)
    }

    fn polygon_body(&mut self, dims: usize, le: bool) -> Result<Polygon<f64>, WkbError> {
        let n_rings = self.count(le, 4, "rings")?;
        let mut rings = Vec::with_capacity(n_rings);
        for _ in 0..n_rings {
            let n = self.count(le, 8 * dims, "points")?;
            let mut coords = Vec::with_capacity(n);
            for _ in 0..n {
                let x = self.f64(le)?;
                let y = self.f64(le)?;
                for _ in 2..dims {
                    self.f64(le)?;
                }
                coords.push(Coord { x, y });
            }
            rings.push(LineString(coords));
        }
        let mut it = rings.into_iter();
        let exterior = it.next().unwrap_or_else(|| LineString(Vec::new()));
        Ok(Polygon::new(exterior, it.collect()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::SurfaceKind;
    use geo::polygon;

    fn p3(x: f64, y: f64, z: f64) -> Point3<f64> {
        Point3::new(x, y, z)
    }

    #[test]
    fn a_solid_reads_back_in_3d() {
        let face = Face {
            kind: SurfaceKind::Roof,
            exterior: vec![p3(0.0, 0.0, 5.0), p3(4.0, 0.0, 5.0), p3(4.0, 3.0, 6.5)],
            interiors: vec![],
        };
        let solid = Solid {
            faces: vec![face.clone(), face],
        };
        let polys = read_polygons_z(&solid_to_ewkb(&solid, Some(28992))).unwrap();
        assert_eq!(polys.len(), 2);
        assert_eq!(polys[0][0].len(), 4, "closed ring");
        assert_eq!(polys[1][0][2], p3(4.0, 3.0, 6.5));
        let flat = multipolygon_to_ewkb(
            &MultiPolygon(vec![
                polygon![(x: 0.0, y: 0.0), (x: 1.0, y: 0.0), (x: 1.0, y: 1.0)],
            ]),
            None,
        );
        assert!(read_polygons_z(&flat).is_err(), "2D is refused");
    }

    /// Byte layout checked by hand against the EWKB spec (and `ST_AsEWKB` output).
    #[test]
    fn triangle_polygon_z_bytes_by_hand() {
        let face = Face {
            kind: SurfaceKind::Roof,
            exterior: vec![p3(0.0, 0.0, 1.0), p3(1.0, 0.0, 1.0), p3(0.0, 1.0, 2.0)],
            interiors: vec![],
        };
        let b = face_to_ewkb(&face, Some(28992));
        let mut want = vec![0x01];
        want.extend_from_slice(&[0x03, 0x00, 0x00, 0xa0]); // 3 | Z | SRID
        want.extend_from_slice(&[0x40, 0x71, 0x00, 0x00]); // 28992 = 0x7140
        want.extend_from_slice(&[1, 0, 0, 0]); // one ring
        want.extend_from_slice(&[4, 0, 0, 0]); // four points, closed
        for v in [
            0.0, 0.0, 1.0, 1.0, 0.0, 1.0, 0.0, 1.0, 2.0, 0.0, 0.0, 1.0f64,
        ] {
            want.extend_from_slice(&v.to_le_bytes());
        }
        assert_eq!(b, want);
        assert_eq!(b.len(), 1 + 4 + 4 + 4 + 4 + 4 * 24);
        // 1.0f64 little endian is 00 00 00 00 00 00 f0 3f.
        assert_eq!(&b[17 + 16..17 + 24], &[0, 0, 0, 0, 0, 0, 0xf0, 0x3f]);
    }

    #[test]
    fn multipolygon_z_header_and_inner_polygons_without_srid() {
        let face = |z: f64| Face {
            kind: SurfaceKind::Wall,
            exterior: vec![p3(0.0, 0.0, z), p3(1.0, 0.0, z), p3(1.0, 1.0, z)],
            interiors: vec![],
        };
        let solid = Solid {
            faces: vec![face(0.0), face(1.0)],
        };
        let b = solid_to_ewkb(&solid, Some(2154));
        assert_eq!(&b[..5], &[1, 0x06, 0, 0, 0xa0]);
        assert_eq!(i32::from_le_bytes([b[5], b[6], b[7], b[8]]), 2154);
        assert_eq!(u32::from_le_bytes([b[9], b[10], b[11], b[12]]), 2);
        assert_eq!(&b[13..18], &[1, 0x03, 0, 0, 0x80]);
        let (mp, srid) = read_multipolygon(&b).unwrap();
        assert_eq!(srid, Some(2154));
        assert_eq!(mp.0.len(), 2);
        assert_eq!(mp.0[1].exterior().0.len(), 4);
        assert!(mp.0[1].exterior().is_closed());
    }

    #[test]
    fn face_with_hole_round_trips_in_2d_and_closed_input_is_not_doubled() {
        let ext = vec![
            p3(0.0, 0.0, 5.0),
            p3(10.0, 0.0, 5.0),
            p3(10.0, 10.0, 5.0),
            p3(0.0, 10.0, 5.0),
        ];
        let mut hole = vec![
            p3(2.0, 2.0, 5.0),
            p3(2.0, 4.0, 5.0),
            p3(4.0, 4.0, 5.0),
            p3(4.0, 2.0, 5.0),
        ];
        let open = Face {
            kind: SurfaceKind::Ground,
            exterior: ext.clone(),
            interiors: vec![hole.clone()],
        };
        hole.push(hole[0]);
        let closed = Face {
            kind: SurfaceKind::Ground,
            exterior: ext,
            interiors: vec![hole],
        };
        let a = face_to_ewkb(&open, None);
        assert_eq!(a, face_to_ewkb(&closed, None));
        let (mp, srid) = read_multipolygon(&a).unwrap();
        assert_eq!(srid, None);
        let want = polygon![
            exterior: [(x: 0.0, y: 0.0), (x: 10.0, y: 0.0), (x: 10.0, y: 10.0), (x: 0.0, y: 10.0)],
            interiors: [[(x: 2.0, y: 2.0), (x: 2.0, y: 4.0), (x: 4.0, y: 4.0), (x: 4.0, y: 2.0)]],
        ];
        assert_eq!(mp, MultiPolygon(vec![want]));
    }

    #[test]
    fn footprint_2d_round_trip() {
        let mp = MultiPolygon(vec![
            polygon![(x: 85000.5, y: 447500.25), (x: 85010.0, y: 447500.0), (x: 85010.0, y: 447510.0)],
            polygon![(x: 1.0, y: 1.0), (x: 2.0, y: 1.0), (x: 2.0, y: 2.0), (x: 1.0, y: 2.0)],
        ]);
        let b = multipolygon_to_ewkb(&mp, Some(28992));
        assert_eq!(read_multipolygon(&b).unwrap(), (mp.clone(), Some(28992)));
        let b = polygon_to_ewkb(&mp.0[0], None);
        assert_eq!(
            read_multipolygon(&b).unwrap(),
            (MultiPolygon(vec![mp.0[0].clone()]), None)
        );
    }

    #[test]
    fn reads_big_endian_iso_polygon_z() {
        // ISO WKB POLYGON Z (1003), big endian, one ring of 4 points.
        let mut b = vec![0u8];
        b.extend_from_slice(&1003u32.to_be_bytes());
        b.extend_from_slice(&1u32.to_be_bytes());
        b.extend_from_slice(&4u32.to_be_bytes());
        for (x, y) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (0.0, 0.0)] {
            for v in [x, y, 9.0f64] {
                b.extend_from_slice(&v.to_be_bytes());
            }
        }
        let (mp, _) = read_multipolygon(&b).unwrap();
        assert_eq!(
            mp.0[0].exterior().0,
            vec![
                Coord { x: 0.0, y: 0.0 },
                Coord { x: 1.0, y: 0.0 },
                Coord { x: 0.0, y: 1.0 },
                Coord { x: 0.0, y: 0.0 }
            ]
        );
    }

    #[test]
    fn bad_input_is_an_error() {
        let mp = MultiPolygon(vec![
            polygon![(x: 0.0, y: 0.0), (x: 1.0, y: 0.0), (x: 1.0, y: 1.0)],
        ]);
        let b = multipolygon_to_ewkb(&mp, None);
        for cut in 0..b.len() {
            assert!(read_multipolygon(&b[..cut]).is_err(), "cut at {cut}");
        }
        let mut huge = b.clone();
        huge[5..9].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(matches!(
            read_multipolygon(&huge),
            Err(WkbError::CountTooLarge { .. })
        ));
        let mut point = vec![1u8];
        point.extend_from_slice(&1u32.to_le_bytes());
        point.extend_from_slice(&[0; 16]);
        assert!(matches!(
            read_multipolygon(&point),
            Err(WkbError::UnsupportedType { type_code: 1, .. })
        ));
        let mut trailing = b.clone();
        trailing.push(0);
        assert!(matches!(
            read_multipolygon(&trailing),
            Err(WkbError::TrailingBytes { extra: 1 })
        ));
        assert!(matches!(
            read_multipolygon(&[7, 0, 0, 0, 0]),
            Err(WkbError::ByteOrder { marker: 7, .. })
        ));
    }
}
