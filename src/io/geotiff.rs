//! GeoTIFF reading and writing for DTM grids.
//!
//! [`write`] stores a [`Raster`] as a single-band float32 GeoTIFF, DEFLATE-compressed, with
//! the tags GDAL and QGIS read: ModelPixelScale (33550), ModelTiepoint (33922), a
//! GeoKeyDirectory (34735: projected model, PixelIsArea, ProjectedCSTypeGeoKey = EPSG
//! code) and GDAL_NODATA (42113) when the raster has a nodata value.
//!
//! [`read`] takes the first image of a GeoTIFF, stripped or tiled, with samples of type
//! float32/64, int8/16/32 or uint8/16/32, uncompressed, DEFLATE or LZW (what the `tiff`
//! crate decodes), georeferenced by ModelPixelScale + ModelTiepoint or by a
//! ModelTransformation without rotation. PixelIsPoint files are shifted by half a cell so
//! that the result follows the [`Raster`] convention (values at cell centres, origin at
//! the upper-left corner of the upper-left cell), as GDAL does.
//!
//! Called by `cli` (`tetto import dtm`) and the demo/fixture generators.

use std::fs::File;
use std::io::{BufReader, BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

use tiff::decoder::{Decoder, DecodingResult, Limits};
use tiff::encoder::colortype::{self, ColorType};
use tiff::encoder::{Compression, DeflateLevel, TiffEncoder, TiffValue};
use tiff::tags::Tag;

use crate::geom::Raster;

/// GeoKey ids (GeoTIFF 1.1, section 7).
const GT_MODEL_TYPE: u16 = 1024;
const GT_RASTER_TYPE: u16 = 1025;
const GEOGRAPHIC_TYPE: u16 = 2048;
const PROJECTED_CS_TYPE: u16 = 3072;
/// GTModelTypeGeoKey value for projected coordinate systems.
const MODEL_TYPE_PROJECTED: u16 = 1;
/// GTRasterTypeGeoKey values.
const RASTER_PIXEL_IS_AREA: u16 = 1;
const RASTER_PIXEL_IS_POINT: u16 = 2;
/// GeoKey value meaning "user-defined", not an EPSG code.
const USER_DEFINED: u16 = 32767;

/// TIFF Compression tag value for LZW.
const COMPRESSION_LZW: u16 = 5;

/// A DTM read from a GeoTIFF.
#[derive(Debug, Clone, PartialEq)]
pub struct GeoTiff {
    pub raster: Raster,
    /// EPSG code from ProjectedCSTypeGeoKey (or GeographicTypeGeoKey), `None` when the
    /// file has no GeoKeys or a user-defined CRS.
    pub epsg: Option<u32>,
}

/// Why a GeoTIFF could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum GeoTiffError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: not a readable TIFF: {source}")]
    Tiff {
        path: PathBuf,
        #[source]
        source: tiff::TiffError,
    },
    #[error("{path}: the {tag:?} tag claims more values than a file of {file_len} bytes can hold")]
    TagTooLong {
        path: PathBuf,
        tag: Tag,
        file_len: u64,
    },
    #[error("{path}: unsupported {what}")]
    Unsupported { path: PathBuf, what: String },
    #[error("{path}: rotated or sheared grid (ModelTransformation has rotation terms)")]
    Rotated { path: PathBuf },
    #[error("{path}: missing georeferencing ({what})")]
    MissingGeoreferencing { path: PathBuf, what: String },
    #[error("{path}: invalid raster: {what}")]
    InvalidRaster { path: PathBuf, what: String },
}

/// Writes `raster` as a float32 DEFLATE GeoTIFF in the CRS `EPSG:epsg`.
///
/// NaN cells are written as the raster's nodata value when it has one (else as NaN).
/// Heights are rounded to float32 (about 0.1 mm at 1000 m).
///
/// # Errors
/// The raster is empty or inconsistent (`values.len() != width * height`, cell size not
/// positive), the EPSG code does not fit a GeoKey (> 65535), or the file cannot be written.
pub fn write(path: &Path, raster: &Raster, epsg: u32) -> Result<(), GeoTiffError> {
    let invalid = |what: String| GeoTiffError::InvalidRaster {
        path: path.to_path_buf(),
        what,
    };
    check_raster(raster).map_err(invalid)?;
    let epsg = u16::try_from(epsg).map_err(|_| GeoTiffError::Unsupported {
        path: path.to_path_buf(),
        what: format!("EPSG code {epsg} (GeoKeys hold at most 65535)"),
    })?;
    let fill = raster.nodata.unwrap_or(f64::NAN);
    let data: Vec<f32> = raster
        .values
        .iter()
        .map(|&v| if v.is_nan() { fill as f32 } else { v as f32 })
        .collect();
    let tags = GeoTags::area(raster, epsg);
    let file = File::create(path).map_err(|source| GeoTiffError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut out = BufWriter::new(file);
    encode::<colortype::Gray32Float, _>(
        &mut out,
        raster.width,
        raster.height,
        &data,
        &tags,
        Compression::Deflate(DeflateLevel::Balanced),
        None,
    )
    .map_err(|source| GeoTiffError::Tiff {
        path: path.to_path_buf(),
        source,
    })?;
    out.flush().map_err(|source| GeoTiffError::Io {
        path: path.to_path_buf(),
        source,
    })
}

fn check_raster(raster: &Raster) -> Result<(), String> {
    if raster.width == 0 || raster.height == 0 {
        return Err(format!("empty grid {}x{}", raster.width, raster.height));
    }
    if raster.width.checked_mul(raster.height) != Some(raster.values.len()) {
        return Err(format!(
            "{} values for a {}x{} grid",
            raster.values.len(),
            raster.width,
            raster.height
        ));
    }
    if !(raster.cell_x > 0.0 && raster.cell_y > 0.0) {
        return Err(format!(
            "cell size {} x {} is not positive",
            raster.cell_x, raster.cell_y
        ));
    }
    if u32::try_from(raster.width).is_err() || u32::try_from(raster.height).is_err() {
        return Err(format!(
            "grid {}x{} too large for TIFF",
            raster.width, raster.height
        ));
    }
    Ok(())
}

/// The georeferencing tags of one image.
struct GeoTags {
    pixel_scale: [f64; 3],
    tiepoint: [f64; 6],
    /// Written instead of scale + tiepoint when set (only tests write it).
    transform: Option<[f64; 16]>,
    geokeys: Vec<u16>,
    nodata: Option<String>,
}

impl GeoTags {
    /// PixelIsArea tags for `raster`: the tiepoint is the upper-left corner of the grid.
    fn area(raster: &Raster, epsg: u16) -> GeoTags {
        GeoTags {
            pixel_scale: [raster.cell_x, raster.cell_y, 0.0],
            tiepoint: [0.0, 0.0, 0.0, raster.origin_x, raster.origin_y, 0.0],
            transform: None,
            geokeys: geokey_directory(epsg, RASTER_PIXEL_IS_AREA),
            nodata: raster.nodata.map(|v| format!("{}", v as f32)),
        }
    }
}

/// GeoKeyDirectory: header (version 1, revision 1.0, key count) and sorted key entries
/// `(id, location 0 = inline, count 1, value)`.
fn geokey_directory(epsg: u16, raster_type: u16) -> Vec<u16> {
    vec![
        1,
        1,
        0,
        3,
        GT_MODEL_TYPE,
        0,
        1,
        MODEL_TYPE_PROJECTED,
        GT_RASTER_TYPE,
        0,
        1,
        raster_type,
        PROJECTED_CS_TYPE,
        0,
        1,
        epsg,
    ]
}

/// Encodes one image with GeoTIFF tags; `rows_per_strip` overrides the encoder's choice.
fn encode<C: ColorType, W: Write + Seek>(
    out: W,
    width: usize,
    height: usize,
    data: &[C::Inner],
    tags: &GeoTags,
    compression: Compression,
    rows_per_strip: Option<u32>,
) -> tiff::TiffResult<()>
where
    [C::Inner]: TiffValue,
{
    let width = u32::try_from(width)?;
    let height = u32::try_from(height)?;
    let mut encoder = TiffEncoder::new(out)?.with_compression(compression);
    let mut image = encoder.new_image::<C>(width, height)?;
    if let Some(rows) = rows_per_strip {
        image.rows_per_strip(rows)?;
    }
    let dir = image.encoder();
    if let Some(m) = &tags.transform {
        dir.write_tag(Tag::ModelTransformationTag, &m[..])?;
    } else {
        dir.write_tag(Tag::ModelPixelScaleTag, &tags.pixel_scale[..])?;
        dir.write_tag(Tag::ModelTiepointTag, &tags.tiepoint[..])?;
    }
    dir.write_tag(Tag::GeoKeyDirectoryTag, &tags.geokeys[..])?;
    if let Some(nodata) = &tags.nodata {
        dir.write_tag(Tag::GdalNodata, nodata.as_str())?;
    }
    image.write_data(data)
}

/// Reads the first image of the GeoTIFF at `path`.
///
/// # Errors
/// Names the file and the reason: not a TIFF, unsupported sample format or layout (more
/// than one sample per pixel, complex or 64-bit integers), rotated grid, missing
/// georeferencing, a tag or image larger than the file can hold.
pub fn read(path: &Path) -> Result<GeoTiff, GeoTiffError> {
    let p = || path.to_path_buf();
    let file = File::open(path).map_err(|source| GeoTiffError::Io { path: p(), source })?;
    let file_len = file
        .metadata()
        .map_err(|source| GeoTiffError::Io { path: p(), source })?
        .len();
    let tiff_err = |source| GeoTiffError::Tiff { path: p(), source };
    let budget = decode_budget(file_len);
    let mut limits = Limits::default();
    limits.decoding_buffer_size = budget;
    limits.intermediate_buffer_size = budget;
    limits.ifd_value_size = budget;
    let mut dec = Decoder::new(BufReader::new(file))
        .map_err(tiff_err)?
        .with_limits(limits);
    let (width, height) = dec.dimensions().map_err(tiff_err)?;
    // Checked before anything is allocated for the image (here and in `lzw`).
    let cells = u64::from(width) * u64::from(height);
    if cells > budget as u64 {
        return Err(GeoTiffError::InvalidRaster {
            path: p(),
            what: format!("a {width}x{height} image cannot come out of a file of {file_len} bytes"),
        });
    }
    let samples: u16 = dec
        .find_tag_unsigned(Tag::SamplesPerPixel)
        .map_err(tiff_err)?
        .unwrap_or(1);
    if samples != 1 {
        return Err(GeoTiffError::Unsupported {
            path: p(),
            what: format!("{samples} samples per pixel (a DTM has one band)"),
        });
    }
    let georef = read_georef(&mut dec, path, file_len)?;
    let nodata = match find_tag(&mut dec, Tag::GdalNodata, path, file_len)? {
        Some(v) => {
            let s = v.into_string().map_err(tiff_err)?;
            let s = s.trim_matches(char::from(0)).trim();
            Some(parse_nodata(s).ok_or_else(|| GeoTiffError::Unsupported {
                path: p(),
                what: format!("GDAL_NODATA value '{s}'"),
            })?)
        }
        None => None,
    };
    let compression: u16 = dec
        .find_tag_unsigned(Tag::Compression)
        .map_err(tiff_err)?
        .unwrap_or(1);
    let image = if compression == COMPRESSION_LZW {
        lzw::read_image(&mut dec, path, budget)?
    } else {
        dec.read_image().map_err(|e| match e {
            tiff::TiffError::UnsupportedError(u) => GeoTiffError::Unsupported {
                path: p(),
                what: format!("image: {u}"),
            },
            other => tiff_err(other),
        })?
    };
    let (values, nodata) = to_f64(image, nodata).ok_or_else(|| GeoTiffError::Unsupported {
        path: p(),
        what: "sample format (64-bit integers)".to_string(),
    })?;
    let width = width as usize;
    let height = height as usize;
    if values.len() != width * height {
        return Err(GeoTiffError::InvalidRaster {
            path: p(),
            what: format!("{} samples for a {width}x{height} image", values.len()),
        });
    }
    Ok(GeoTiff {
        raster: Raster {
            origin_x: georef.origin_x,
            origin_y: georef.origin_y,
            cell_x: georef.cell_x,
            cell_y: georef.cell_y,
            width,
            height,
            nodata,
            values,
        },
        epsg: georef.epsg,
    })
}

/// The most bytes decoding a file of `file_len` bytes may produce or allocate for one
/// buffer (tag values, compressed chunks, the image). No TIFF compression tetto reads
/// expands more than about 2,700 times (LZW at its best; DEFLATE 1,032), so 4,096 times
/// the file size (at least 16 MiB) never refuses a real file, while a corrupt size or
/// count in a small file cannot make it allocate gigabytes: the `tiff` crate's own
/// limits would otherwise be off, and its defaults (256 MiB) refuse large DTMs.
fn decode_budget(file_len: u64) -> usize {
    usize::try_from(file_len.saturating_mul(4096).max(16 << 20)).unwrap_or(usize::MAX)
}

/// GDAL writes nodata as text, "nan" and "inf" included.
fn parse_nodata(s: &str) -> Option<f64> {
    match s.to_ascii_lowercase().as_str() {
        "nan" | "-nan" => Some(f64::NAN),
        "inf" | "+inf" => Some(f64::INFINITY),
        "-inf" => Some(f64::NEG_INFINITY),
        _ => s.parse().ok(),
    }
}

/// Converts samples to f64. The nodata value is rounded to the sample type so that cells
/// holding it compare equal after conversion (GDAL writes e.g. "-3.40282346638529e+38"
/// for float32 files).
fn to_f64(image: DecodingResult, nodata: Option<f64>) -> Option<(Vec<f64>, Option<f64>)> {
    fn conv<T: Copy + Into<f64>>(v: Vec<T>) -> Vec<f64> {
        v.into_iter().map(Into::into).collect()
    }
    Some(match image {
        DecodingResult::F32(v) => (conv(v), nodata.map(|n| n as f32 as f64)),
        DecodingResult::F64(v) => (v, nodata),
        DecodingResult::I8(v) => (conv(v), nodata),
        DecodingResult::I16(v) => (conv(v), nodata),
        DecodingResult::I32(v) => (conv(v), nodata),
        DecodingResult::U8(v) => (conv(v), nodata),
        DecodingResult::U16(v) => (conv(v), nodata),
        DecodingResult::U32(v) => (conv(v), nodata),
        DecodingResult::F16(v) => (v.into_iter().map(|h| h.to_f64()).collect(), nodata),
        DecodingResult::U64(_) | DecodingResult::I64(_) => return None,
    })
}

struct Georef {
    origin_x: f64,
    origin_y: f64,
    cell_x: f64,
    cell_y: f64,
    epsg: Option<u32>,
}

/// `dec.find_tag(tag)`, where a count larger than the decode budget (see
/// [`decode_budget`]) is reported as [`GeoTiffError::TagTooLong`], naming the tag.
fn find_tag<R: std::io::Read + Seek>(
    dec: &mut Decoder<R>,
    tag: Tag,
    path: &Path,
    file_len: u64,
) -> Result<Option<tiff::decoder::ifd::Value>, GeoTiffError> {
    dec.find_tag(tag).map_err(|source| match source {
        tiff::TiffError::LimitsExceeded => GeoTiffError::TagTooLong {
            path: path.to_path_buf(),
            tag,
            file_len,
        },
        source => GeoTiffError::Tiff {
            path: path.to_path_buf(),
            source,
        },
    })
}

fn read_georef<R: std::io::Read + Seek>(
    dec: &mut Decoder<R>,
    path: &Path,
    file_len: u64,
) -> Result<Georef, GeoTiffError> {
    let p = || path.to_path_buf();
    let tiff_err = |source| GeoTiffError::Tiff { path: p(), source };
    let f64s = |dec: &mut Decoder<R>, tag| -> Result<Option<Vec<f64>>, GeoTiffError> {
        match find_tag(dec, tag, path, file_len)? {
            Some(v) => Ok(Some(v.into_f64_vec().map_err(tiff_err)?)),
            None => Ok(None),
        }
    };
    let keys = match find_tag(dec, Tag::GeoKeyDirectoryTag, path, file_len)? {
        Some(v) => v.into_u16_vec().map_err(tiff_err)?,
        None => Vec::new(),
    };
    let key = |id: u16| -> Option<u16> {
        // Entries of 4 shorts after the 4-short header; location 0 means the value is inline.
        keys.get(4..)?
            .chunks_exact(4)
            .find(|e| e[0] == id && e[1] == 0)
            .map(|e| e[3])
    };
    let pixel_is_point = key(GT_RASTER_TYPE) == Some(RASTER_PIXEL_IS_POINT);
    let epsg = key(PROJECTED_CS_TYPE)
        .or_else(|| key(GEOGRAPHIC_TYPE))
        .filter(|&c| c != 0 && c != USER_DEFINED)
        .map(u32::from);

    let scale = f64s(dec, Tag::ModelPixelScaleTag)?;
    let tie = f64s(dec, Tag::ModelTiepointTag)?;
    let transform = f64s(dec, Tag::ModelTransformationTag)?;
    // (x, y) of the raster-space point (0, 0) and the cell size.
    let (x0, y0, cell_x, cell_y) = match (scale, tie, transform) {
        (Some(s), Some(t), _) if s.len() >= 2 && t.len() >= 6 => {
            (t[3] - t[0] * s[0], t[4] + t[1] * s[1], s[0], s[1])
        }
        (_, _, Some(m)) if m.len() >= 16 => {
            if m[1] != 0.0 || m[4] != 0.0 {
                return Err(GeoTiffError::Rotated { path: p() });
            }
            (m[3], m[7], m[0], -m[5])
        }
        (Some(_), None, None) => {
            return Err(GeoTiffError::MissingGeoreferencing {
                path: p(),
                what: "ModelPixelScale without ModelTiepoint".to_string(),
            })
        }
        _ => {
            return Err(GeoTiffError::MissingGeoreferencing {
                path: p(),
                what: "no ModelPixelScale + ModelTiepoint or ModelTransformation".to_string(),
            })
        }
    };
    if !(cell_x > 0.0 && cell_y > 0.0 && cell_x.is_finite() && cell_y.is_finite()) {
        return Err(GeoTiffError::Unsupported {
            path: p(),
            what: format!("grid orientation: cell size {cell_x} x {cell_y} is not north-up"),
        });
    }
    let (origin_x, origin_y) = if pixel_is_point {
        // The raster-space point (0, 0) is the centre of the first cell.
        (x0 - 0.5 * cell_x, y0 + 0.5 * cell_y)
    } else {
        (x0, y0)
    };
    Ok(Georef {
        origin_x,
        origin_y,
        cell_x,
        cell_y,
        epsg,
    })
}

/// LZW chunks decoded here rather than by the `tiff` crate, whose LZW reader (0.11 with
/// weezl 0.1.12) fails on some GDAL-written tiles with "no lzw end code found"
/// (image-rs/image-tiff#395). Like libtiff, this decoder stops once a chunk is full and
/// does not require the end-of-information code.
mod lzw {
    use std::io::{Read, Seek, SeekFrom};
    use std::path::Path;

    use tiff::decoder::{Decoder, DecodingResult};
    use tiff::tags::ByteOrder;
    use tiff::tags::Tag;

    use super::GeoTiffError;

    /// Reads the current image of `dec`, whose chunks are LZW-compressed, one sample per
    /// pixel, predictor none, horizontal (2) or floating point (3).
    ///
    /// `budget` bounds every buffer (a chunk's compressed and decoded bytes), as in
    /// `decode_budget`; the caller has checked the image's cell count against it.
    pub(super) fn read_image<R: Read + Seek>(
        dec: &mut Decoder<R>,
        path: &Path,
        budget: usize,
    ) -> Result<DecodingResult, GeoTiffError> {
        let p = || path.to_path_buf();
        let tiff_err = |source| GeoTiffError::Tiff { path: p(), source };
        let unsupported = |what: String| GeoTiffError::Unsupported { path: p(), what };
        let (width, height) = dec.dimensions().map_err(tiff_err)?;
        let (width, height) = (width as usize, height as usize);
        let bits: u16 = dec
            .find_tag_unsigned(Tag::BitsPerSample)
            .map_err(tiff_err)?
            .unwrap_or(1);
        let format: u16 = dec
            .find_tag_unsigned(Tag::SampleFormat)
            .map_err(tiff_err)?
            .unwrap_or(1);
        let predictor: u16 = dec
            .find_tag_unsigned(Tag::Predictor)
            .map_err(tiff_err)?
            .unwrap_or(1);
        let kind = Kind::new(format, bits).ok_or_else(|| {
            unsupported(format!(
                "sample format {format} with {bits} bits per sample"
            ))
        })?;
        let size = kind.size();
        let tiled = dec.find_tag(Tag::TileWidth).map_err(tiff_err)?.is_some();
        let (chunk_w, chunk_h, offsets, counts) = if tiled {
            let tw: usize = dec.get_tag_unsigned(Tag::TileWidth).map_err(tiff_err)?;
            let th: usize = dec.get_tag_unsigned(Tag::TileLength).map_err(tiff_err)?;
            let offsets = dec.get_tag_u64_vec(Tag::TileOffsets).map_err(tiff_err)?;
            let counts = dec.get_tag_u64_vec(Tag::TileByteCounts).map_err(tiff_err)?;
            (tw, th, offsets, counts)
        } else {
            let rows: usize = dec
                .find_tag_unsigned(Tag::RowsPerStrip)
                .map_err(tiff_err)?
                .unwrap_or(height);
            let offsets = dec.get_tag_u64_vec(Tag::StripOffsets).map_err(tiff_err)?;
            let counts = dec
                .get_tag_u64_vec(Tag::StripByteCounts)
                .map_err(tiff_err)?;
            (width, rows.clamp(1, height.max(1)), offsets, counts)
        };
        let chunk_bytes = chunk_w
            .checked_mul(chunk_h)
            .and_then(|n| n.checked_mul(size));
        if chunk_w == 0 || chunk_h == 0 || chunk_bytes.is_none_or(|n| n > budget) {
            return Err(unsupported(format!("chunk size {chunk_w}x{chunk_h}")));
        }
        let across = width.div_ceil(chunk_w);
        let down = height.div_ceil(chunk_h);
        if offsets.len() < across * down || counts.len() < across * down {
            return Err(unsupported(format!(
                "{} chunk offsets for {across}x{down} chunks",
                offsets.len()
            )));
        }
        let little = dec.byte_order() == ByteOrder::LittleEndian;
        let mut values = vec![0.0f64; width * height];
        let mut raw = Vec::new();
        for cy in 0..down {
            for cx in 0..across {
                let i = cy * across + cx;
                // Strips at the bottom hold only the remaining rows; tiles are always full.
                let rows = if tiled {
                    chunk_h
                } else {
                    chunk_h.min(height - cy * chunk_h)
                };
                let expected = chunk_w * rows * size;
                raw.clear();
                let len = usize::try_from(counts[i]).unwrap_or(usize::MAX);
                if len > budget {
                    return Err(unsupported(format!(
                        "lzw chunk {i}: {len} bytes, more than the file holds"
                    )));
                }
                raw.resize(len, 0);
                let reader = dec.inner();
                reader
                    .seek(SeekFrom::Start(offsets[i]))
                    .and_then(|_| reader.read_exact(&mut raw))
                    .map_err(|source| GeoTiffError::Io { path: p(), source })?;
                let mut bytes = decode(&raw, expected).ok_or_else(|| {
                    unsupported(format!("lzw data in chunk {i} (invalid code stream)"))
                })?;
                if bytes.len() < expected {
                    return Err(unsupported(format!(
                        "lzw chunk {i}: {} of {expected} bytes",
                        bytes.len()
                    )));
                }
                let samples = match predictor {
                    1 => kind.samples(&bytes, little),
                    2 => {
                        let mut s = kind.samples(&bytes, little);
                        kind.undo_horizontal(&mut s, chunk_w)
                            .ok_or_else(|| unsupported("horizontal predictor on floats".into()))?;
                        s
                    }
                    3 => {
                        undo_floating_point(&mut bytes, chunk_w, size);
                        // libtiff takes the planes from values already in file byte
                        // order as if they were native (little-endian on every host
                        // GDAL runs on), so big-endian files come out byte-reversed.
                        kind.samples(&bytes, !little)
                    }
                    other => return Err(unsupported(format!("predictor {other}"))),
                };
                for r in 0..rows {
                    let y = cy * chunk_h + r;
                    if y >= height {
                        break;
                    }
                    for c in 0..chunk_w {
                        let x = cx * chunk_w + c;
                        if x < width {
                            values[y * width + x] = samples[r * chunk_w + c];
                        }
                    }
                }
            }
        }
        Ok(kind.result(values))
    }

    #[derive(Clone, Copy)]
    enum Kind {
        U8,
        I8,
        U16,
        I16,
        U32,
        I32,
        F32,
        F64,
    }

    impl Kind {
        fn new(format: u16, bits: u16) -> Option<Kind> {
            Some(match (format, bits) {
                (1, 8) => Kind::U8,
                (2, 8) => Kind::I8,
                (1, 16) => Kind::U16,
                (2, 16) => Kind::I16,
                (1, 32) => Kind::U32,
                (2, 32) => Kind::I32,
                (3, 32) => Kind::F32,
                (3, 64) => Kind::F64,
                _ => return None,
            })
        }

        fn size(self) -> usize {
            match self {
                Kind::U8 | Kind::I8 => 1,
                Kind::U16 | Kind::I16 => 2,
                Kind::U32 | Kind::I32 | Kind::F32 => 4,
                Kind::F64 => 8,
            }
        }

        /// Samples as f64 (exact for every kind here).
        fn samples(self, bytes: &[u8], little: bool) -> Vec<f64> {
            fn arr<const N: usize>(c: &[u8], little: bool) -> [u8; N] {
                let mut a = [0u8; N];
                a.copy_from_slice(c);
                if !little {
                    a.reverse();
                }
                a
            }
            bytes
                .chunks_exact(self.size())
                .map(|c| match self {
                    Kind::U8 => f64::from(c[0]),
                    Kind::I8 => f64::from(c[0] as i8),
                    Kind::U16 => f64::from(u16::from_le_bytes(arr(c, little))),
                    Kind::I16 => f64::from(i16::from_le_bytes(arr(c, little))),
                    Kind::U32 => f64::from(u32::from_le_bytes(arr(c, little))),
                    Kind::I32 => f64::from(i32::from_le_bytes(arr(c, little))),
                    Kind::F32 => f64::from(f32::from_le_bytes(arr(c, little))),
                    Kind::F64 => f64::from_le_bytes(arr(c, little)),
                })
                .collect()
        }

        /// Undoes horizontal differencing (wrapping in the sample type) row by row.
        fn undo_horizontal(self, s: &mut [f64], row: usize) -> Option<()> {
            let modulus = match self {
                Kind::U8 | Kind::I8 => 256.0,
                Kind::U16 | Kind::I16 => 65_536.0,
                Kind::U32 | Kind::I32 => 4_294_967_296.0,
                Kind::F32 | Kind::F64 => return None,
            };
            let (lo, hi) = match self {
                Kind::I8 | Kind::I16 | Kind::I32 => (-modulus / 2.0, modulus / 2.0),
                _ => (0.0, modulus),
            };
            for r in s.chunks_mut(row) {
                for i in 1..r.len() {
                    let mut v = r[i] + r[i - 1];
                    if v >= hi {
                        v -= modulus;
                    } else if v < lo {
                        v += modulus;
                    }
                    r[i] = v;
                }
            }
            Some(())
        }

        fn result(self, v: Vec<f64>) -> DecodingResult {
            // Every value came from this sample type, so the casts are exact.
            match self {
                Kind::U8 => DecodingResult::U8(v.into_iter().map(|x| x as u8).collect()),
                Kind::I8 => DecodingResult::I8(v.into_iter().map(|x| x as i8).collect()),
                Kind::U16 => DecodingResult::U16(v.into_iter().map(|x| x as u16).collect()),
                Kind::I16 => DecodingResult::I16(v.into_iter().map(|x| x as i16).collect()),
                Kind::U32 => DecodingResult::U32(v.into_iter().map(|x| x as u32).collect()),
                Kind::I32 => DecodingResult::I32(v.into_iter().map(|x| x as i32).collect()),
                Kind::F32 => DecodingResult::F32(v.into_iter().map(|x| x as f32).collect()),
                Kind::F64 => DecodingResult::F64(v),
            }
        }
    }

    /// Undoes the floating point predictor (TIFF Technical Note 3) in place: bytes are
    /// differenced along each row and stored as byte planes, most significant first.
    /// Afterwards each sample's bytes are in plane order (big-endian for little-endian
    /// files).
    fn undo_floating_point(bytes: &mut [u8], row: usize, size: usize) {
        let row_bytes = row * size;
        let mut tmp = vec![0u8; row_bytes];
        for r in bytes.chunks_exact_mut(row_bytes) {
            for i in 1..r.len() {
                r[i] = r[i].wrapping_add(r[i - 1]);
            }
            tmp.copy_from_slice(r);
            for i in 0..row {
                for b in 0..size {
                    r[i * size + b] = tmp[b * row + i];
                }
            }
        }
    }

    /// Decodes TIFF LZW (MSB-first codes of 9-12 bits, early change) until `expected`
    /// bytes are out or the end-of-information code; `None` on an invalid code.
    pub(super) fn decode(input: &[u8], expected: usize) -> Option<Vec<u8>> {
        const CLEAR: usize = 256;
        const EOI: usize = 257;
        let mut out: Vec<u8> = Vec::with_capacity(expected);
        // Entry k >= 258 is the byte run out[off..off + len] (entries are substrings of
        // the output: the previous string plus the first byte of the next one).
        let mut table: Vec<(usize, usize)> = Vec::with_capacity(4096);
        let mut width = 9u32;
        let mut prev: Option<(usize, usize)> = None;
        let (mut acc, mut nbits, mut pos) = (0u32, 0u32, 0usize);
        while out.len() < expected {
            while nbits < width {
                let Some(&b) = input.get(pos) else {
                    return Some(out);
                };
                acc = (acc << 8) | u32::from(b);
                nbits += 8;
                pos += 1;
            }
            let code = ((acc >> (nbits - width)) & ((1 << width) - 1)) as usize;
            nbits -= width;
            if code == CLEAR {
                table.clear();
                width = 9;
                prev = None;
                continue;
            }
            if code == EOI {
                break;
            }
            let start = out.len();
            let next = 258 + table.len();
            let cur = if code < 256 {
                out.push(code as u8);
                (start, 1)
            } else if code < next {
                let (off, len) = table[code - 258];
                out.extend_from_within(off..off + len);
                (start, len)
            } else if code == next {
                let (off, len) = prev?;
                out.extend_from_within(off..off + len);
                out.push(out[off]);
                (start, len + 1)
            } else {
                return None;
            };
            if let Some((off, len)) = prev {
                if next < 4096 {
                    table.push((off, len + 1));
                }
            }
            prev = Some(cur);
            if 258 + table.len() + 1 >= (1 << width) && width < 12 {
                width += 1;
            }
        }
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::process::Command;

    fn sample_raster(nodata: Option<f64>) -> Raster {
        let (width, height) = (7, 5);
        let mut values: Vec<f64> = (0..width * height)
            .map(|i| 1.5 + 0.25 * i as f64 - 0.125 * (i % 3) as f64)
            .collect();
        if nodata.is_some() {
            values[8] = f64::NAN;
            values[20] = f64::NAN;
        }
        Raster {
            origin_x: 85_000.0,
            origin_y: 447_500.0,
            cell_x: 0.5,
            cell_y: 0.5,
            width,
            height,
            nodata,
            values,
        }
    }

    /// Expected read-back: NaN cells come back as the nodata value.
    fn with_nodata_cells(r: &Raster) -> Raster {
        let mut r = r.clone();
        if let Some(n) = r.nodata {
            for v in &mut r.values {
                if v.is_nan() {
                    *v = n;
                }
            }
        }
        r
    }

    #[test]
    fn write_then_read_round_trips_grid_values_nodata_and_epsg() {
        let dir = tempfile::tempdir().unwrap();
        for nodata in [None, Some(-9999.0)] {
            let r = sample_raster(nodata);
            let path = dir.path().join("dtm.tif");
            write(&path, &r, 28992).unwrap();
            let back = read(&path).unwrap();
            assert_eq!(back.epsg, Some(28992));
            assert_eq!(back.raster, with_nodata_cells(&r));
            assert_eq!(back.raster.get(1, 1), None.or(r.get(1, 1)));
            if nodata.is_some() {
                assert_eq!(back.raster.get(1, 1), None);
                assert_eq!(back.raster.get(6, 2), None);
            }
        }
    }

    #[test]
    fn write_rejects_inconsistent_raster_and_large_epsg() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.tif");
        let mut r = sample_raster(None);
        r.values.pop();
        let e = write(&path, &r, 28992).unwrap_err();
        assert!(e.to_string().contains("34 values for a 7x5 grid"), "{e}");
        let e = write(&path, &sample_raster(None), 102_100).unwrap_err();
        assert!(e.to_string().contains("EPSG code 102100"), "{e}");
    }

    fn write_with<C: ColorType>(
        path: &Path,
        data: &[C::Inner],
        tags: &GeoTags,
        compression: Compression,
        rows_per_strip: Option<u32>,
    ) where
        [C::Inner]: TiffValue,
    {
        let file = File::create(path).unwrap();
        encode::<C, _>(
            BufWriter::new(file),
            7,
            5,
            data,
            tags,
            compression,
            rows_per_strip,
        )
        .unwrap();
    }

    #[test]
    fn read_handles_sample_types_strip_layouts_and_compressions() {
        let dir = tempfile::tempdir().unwrap();
        let r = sample_raster(None);
        let tags = GeoTags::area(&r, 28992);
        let ints: Vec<i16> = (0..35).map(|i| i * 3 - 40).collect();
        let expect_ints: Vec<f64> = ints.iter().map(|&v| f64::from(v)).collect();
        let path = dir.path().join("t.tif");
        for compression in [
            Compression::Uncompressed,
            Compression::Lzw,
            Compression::Deflate(DeflateLevel::Fast),
        ] {
            for rows in [None, Some(1), Some(2)] {
                write_with::<colortype::Gray64Float>(&path, &r.values, &tags, compression, rows);
                let back = read(&path).unwrap();
                assert_eq!(back.raster, r);

                write_with::<colortype::GrayI16>(&path, &ints, &tags, compression, rows);
                assert_eq!(read(&path).unwrap().raster.values, expect_ints);

                let u: Vec<u16> = ints.iter().map(|&v| (v + 100) as u16).collect();
                write_with::<colortype::Gray16>(&path, &u, &tags, compression, rows);
                let back = read(&path).unwrap().raster.values;
                assert!(back.iter().zip(&expect_ints).all(|(a, b)| *a == b + 100.0));

                let i32s: Vec<i32> = ints.iter().map(|&v| i32::from(v) * 1000).collect();
                write_with::<colortype::GrayI32>(&path, &i32s, &tags, compression, rows);
                let back = read(&path).unwrap().raster.values;
                assert!(back.iter().zip(&expect_ints).all(|(a, b)| *a == b * 1000.0));
            }
        }
    }

    #[test]
    fn read_shifts_pixel_is_point_by_half_a_cell() {
        let dir = tempfile::tempdir().unwrap();
        let r = sample_raster(None);
        let mut tags = GeoTags::area(&r, 28992);
        // Tiepoint at the centre of the first cell, as PixelIsPoint files have it.
        tags.tiepoint = [0.0, 0.0, 0.0, 85_000.25, 447_499.75, 0.0];
        tags.geokeys = geokey_directory(28992, RASTER_PIXEL_IS_POINT);
        let path = dir.path().join("point.tif");
        write_with::<colortype::Gray64Float>(&path, &r.values, &tags, Compression::Lzw, None);
        let back = read(&path).unwrap().raster;
        assert_eq!((back.origin_x, back.origin_y), (85_000.0, 447_500.0));
    }

    #[test]
    fn read_takes_a_model_transformation_and_rejects_rotation() {
        let dir = tempfile::tempdir().unwrap();
        let r = sample_raster(None);
        let mut tags = GeoTags::area(&r, 28992);
        #[rustfmt::skip]
        let north_up = [
            0.5, 0.0, 0.0, 85_000.0,
            0.0, -0.5, 0.0, 447_500.0,
            0.0, 0.0, 0.0, 0.0,
            0.0, 0.0, 0.0, 1.0,
        ];
        tags.transform = Some(north_up);
        let path = dir.path().join("m.tif");
        write_with::<colortype::Gray64Float>(
            &path,
            &r.values,
            &tags,
            Compression::Uncompressed,
            None,
        );
        assert_eq!(read(&path).unwrap().raster, r);

        let mut rotated = north_up;
        rotated[1] = 0.1;
        tags.transform = Some(rotated);
        write_with::<colortype::Gray64Float>(
            &path,
            &r.values,
            &tags,
            Compression::Uncompressed,
            None,
        );
        let e = read(&path).unwrap_err();
        assert!(matches!(e, GeoTiffError::Rotated { .. }), "{e}");
        assert!(e.to_string().contains("rotated"), "{e}");
    }

    #[test]
    fn read_reports_missing_georeferencing_and_non_tiff() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("plain.tif");
        let file = File::create(&path).unwrap();
        TiffEncoder::new(BufWriter::new(file))
            .unwrap()
            .write_image::<colortype::Gray32Float>(2, 2, &[1.0, 2.0, 3.0, 4.0])
            .unwrap();
        let e = read(&path).unwrap_err();
        assert!(
            matches!(e, GeoTiffError::MissingGeoreferencing { .. }),
            "{e}"
        );
        assert!(
            e.to_string().starts_with(&path.display().to_string()),
            "{e}"
        );

        let text = dir.path().join("notes.tif");
        std::fs::write(&text, "not a tiff at all").unwrap();
        let e = read(&text).unwrap_err();
        assert!(e.to_string().contains("not a readable TIFF"), "{e}");
    }

    /// GDAL's gdal_translate; missing, it fails the test unless skips are allowed
    /// ([`crate::testing`]).
    fn gdal_translate() -> Option<PathBuf> {
        crate::testing::require_tool("gdal_translate")
    }

    #[test]
    fn read_matches_gdal_written_tiled_lzw_and_int16_files() {
        let Some(gdal) = gdal_translate() else {
            return;
        };
        let dir = tempfile::tempdir().unwrap();
        // A larger grid so that 16x16 tiles leave partial edge tiles.
        let (width, height) = (37, 21);
        let values: Vec<f64> = (0..width * height)
            .map(|i| ((i % width) as f64 * 0.75 - (i / width) as f64 * 0.5).round())
            .collect();
        let mut r = Raster {
            origin_x: 120_000.0,
            origin_y: 480_010.0,
            cell_x: 1.0,
            cell_y: 1.0,
            width,
            height,
            nodata: Some(-9999.0),
            values,
        };
        r.values[40] = -9999.0;
        let src = dir.path().join("src.tif");
        write(&src, &r, 28992).unwrap();
        let tiled = [
            "-co",
            "TILED=YES",
            "-co",
            "BLOCKXSIZE=16",
            "-co",
            "BLOCKYSIZE=16",
        ];
        let cases: Vec<Vec<&str>> = vec![
            tiled.to_vec(),
            vec!["-co", "COMPRESS=LZW"],
            [
                &["-ot", "Int16", "-co", "COMPRESS=LZW", "-co", "PREDICTOR=2"][..],
                &tiled,
            ]
            .concat(),
            vec!["-ot", "Int16", "-co", "COMPRESS=DEFLATE"],
            [
                &[
                    "-ot",
                    "Float32",
                    "-co",
                    "COMPRESS=DEFLATE",
                    "-co",
                    "PREDICTOR=3",
                ][..],
                &tiled,
            ]
            .concat(),
            vec!["-ot", "Float64", "-co", "COMPRESS=LZW"],
            [
                &[
                    "-ot",
                    "Float32",
                    "-co",
                    "COMPRESS=LZW",
                    "-co",
                    "PREDICTOR=3",
                ][..],
                &tiled,
            ]
            .concat(),
            [
                &[
                    "-ot",
                    "Int16",
                    "-co",
                    "COMPRESS=LZW",
                    "-co",
                    "PREDICTOR=2",
                    "-co",
                    "ENDIANNESS=BIG",
                ][..],
                &tiled,
            ]
            .concat(),
            vec![
                "-ot",
                "Float32",
                "-co",
                "COMPRESS=LZW",
                "-co",
                "PREDICTOR=3",
                "-co",
                "ENDIANNESS=BIG",
            ],
        ];
        for (i, args) in cases.iter().enumerate() {
            let dst = dir.path().join(format!("gdal{i}.tif"));
            let status = Command::new(&gdal)
                .args(["-q"])
                .args(args)
                .arg(&src)
                .arg(&dst)
                .status()
                .unwrap();
            assert!(status.success(), "gdal_translate {args:?}");
            let back = read(&dst).unwrap_or_else(|e| panic!("case {args:?}: {e}"));
            assert_eq!(back.epsg, Some(28992), "case {args:?}");
            assert_eq!(back.raster, r, "case {args:?}");
            assert_eq!(back.raster.get(3, 1), None);
        }
    }
}
