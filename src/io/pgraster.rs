//! PostGIS raster WKB: the bytes `raster2pgsql` loads and `ST_AsBinary(rast)` /
//! `rast::bytea` return (PostGIS RFC2, format version 0).
//!
//! [`encode`] writes one little-endian, one-band 32BF or 64BF tile; [`decode`] reads the first
//! band of any in-db raster PostGIS writes (either byte order, pixel types 1BB to 64BF),
//! and [`tiles`] cuts a grid into tiles the way `raster2pgsql -t WxH` does (from the
//! upper-left corner, edge tiles smaller, no padding). `db` uses these to store and load
//! `tetto.dtm`; SQL stays in `db`.
//!
//! Layout: header of 61 bytes (endianness u8, version u16, band count u16, scaleX,
//! scaleY, ipX, ipY, skewX, skewY f64, srid i32, width u16, height u16), then per band a
//! flag byte (0x80 out-db, 0x40 has nodata, 0x20 all nodata; low 4 bits pixel type), the
//! nodata value in the pixel type, and the pixels row by row from the upper-left, sub-byte
//! types one byte each. No padding.

use crate::geom::Raster;

const HEADER_LEN: usize = 61;

/// The tile size tetto cuts DTMs into (`raster2pgsql -t 256x256`).
pub const DEFAULT_TILE_SIZE: usize = 256;
const FLAG_OUT_DB: u8 = 0x80;
const FLAG_HAS_NODATA: u8 = 0x40;
const PIXTYPE_MASK: u8 = 0x0f;

/// PostGIS pixel types (`rt_pixtype`); 9 is unused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PixelType {
    Bool1 = 0,
    UInt2 = 1,
    UInt4 = 2,
    Int8 = 3,
    UInt8 = 4,
    Int16 = 5,
    UInt16 = 6,
    Int32 = 7,
    UInt32 = 8,
    Float32 = 10,
    Float64 = 11,
}

impl PixelType {
    fn from_code(code: u8) -> Option<PixelType> {
        use PixelType::*;
        Some(match code {
            0 => Bool1,
            1 => UInt2,
            2 => UInt4,
            3 => Int8,
            4 => UInt8,
            5 => Int16,
            6 => UInt16,
            7 => Int32,
            8 => UInt32,
            10 => Float32,
            11 => Float64,
            _ => return None,
        })
    }

    /// Bytes per value in WKB (sub-byte types take one byte each).
    fn size(self) -> usize {
        use PixelType::*;
        match self {
            Bool1 | UInt2 | UInt4 | Int8 | UInt8 => 1,
            Int16 | UInt16 => 2,
            Int32 | UInt32 | Float32 => 4,
            Float64 => 8,
        }
    }

    /// The PostGIS name (`ST_BandPixelType`).
    pub fn name(self) -> &'static str {
        use PixelType::*;
        match self {
            Bool1 => "1BB",
            UInt2 => "2BUI",
            UInt4 => "4BUI",
            Int8 => "8BSI",
            UInt8 => "8BUI",
            Int16 => "16BSI",
            UInt16 => "16BUI",
            Int32 => "32BSI",
            UInt32 => "32BUI",
            Float32 => "32BF",
            Float64 => "64BF",
        }
    }
}

/// Why raster WKB could not be decoded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PgRasterError {
    #[error("raster wkb: truncated at byte {at} (needs {needed} bytes, has {len})")]
    Truncated {
        at: usize,
        needed: usize,
        len: usize,
    },
    #[error("raster wkb: unknown endianness byte {0}")]
    Endianness(u8),
    #[error("raster wkb: unsupported format version {0}")]
    Version(u16),
    #[error("raster wkb: raster has no bands")]
    NoBands,
    #[error("raster wkb: unknown pixel type {0}")]
    PixelType(u8),
    #[error("raster wkb: band 1 is out-db (stored in '{path}'); load it in-db (raster2pgsql without -R)")]
    OutDb { path: String },
    #[error("raster wkb: rotated grid (skew {skew_x}, {skew_y})")]
    Rotated { skew_x: f64, skew_y: f64 },
    #[error("raster wkb: invalid cell size {scale_x} x {scale_y}")]
    CellSize { scale_x: f64, scale_y: f64 },
    #[error("raster wkb: tile of {width}x{height} does not fit the format (at most 65535x65535)")]
    TooLarge { width: usize, height: usize },
}

/// Encodes `tile` as little-endian raster WKB with one band in SRID `srid`: 32BF when
/// every value and the nodata value are float32 values exactly (a float32 or integer
/// GeoTIFF's are; `raster2pgsql` keeps a file's pixel type too), else 64BF. Either way
/// [`decode`] gives back the same values; 32BF takes half the room in `tetto.dtm`.
///
/// NaN cells are written as the nodata value when the raster has one. The tile must be at
/// most 65535 cells on each side (use [`tiles`] first); a larger tile is an error.
///
/// # Errors
/// [`PgRasterError::TooLarge`] when a side exceeds 65535 cells.
pub fn encode(tile: &Raster, srid: i32) -> Result<Vec<u8>, PgRasterError> {
    let too_large = || PgRasterError::TooLarge {
        width: tile.width,
        height: tile.height,
    };
    let width = u16::try_from(tile.width).map_err(|_| too_large())?;
    let height = u16::try_from(tile.height).map_err(|_| too_large())?;
    let exact_f32 = |v: f64| v.is_nan() || f64::from(v as f32) == v;
    let single = tile.nodata.is_none_or(exact_f32) && tile.values.iter().all(|&v| exact_f32(v));
    let (pixel_type, size) = if single {
        (PixelType::Float32, 4)
    } else {
        (PixelType::Float64, 8)
    };
    let mut out = Vec::with_capacity(HEADER_LEN + 1 + size * (1 + tile.values.len()));
    out.push(1);
    out.extend_from_slice(&0u16.to_le_bytes());
    out.extend_from_slice(&1u16.to_le_bytes());
    for v in [
        tile.cell_x,
        -tile.cell_y,
        tile.origin_x,
        tile.origin_y,
        0.0,
        0.0,
    ] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&srid.to_le_bytes());
    out.extend_from_slice(&width.to_le_bytes());
    out.extend_from_slice(&height.to_le_bytes());
    let flags = pixel_type as u8
        | if tile.nodata.is_some() {
            FLAG_HAS_NODATA
        } else {
            0
        };
    out.push(flags);
    let fill = tile.nodata.unwrap_or(f64::NAN);
    let cells = tile
        .values
        .iter()
        .map(|&v| if v.is_nan() { fill } else { v });
    let nodata = tile.nodata.unwrap_or(0.0);
    for v in std::iter::once(nodata).chain(cells) {
        if single {
            out.extend_from_slice(&(v as f32).to_le_bytes());
        } else {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    Ok(out)
}

/// A cursor over WKB bytes in one byte order.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
    little: bool,
}

impl<'a> Reader<'a> {
    fn take<const N: usize>(&mut self) -> Result<[u8; N], PgRasterError> {
        let end = self.at.checked_add(N).filter(|&e| e <= self.bytes.len());
        let slice = end.and_then(|e| self.bytes.get(self.at..e));
        let Some(slice) = slice else {
            return Err(PgRasterError::Truncated {
                at: self.at,
                needed: N,
                len: self.bytes.len(),
            });
        };
        let mut a = [0u8; N];
        a.copy_from_slice(slice);
        if !self.little {
            a.reverse();
        }
        self.at += N;
        Ok(a)
    }
    fn u8(&mut self) -> Result<u8, PgRasterError> {
        Ok(self.take::<1>()?[0])
    }
    fn u16(&mut self) -> Result<u16, PgRasterError> {
        self.take().map(u16::from_le_bytes)
    }
    fn i32(&mut self) -> Result<i32, PgRasterError> {
        self.take().map(i32::from_le_bytes)
    }
    fn f64(&mut self) -> Result<f64, PgRasterError> {
        self.take().map(f64::from_le_bytes)
    }
    /// One value of `pt`, as f64.
    fn value(&mut self, pt: PixelType) -> Result<f64, PgRasterError> {
        use PixelType::*;
        Ok(match pt {
            Bool1 | UInt2 | UInt4 | UInt8 => f64::from(self.u8()?),
            Int8 => f64::from(self.u8()? as i8),
            Int16 => f64::from(self.take().map(i16::from_le_bytes)?),
            UInt16 => f64::from(self.u16()?),
            Int32 => f64::from(self.i32()?),
            UInt32 => f64::from(self.take().map(u32::from_le_bytes)?),
            Float32 => f64::from(self.take().map(f32::from_le_bytes)?),
            Float64 => self.f64()?,
        })
    }
}

/// Decodes raster WKB into the first band's grid and the raster's SRID.
///
/// South-up rasters (positive scaleY) are flipped to north-up. Further bands are ignored.
///
/// # Errors
/// Truncated input, an unknown byte order, version or pixel type, no bands, an out-db
/// band, a rotated grid or a zero cell size.
pub fn decode(bytes: &[u8]) -> Result<(Raster, i32), PgRasterError> {
    let mut r = Reader {
        bytes,
        at: 0,
        little: true,
    };
    r.little = match r.u8()? {
        1 => true,
        0 => false,
        other => return Err(PgRasterError::Endianness(other)),
    };
    let version = r.u16()?;
    if version != 0 {
        return Err(PgRasterError::Version(version));
    }
    let bands = r.u16()?;
    let [scale_x, scale_y, ip_x, ip_y, skew_x, skew_y] =
        [r.f64()?, r.f64()?, r.f64()?, r.f64()?, r.f64()?, r.f64()?];
    let srid = r.i32()?;
    let width = usize::from(r.u16()?);
    let height = usize::from(r.u16()?);
    if bands == 0 {
        return Err(PgRasterError::NoBands);
    }
    if skew_x != 0.0 || skew_y != 0.0 {
        return Err(PgRasterError::Rotated { skew_x, skew_y });
    }
    if !(scale_x > 0.0 && scale_y != 0.0 && scale_x.is_finite() && scale_y.is_finite()) {
        return Err(PgRasterError::CellSize { scale_x, scale_y });
    }
    let flags = r.u8()?;
    let code = flags & PIXTYPE_MASK;
    let pt = PixelType::from_code(code).ok_or(PgRasterError::PixelType(code))?;
    let nodata = r.value(pt)?;
    if flags & FLAG_OUT_DB != 0 {
        let _band_number = r.u8()?;
        let rest = bytes.get(r.at..).unwrap_or(&[]);
        let end = rest.iter().position(|&b| b == 0).unwrap_or(rest.len());
        let path = String::from_utf8_lossy(rest.get(..end).unwrap_or(&[])).into_owned();
        return Err(PgRasterError::OutDb { path });
    }
    let needed = width * height * pt.size();
    if bytes.len() < r.at + needed {
        return Err(PgRasterError::Truncated {
            at: r.at,
            needed,
            len: bytes.len(),
        });
    }
    let mut values = Vec::with_capacity(width * height);
    for _ in 0..width * height {
        values.push(r.value(pt)?);
    }
    let cell_y = scale_y.abs();
    let origin_y = if scale_y > 0.0 {
        // South-up: row 0 is the southern edge and ipY its corner.
        let rows: Vec<Vec<f64>> = values.chunks(width.max(1)).map(<[f64]>::to_vec).collect();
        values = rows.into_iter().rev().flatten().collect();
        ip_y + height as f64 * cell_y
    } else {
        ip_y
    };
    let raster = Raster {
        origin_x: ip_x,
        origin_y,
        cell_x: scale_x,
        cell_y,
        width,
        height,
        nodata: (flags & FLAG_HAS_NODATA != 0).then_some(nodata),
        values,
    };
    Ok((raster, srid))
}

/// Cuts `raster` into tiles of `tile_w` x `tile_h` cells as `raster2pgsql -t` does:
/// row-major from the upper-left, tiles at the right and bottom edges smaller, no padding.
///
/// A zero tile size is taken as the whole raster in that direction.
pub fn tiles(raster: &Raster, tile_w: usize, tile_h: usize) -> Vec<Raster> {
    let tile_w = if tile_w == 0 { raster.width } else { tile_w };
    let tile_h = if tile_h == 0 { raster.height } else { tile_h };
    let mut out = Vec::new();
    if raster.width == 0 || raster.height == 0 {
        return out;
    }
    for row0 in (0..raster.height).step_by(tile_h) {
        let h = tile_h.min(raster.height - row0);
        for col0 in (0..raster.width).step_by(tile_w) {
            let w = tile_w.min(raster.width - col0);
            let mut values = Vec::with_capacity(w * h);
            for row in row0..row0 + h {
                let start = row * raster.width + col0;
                values.extend(
                    raster
                        .values
                        .get(start..start + w)
                        .into_iter()
                        .flatten()
                        .copied(),
                );
            }
            out.push(Raster {
                origin_x: raster.origin_x + col0 as f64 * raster.cell_x,
                origin_y: raster.origin_y - row0 as f64 * raster.cell_y,
                cell_x: raster.cell_x,
                cell_y: raster.cell_y,
                width: w,
                height: h,
                nodata: raster.nodata,
                values,
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(width: usize, height: usize, nodata: Option<f64>) -> Raster {
        Raster {
            origin_x: 85_000.0,
            origin_y: 447_600.0,
            cell_x: 0.5,
            cell_y: 0.5,
            width,
            height,
            nodata,
            values: (0..width * height).map(|i| i as f64 * 0.01 - 1.0).collect(),
        }
    }

    #[test]
    fn encode_then_decode_round_trips() {
        for nodata in [None, Some(-9999.0)] {
            let r = grid(5, 3, nodata);
            let (back, srid) = decode(&encode(&r, 28992).unwrap()).unwrap();
            assert_eq!(srid, 28992);
            assert_eq!(back, r);
        }
    }

    /// Values a float32 holds exactly (a float32 GeoTIFF's) are stored as 32BF, in
    /// half the bytes, and decode to the same values; one value that is not keeps the
    /// tile 64BF.
    #[test]
    fn float32_values_are_stored_as_32bf_and_come_back_the_same() {
        let mut r = grid(5, 3, Some(-9999.0));
        for v in &mut r.values {
            *v = f64::from(*v as f32);
        }
        r.values[4] = f64::NAN;
        let bytes = encode(&r, 28992).unwrap();
        assert_eq!(bytes[HEADER_LEN] & PIXTYPE_MASK, PixelType::Float32 as u8);
        assert_eq!(bytes.len(), HEADER_LEN + 1 + 4 * 16);
        let (back, _) = decode(&bytes).unwrap();
        assert_eq!(back.values[..4], r.values[..4]);
        assert_eq!(back.get(4, 0), None);
        assert_eq!(back.values[5..], r.values[5..]);
        r.values[7] = 0.1;
        let bytes = encode(&r, 28992).unwrap();
        assert_eq!(bytes[HEADER_LEN] & PIXTYPE_MASK, PixelType::Float64 as u8);
        assert_eq!(decode(&bytes).unwrap().0.values[7], 0.1);
    }

    #[test]
    fn encode_writes_the_rfc2_header_byte_for_byte() {
        let r = Raster {
            origin_x: 2.0,
            origin_y: 3.0,
            cell_x: 1.0,
            cell_y: 0.5,
            width: 2,
            height: 1,
            nodata: Some(-1.0),
            values: vec![1.1, f64::NAN],
        };
        let bytes = encode(&r, 10).unwrap();
        let hex: String = bytes.iter().map(|b| format!("{b:02X}")).collect();
        let expected = concat!(
            "01",               // little endian
            "0000",             // version 0
            "0100",             // one band
            "000000000000F03F", // scaleX 1
            "000000000000E0BF", // scaleY -0.5
            "0000000000000040", // ipX 2
            "0000000000000840", // ipY 3
            "0000000000000000", // skewX
            "0000000000000000", // skewY
            "0A000000",         // srid 10
            "0200",             // width 2
            "0100",             // height 1
            "4B",               // has nodata | 64BF
            "000000000000F0BF", // nodata -1
            "9A9999999999F13F", // 1.1 (not a float32 value: 64BF)
            "000000000000F0BF", // NaN cell written as nodata
        );
        assert_eq!(hex, expected);
    }

    fn header(little: bool, scale_y: f64, width: u16, height: u16) -> Vec<u8> {
        let mut b = vec![u8::from(little)];
        let put = |b: &mut Vec<u8>, le: &[u8]| {
            let mut v = le.to_vec();
            if !little {
                v.reverse();
            }
            b.extend(v);
        };
        put(&mut b, &0u16.to_le_bytes());
        put(&mut b, &1u16.to_le_bytes());
        for v in [2.0f64, scale_y, 100.0, 200.0, 0.0, 0.0] {
            put(&mut b, &v.to_le_bytes());
        }
        put(&mut b, &4326i32.to_le_bytes());
        put(&mut b, &width.to_le_bytes());
        put(&mut b, &height.to_le_bytes());
        b
    }

    #[test]
    fn decode_reads_integer_types_big_endian_and_south_up() {
        // 16BSI, big endian, nodata -32768, 2x2 south-up.
        let mut b = header(false, 2.0, 2, 2);
        b.push(FLAG_HAS_NODATA | PixelType::Int16 as u8);
        for v in [i16::MIN, 1, -2, 3, 4] {
            b.extend(v.to_be_bytes());
        }
        let (r, srid) = decode(&b).unwrap();
        assert_eq!(srid, 4326);
        assert_eq!(r.nodata, Some(-32768.0));
        // Rows flipped: the last stored row is the northern one.
        assert_eq!(r.values, vec![3.0, 4.0, 1.0, -2.0]);
        assert_eq!((r.origin_x, r.origin_y, r.cell_y), (100.0, 204.0, 2.0));

        for (pt, bytes, want) in [
            (PixelType::Bool1, vec![1u8, 0], vec![1.0, 0.0]),
            (PixelType::UInt4, vec![15, 7], vec![15.0, 7.0]),
            (PixelType::Int8, vec![0xff, 0x7f], vec![-1.0, 127.0]),
            (PixelType::UInt8, vec![200, 7], vec![200.0, 7.0]),
        ] {
            let mut b = header(true, -2.0, 2, 1);
            b.push(pt as u8);
            b.push(0);
            b.extend(bytes);
            assert_eq!(decode(&b).unwrap().0.values, want, "{}", pt.name());
            assert_eq!(decode(&b).unwrap().0.nodata, None);
        }
        let mut b = header(true, -2.0, 1, 1);
        b.push(PixelType::Float32 as u8);
        b.extend(0f32.to_le_bytes());
        b.extend(12.5f32.to_le_bytes());
        assert_eq!(decode(&b).unwrap().0.values, vec![12.5]);
    }

    #[test]
    fn decode_rejects_out_db_truncated_and_unknown_input() {
        let mut b = header(true, -2.0, 2, 2);
        b.push(FLAG_OUT_DB | PixelType::Float32 as u8);
        b.extend(0f32.to_le_bytes());
        b.push(0);
        b.extend(b"/data/dtm.tif\0");
        let e = decode(&b).unwrap_err();
        assert_eq!(
            e,
            PgRasterError::OutDb {
                path: "/data/dtm.tif".into()
            }
        );
        assert!(e.to_string().contains("out-db"));

        let full = encode(&grid(4, 4, None), 28992).unwrap();
        let e = decode(&full[..full.len() - 3]).unwrap_err();
        assert!(matches!(e, PgRasterError::Truncated { .. }), "{e}");
        assert!(matches!(
            decode(&full[..20]),
            Err(PgRasterError::Truncated { .. })
        ));

        let mut b = header(true, -2.0, 1, 1);
        b.push(9);
        b.push(0);
        assert_eq!(decode(&b), Err(PgRasterError::PixelType(9)));
        let mut no_bands = header(true, -2.0, 1, 1);
        no_bands[3] = 0;
        assert_eq!(decode(&no_bands), Err(PgRasterError::NoBands));
        assert_eq!(decode(&[7]), Err(PgRasterError::Endianness(7)));
    }

    #[test]
    fn tiles_cut_like_raster2pgsql_with_smaller_edge_tiles() {
        let r = grid(600, 300, Some(-9999.0));
        let t = tiles(&r, 256, 256);
        let sizes: Vec<(usize, usize)> = t.iter().map(|t| (t.width, t.height)).collect();
        assert_eq!(
            sizes,
            vec![
                (256, 256),
                (256, 256),
                (88, 256),
                (256, 44),
                (256, 44),
                (88, 44)
            ]
        );
        let last = &t[5];
        assert_eq!(last.origin_x, 85_000.0 + 512.0 * 0.5);
        assert_eq!(last.origin_y, 447_600.0 - 256.0 * 0.5);
        // Every cell lands in exactly one tile at the same position.
        assert_eq!(last.get(0, 0), r.get(512, 256));
        assert_eq!(last.get(87, 43), r.get(599, 299));
        let total: usize = t.iter().map(|t| t.values.len()).sum();
        assert_eq!(total, r.values.len());
    }
}
