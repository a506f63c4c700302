//! Loading what a claimed batch needs: footprints, their packed points and the raw DTM
//! tiles under them, in three queries for the whole batch (`sql/building_inputs_*.sql`),
//! sent together on one connection so they pipeline.
//!
//! Footprints arrive as WKB and are decoded by a minimal reader here (2D Polygon and
//! MultiPolygon, either byte order; Z/M ordinates are dropped); `geom::wkb` is being
//! written elsewhere and should replace it when it lands. DTM tiles stay raw (PostGIS
//! raster WKB): decoding them is the terrain module's business.

use std::collections::BTreeMap;
use std::sync::Arc;

use geo::{Coord, LineString, MultiPolygon, Polygon};
use tokio_postgres::types::{ToSql, Type};
use tokio_postgres::Client;

use super::points::unpack_into;
use super::DbError;
use crate::geom::LidarPoint;

const INPUTS_FOOTPRINT: &str = include_str!("../../sql/building_inputs_footprint.sql");
const INPUTS_POINTS: &str = include_str!("../../sql/building_inputs_points.sql");
const INPUTS_DTM: &str = include_str!("../../sql/building_inputs_dtm.sql");

/// A raw DTM tile as stored (`rast::bytea`, PostGIS raster WKB), shared between the
/// buildings of a batch that lie on it.
#[derive(Debug, Clone, PartialEq)]
pub struct DtmTile {
    pub rid: i32,
    pub wkb: Arc<[u8]>,
}

/// Everything the reconstruction of one footprint reads.
#[derive(Debug, Clone, PartialEq)]
pub struct BuildingInputs {
    pub footprint_id: i64,
    /// The source's identifier.
    pub footprint_ref: String,
    pub footprint: MultiPolygon<f64>,
    /// The footprint's other source attributes.
    pub attrs: serde_json::Value,
    /// All stored points of the footprint (including its buffer), in file and chunk order.
    pub points: Vec<LidarPoint>,
    /// DTM tiles intersecting the footprint grown by the margin.
    pub dtm: Vec<DtmTile>,
}

/// Why one footprint's inputs could not be read; the job fails permanently with it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InputError {
    #[error("footprint {id}: no longer exists")]
    Missing { id: i64 },
    #[error("footprint {id}: geometry is not readable WKB: {reason}")]
    BadGeometry { id: i64, reason: String },
    #[error("footprint {id}: stored points are corrupt: {reason}")]
    CorruptPoints { id: i64, reason: String },
}

/// Loads the inputs of `ids`, with DTM tiles within `dtm_margin` (CRS units) of each
/// footprint. Returns one entry per id, in the order given; a footprint that cannot be
/// read is an `Err` for that id only.
pub async fn load(
    client: &Client,
    ids: &[i64],
    dtm_margin: f64,
) -> Result<Vec<(i64, Result<BuildingInputs, InputError>)>, DbError> {
    let ids_vec = ids.to_vec();
    let p1: [(&(dyn ToSql + Sync), Type); 1] = [(&ids_vec, Type::INT8_ARRAY)];
    let p2: [(&(dyn ToSql + Sync), Type); 2] =
        [(&ids_vec, Type::INT8_ARRAY), (&dtm_margin, Type::FLOAT8)];
    let (fps, pts, dtm) = tokio::try_join!(
        client.query_typed(INPUTS_FOOTPRINT, &p1),
        client.query_typed(INPUTS_POINTS, &p1),
        client.query_typed(INPUTS_DTM, &p2),
    )
    .map_err(DbError::query("loading building inputs"))?;

    let mut points: BTreeMap<i64, Result<Vec<LidarPoint>, InputError>> = BTreeMap::new();
    for r in &pts {
        let id: i64 = r.get(0);
        let origin = [r.get(1), r.get(2), r.get(3)];
        let npoints: i32 = r.get(4);
        let data: &[u8] = r.get(5);
        let entry = points.entry(id).or_insert_with(|| Ok(Vec::new()));
        if let Ok(out) = entry {
            if let Err(e) = unpack_into(origin, npoints.max(0) as usize, data, out) {
                *entry = Err(InputError::CorruptPoints {
                    id,
                    reason: e.to_string(),
                });
            }
        }
    }
    let mut tiles: BTreeMap<i64, Vec<DtmTile>> = BTreeMap::new();
    for r in &dtm {
        let tile = DtmTile {
            rid: r.get(0),
            wkb: Arc::from(r.get::<_, &[u8]>(1)),
        };
        for id in r.get::<_, Vec<i64>>(2) {
            tiles.entry(id).or_default().push(tile.clone());
        }
    }
    let mut footprints: BTreeMap<i64, Result<BuildingInputs, InputError>> = BTreeMap::new();
    for r in &fps {
        let id: i64 = r.get(0);
        let built = read_multipolygon(r.get(2))
            .map_err(|reason| InputError::BadGeometry { id, reason })
            .and_then(|footprint| {
                let pts = points.remove(&id).unwrap_or_else(|| Ok(Vec::new()))?;
                Ok(BuildingInputs {
                    footprint_id: id,
                    footprint_ref: r.get(1),
                    footprint,
                    attrs: r.get(3),
                    points: pts,
                    dtm: tiles.remove(&id).unwrap_or_default(),
                })
            });
        footprints.insert(id, built);
    }
    Ok(ids
        .iter()
        .map(|&id| {
            let r = footprints
                .remove(&id)
                .unwrap_or(Err(InputError::Missing { id }));
            (id, r)
        })
        .collect())
}

/// Reads a WKB Polygon or MultiPolygon (2D, Z, M or ZM; ISO or EWKB flags) as a
/// MultiPolygon, dropping anything beyond x and y.
pub fn read_multipolygon(wkb: &[u8]) -> Result<MultiPolygon<f64>, String> {
    let mut r = Reader { b: wkb, pos: 0 };
    let (ty, dims, le) = r.header()?;
    let mp = match ty {
        3 => MultiPolygon(vec![r.polygon(dims, le)?]),
        6 => {
            let n = r.u32(le)?;
            let mut polys = Vec::with_capacity((n as usize).min(1 << 16));
            for _ in 0..n {
                let (ty, dims, le) = r.header()?;
                if ty != 3 {
                    return Err(format!("multipolygon member has geometry type {ty}"));
                }
                polys.push(r.polygon(dims, le)?);
            }
            MultiPolygon(polys)
        }
        other => return Err(format!("geometry type {other} is not a polygon")),
    };
    if r.pos != wkb.len() {
        return Err(format!("{} trailing bytes", wkb.len() - r.pos));
    }
    Ok(mp)
}

struct Reader<'a> {
    b: &'a [u8],
    pos: usize,
}

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> Result<[u8; N], String> {
        let s = self
            .b
            .get(self.pos..self.pos + N)
            .ok_or_else(|| format!("truncated at byte {}", self.pos))?;
        self.pos += N;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        Ok(a)
    }

    fn u32(&mut self, le: bool) -> Result<u32, String> {
        let a = self.take::<4>()?;
        Ok(if le {
            u32::from_le_bytes(a)
        } else {
            u32::from_be_bytes(a)
        })
    }

    fn f64(&mut self, le: bool) -> Result<f64, String> {
        let a = self.take::<8>()?;
        Ok(if le {
            f64::from_le_bytes(a)
        } else {
            f64::from_be_bytes(a)
        })
    }

    /// Byte order, base type and number of ordinates per point.
    fn header(&mut self) -> Result<(u32, usize, bool), String> {
        let le = match self.take::<1>()?[0] {
            0 => false,
            1 => true,
            o => return Err(format!("bad byte order marker {o}")),
        };
        let raw = self.u32(le)?;
        let (mut z, mut m) = (raw & 0x8000_0000 != 0, raw & 0x4000_0000 != 0);
        if raw & 0x2000_0000 != 0 {
            self.take::<4>()?; // EWKB SRID
        }
        let iso = raw & 0x0fff_ffff;
        let ty = iso % 1000;
        match iso / 1000 {
            0 => {}
            1 => z = true,
            2 => m = true,
            3 => (z, m) = (true, true),
            _ => return Err(format!("unknown geometry type code {raw:#x}")),
        }
        Ok((ty, 2 + z as usize + m as usize, le))
    }

    fn polygon(&mut self, dims: usize, le: bool) -> Result<Polygon<f64>, String> {
        let nrings = self.u32(le)?;
        let mut rings = Vec::with_capacity((nrings as usize).min(1 << 12));
        for _ in 0..nrings {
            let n = self.u32(le)? as usize;
            if n.saturating_mul(dims * 8) > self.b.len() - self.pos {
                return Err(format!("ring of {n} points exceeds the data"));
            }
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
        let exterior = it.next().ok_or("polygon without rings")?;
        Ok(Polygon::new(exterior, it.collect()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wkb_square(le: bool) -> Vec<u8> {
        let u = |v: u32| if le { v.to_le_bytes() } else { v.to_be_bytes() };
        let f = |v: f64| if le { v.to_le_bytes() } else { v.to_be_bytes() };
        let mut b = vec![le as u8];
        b.extend(u(6));
        b.extend(u(1));
        b.push(le as u8);
        b.extend(u(3));
        b.extend(u(1));
        b.extend(u(5));
        for (x, y) in [(0.0, 0.0), (10.0, 0.0), (10.0, 5.0), (0.0, 5.0), (0.0, 0.0)] {
            b.extend(f(x));
            b.extend(f(y));
        }
        b
    }

    #[test]
    fn a_multipolygon_reads_in_both_byte_orders() {
        for le in [true, false] {
            let mp = read_multipolygon(&wkb_square(le)).unwrap();
            assert_eq!(mp.0.len(), 1);
            assert_eq!(mp.0[0].exterior().0.len(), 5);
            assert_eq!(mp.0[0].exterior().0[2], Coord { x: 10.0, y: 5.0 });
        }
    }

    #[test]
    fn truncated_or_foreign_wkb_is_an_error_not_a_panic() {
        let b = wkb_square(true);
        for cut in [0, 3, 9, 20, b.len() - 1] {
            assert!(read_multipolygon(&b[..cut]).is_err(), "cut at {cut}");
        }
        let mut point = vec![1u8];
        point.extend(1u32.to_le_bytes());
        point.extend([0u8; 16]);
        assert!(read_multipolygon(&point)
            .unwrap_err()
            .contains("not a polygon"));
        let mut huge = b.clone();
        huge[18..22].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(read_multipolygon(&huge).is_err());
    }
}
