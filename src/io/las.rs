//! LAS/LAZ reading: header facts, the coordinate reference system and a streaming
//! reader of [`LidarPoint`]s in bounded memory.
//!
//! [`open`] reads and checks the header (signature, scale factors, that the data can
//! hold the points the header promises) and the CRS records; [`LasSource::next_chunk`]
//! and [`LasSource::read_chunks`] then decode the points in chunks into one reused
//! buffer, so memory stays bounded whatever the file size. LAS 1.0-1.4 and point
//! formats 0-10 are decoded by the `las` crate (LAZ through `laz`); parallel LAZ
//! decoding is tetto's own, chunk by chunk on rayon's pool, so that the stack guard
//! (below) covers it. Points keep x, y, z, the ASPRS class (the low five
//! bits for formats 0-5, the full byte for 6-10), return number and number of returns.
//!
//! # Coordinate reference system
//!
//! A file may carry an OGC WKT record (`LASF_Projection` 2112) and/or GeoTIFF keys
//! (`LASF_Projection` 34735 with 34736/34737). [`CrsInfo`] reports what was found:
//!
//! - WKT: the EPSG code is the `AUTHORITY["EPSG","n"]` (WKT1) or `ID["EPSG",n]` (WKT2)
//!   that is a direct child of the top-level node. For a compound CRS (`COMPD_CS`,
//!   `COMPOUNDCRS`) the horizontal component's code is used, because that is the SRID
//!   the footprints and PostGIS speak; the vertical code is kept in
//!   [`CrsInfo::vertical_epsg`]. Linear units from the top-level `UNIT`/`LENGTHUNIT`
//!   (or the first axis' `LENGTHUNIT` in WKT2), by conversion factor, then by name.
//! - GeoTIFF: `ProjectedCSTypeGeoKey` (3072), else `GeographicTypeGeoKey` (2048);
//!   values outside 1024..=32766 (32767 is "user-defined") give no code. Linear units
//!   from `ProjLinearUnitsGeoKey` (3076): 9001 metre, 9002 foot, 9003 US survey foot.
//!
//! **When both are present, WKT wins**, for the EPSG code and for the units, even if
//! the WKT has no EPSG code and the GeoTIFF keys have one: LAS 1.4 makes WKT the
//! normative CRS (global-encoding WKT bit; GeoTIFF keys are legacy), and GeoTIFF keys
//! left behind by converters are the more likely to be stale (the Nebraska sample's
//! keys name a metre CRS for data in US feet). When the two disagree (different code,
//! one without a code, or different units) [`CrsInfo::both_present_and_disagree`] is
//! set and a warning is logged; the importer should then ask for an explicit SRID.
//!
//! # Failure modes
//!
//! Every [`LasError`] names the file: missing file, not a LAS file (wrong signature),
//! unreadable header or VLRs, a LAZ chunk table that cannot be read (it sits at the
//! end of the file, so a cut-off LAZ fails here, at open), an extended VLR longer than
//! the file or a LAZ chunk table with more chunks than the file can hold (both checked
//! before `las`/`laz` allocate them), a scale factor that is 0 or not finite, a header point
//! count larger than the file can hold (LAS) or than the LAZ chunk table lists, and
//! point data that cannot be decoded (truncated or corrupt LAZ). The LAZ decoder is
//! run under `catch_unwind`: a panic inside `laz` on corrupt input (its arithmetic
//! decoder asserts, e.g. `sym < (1 << 16)`) becomes [`LasError::Corrupt`], never a
//! crash of the importer. The default panic hook still prints that message to
//! stderr; the CLI may install a quieter hook.
//!
//! # Runaway recursion in the LAZ GPS-time decoder
//!
//! `laz` 0.13 (the newest release) decodes GPS times recursively: a "switch
//! sequence" code makes the decoder call itself, and corrupt data (a run of 0xFF
//! bytes, say) can keep producing that code, so the recursion only ends when the
//! stack does. A stack overflow aborts the process; `catch_unwind` cannot stop it.
//! The guard: the decoder reads its input one byte at a time through a reader that
//! measures how far the stack has grown below the point where decoding started on
//! that thread, and fails the read (so the decoder unwinds with an error,
//! [`LasError::Corrupt`]) beyond [`LAZ_STACK_BUDGET`]. Parallel decoding is tetto's
//! own (`laz_chunks`), not `las`'s: each chunk is decoded on a rayon thread through
//! the guard, with the guard's base set on that thread, so sequential and parallel
//! decoding are guarded alike. That covers the point-wise decoder of formats 0-5 (a
//! GPS time in 1, 3, 4 and 5). Formats 6-10 use the layered decoder, which reads each
//! chunk's layers into memory first and recurses the same way (`las/point6.rs`); for
//! them there is no read to check and the abort remains possible until `laz` bounds
//! the recursion.

use std::cell::Cell;
use std::fmt;
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use las::crs::GeoTiffData;
use las::{PointData, PointDataBuilder, Reader, ReaderOptions};

use crate::geom::LidarPoint;

mod laz_chunks;
use laz_chunks::LazChunks;

/// Where the CRS in [`CrsInfo`] came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CrsSource {
    /// The OGC WKT record (`LASF_Projection` 2112).
    Wkt,
    /// GeoTIFF keys (`LASF_Projection` 34735).
    GeoTiff,
    /// No CRS record in the file.
    None,
}

/// Horizontal linear unit of the coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinearUnit {
    Metre,
    /// International foot, 0.3048 m.
    Foot,
    /// US survey foot, 1200/3937 m.
    UsFoot,
    /// No unit given, or one tetto does not know (also degrees).
    Unknown,
}

impl LinearUnit {
    /// Metres per unit, when known.
    pub fn metres(self) -> Option<f64> {
        match self {
            LinearUnit::Metre => Some(1.0),
            LinearUnit::Foot => Some(0.3048),
            LinearUnit::UsFoot => Some(1200.0 / 3937.0),
            LinearUnit::Unknown => None,
        }
    }

    fn from_epsg(code: u32) -> LinearUnit {
        match code {
            9001 => LinearUnit::Metre,
            9002 => LinearUnit::Foot,
            9003 => LinearUnit::UsFoot,
            _ => LinearUnit::Unknown,
        }
    }

    fn from_factor(f: f64) -> LinearUnit {
        if (f - 1.0).abs() < 1e-9 {
            LinearUnit::Metre
        } else if (f - 0.3048).abs() < 1e-9 {
            LinearUnit::Foot
        } else if (f - 1200.0 / 3937.0).abs() < 1e-9 {
            LinearUnit::UsFoot
        } else {
            LinearUnit::Unknown
        }
    }

    fn from_name(name: &str) -> LinearUnit {
        let n: String = name
            .chars()
            .filter(|c| c.is_ascii_alphanumeric())
            .collect::<String>()
            .to_ascii_lowercase();
        match n.as_str() {
            "metre" | "meter" | "metres" | "meters" | "m" => LinearUnit::Metre,
            "foot" | "feet" | "ft" | "internationalfoot" | "footinternational" => LinearUnit::Foot,
            "ussurveyfoot" | "footus" | "usfoot" | "ftus" | "ussurveyfeet" => LinearUnit::UsFoot,
            _ => LinearUnit::Unknown,
        }
    }
}

/// The coordinate reference system as the file records it. See the module doc for
/// the rule when WKT and GeoTIFF records are both present.
#[derive(Debug, Clone, PartialEq)]
pub struct CrsInfo {
    /// Horizontal EPSG code of the winning record, if it names one.
    pub epsg: Option<u32>,
    /// Vertical EPSG code of a compound WKT CRS (or `VerticalCSTypeGeoKey`).
    pub vertical_epsg: Option<u32>,
    pub source: CrsSource,
    pub units: LinearUnit,
    /// Both a WKT record and GeoTIFF keys are present and they differ in EPSG code
    /// (including one naming a code and the other none) or in units.
    pub both_present_and_disagree: bool,
    /// What the GeoTIFF keys said, when WKT won over them (for messages).
    pub geotiff_epsg: Option<u32>,
    /// The WKT text, if present.
    pub wkt: Option<String>,
}

impl CrsInfo {
    fn none() -> CrsInfo {
        CrsInfo {
            epsg: None,
            vertical_epsg: None,
            source: CrsSource::None,
            units: LinearUnit::Unknown,
            both_present_and_disagree: false,
            geotiff_epsg: None,
            wkt: None,
        }
    }
}

/// Axis-aligned bounds from the header.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds3 {
    pub min: [f64; 3],
    pub max: [f64; 3],
}

/// What went wrong reading a LAS/LAZ file; every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum LasError {
    #[error("las file '{path}': file not found")]
    NotFound { path: PathBuf },
    #[error("las file '{path}': cannot read")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("las file '{path}': not a LAS/LAZ file (starts with {found:?}, expected \"LASF\")")]
    NotLas { path: PathBuf, found: String },
    #[error("las file '{path}': invalid header or VLRs")]
    Header {
        path: PathBuf,
        #[source]
        source: las::Error,
    },
    #[error("las file '{path}': cannot read the LAZ chunk table or VLRs (truncated file?)")]
    LazIndex {
        path: PathBuf,
        #[source]
        source: las::Error,
    },
    #[error("las file '{path}': {axis} scale factor {scale} is not usable (must be finite and non-zero)")]
    Scale {
        path: PathBuf,
        axis: char,
        scale: f64,
    },
    #[error("las file '{path}': the extended VLR at byte {start} claims {length} bytes, past the end of the file ({file_len} bytes)")]
    EvlrTooLong {
        path: PathBuf,
        start: u64,
        length: u64,
        file_len: u64,
    },
    #[error("las file '{path}': the LAZ chunk table claims {chunks} chunks, more than {file_len} bytes can hold")]
    LazChunkCount {
        path: PathBuf,
        chunks: u32,
        file_len: u64,
    },
    #[error(
        "las file '{path}': header says {declared} points but the data holds at most {available}"
    )]
    TooFewPoints {
        path: PathBuf,
        declared: u64,
        available: u64,
    },
    #[error("las file '{path}': point data corrupt or truncated after {read} of {declared} points: {reason}")]
    Corrupt {
        path: PathBuf,
        read: u64,
        declared: u64,
        reason: String,
    },
}

/// An opened LAS/LAZ file: header facts, CRS and the point stream.
///
/// Not `Send` (the `las` reader is a boxed trait object without a `Send` bound):
/// open it on the thread that reads it, e.g. inside `spawn_blocking`.
pub struct LasSource {
    pub path: PathBuf,
    /// LAS version as (major, minor).
    pub version: (u8, u8),
    /// Point data record format, 0-10.
    pub point_format: u8,
    pub compressed: bool,
    /// Number of points the header declares.
    pub point_count: u64,
    pub bounds: Bounds3,
    /// Scale factors (x, y, z).
    pub scale: [f64; 3],
    /// Offsets (x, y, z).
    pub offset: [f64; 3],
    pub crs: CrsInfo,
    reader: Reader,
    /// The parallel LAZ decoder; `None` for LAS and for sequential decoding, which
    /// go through `reader`.
    laz: Option<LazChunks>,
    read: u64,
    raw: PointData,
    points: Vec<LidarPoint>,
}

impl fmt::Debug for LasSource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("LasSource")
            .field("path", &self.path)
            .field("version", &self.version)
            .field("point_format", &self.point_format)
            .field("compressed", &self.compressed)
            .field("point_count", &self.point_count)
            .field("bounds", &self.bounds)
            .field("crs", &self.crs)
            .field("read", &self.read)
            .finish()
    }
}

/// Opens a LAS/LAZ file with parallel LAZ decoding, and checks its header.
pub fn open(path: impl AsRef<Path>) -> Result<LasSource, LasError> {
    open_with(path, true)
}

/// Opens a LAS/LAZ file; `parallel` selects multi-threaded LAZ decoding (rayon's
/// global pool).
pub fn open_with(path: impl AsRef<Path>, parallel: bool) -> Result<LasSource, LasError> {
    let path = path.as_ref().to_path_buf();
    let io_err = |source: std::io::Error| {
        if source.kind() == std::io::ErrorKind::NotFound {
            LasError::NotFound { path: path.clone() }
        } else {
            LasError::Io {
                path: path.clone(),
                source,
            }
        }
    };
    let mut file = File::open(&path).map_err(io_err)?;
    let file_len = file.metadata().map_err(io_err)?.len();

    let mut sig = [0u8; 4];
    let got = read_up_to(&mut file, &mut sig).map_err(io_err)?;
    if got < 4 || &sig != b"LASF" {
        return Err(LasError::NotLas {
            path: path.clone(),
            found: String::from_utf8_lossy(&sig[..got]).into_owned(),
        });
    }
    file.seek(SeekFrom::Start(0)).map_err(io_err)?;
    let raw = las::raw::Header::read_from(&mut BufReader::new(&mut file)).map_err(|source| {
        LasError::Header {
            path: path.clone(),
            source,
        }
    })?;
    let scales = [raw.x_scale_factor, raw.y_scale_factor, raw.z_scale_factor];
    for (axis, scale) in ['x', 'y', 'z'].into_iter().zip(scales) {
        if !scale.is_finite() || scale == 0.0 {
            return Err(LasError::Scale {
                path: path.clone(),
                axis,
                scale,
            });
        }
    }
    // The `las` crate allocates an extended VLR's claimed length (a u64) before
    // reading it: a corrupt length would abort the process. Check it against the file.
    if let Some(evlr) = raw.evlr {
        let start = evlr.start_of_first_evlr;
        let mut len = [0u8; 8];
        // reserved (2), user id (16), record id (2), then the u64 length.
        if file.seek(SeekFrom::Start(start.saturating_add(20))).is_ok()
            && read_up_to(&mut file, &mut len).map_err(io_err)? == 8
        {
            let length = u64::from_le_bytes(len);
            if start.saturating_add(60).saturating_add(length) > file_len {
                return Err(LasError::EvlrTooLong {
                    path,
                    start,
                    length,
                    file_len,
                });
            }
        }
    }
    // Likewise `laz` reserves room for the chunk table's u32 count before reading it.
    // Every chunk takes at least 4 bytes of point data (it starts with a raw point).
    if raw.point_data_record_format & 0xc0 != 0 {
        let data_start = u64::from(raw.offset_to_point_data);
        if let Some(chunks) = laz_chunk_count(&mut file, data_start).map_err(io_err)? {
            if u64::from(chunks) > file_len.saturating_sub(data_start) / 4 {
                return Err(LasError::LazChunkCount {
                    path,
                    chunks,
                    file_len,
                });
            }
        }
    }
    file.seek(SeekFrom::Start(0)).map_err(io_err)?;

    // Parallel LAZ decoding is `laz_chunks`'s (see the module doc); `las`'s reader
    // reads the header and, for sequential decoding, the points.
    let options = ReaderOptions::default().with_laz_parallelism(las::LazParallelism::No);
    let reader = catch_unwind(AssertUnwindSafe(|| {
        Reader::with_options(StackGuard(BufReader::with_capacity(1 << 20, file)), options)
    }))
    .map_err(|panic| LasError::Corrupt {
        path: path.clone(),
        read: 0,
        declared: 0,
        reason: panic_message(&*panic),
    })?
    .map_err(|source| {
        // LAZ sets the top bit of the format byte; its reader needs the chunk table
        // at the end of the file, the first thing lost when a file is cut off.
        if raw.point_data_record_format & 0x80 != 0 {
            LasError::LazIndex {
                path: path.clone(),
                source,
            }
        } else {
            LasError::Header {
                path: path.clone(),
                source,
            }
        }
    })?;

    let header = reader.header();
    let format = header.point_format();
    let point_count = header.number_of_points();
    let compressed = format.is_compressed;
    if !compressed {
        let record_len = u64::from(raw.point_data_record_length);
        let start = u64::from(raw.offset_to_point_data);
        let available = file_len.saturating_sub(start) / record_len.max(1);
        if available < point_count {
            return Err(LasError::TooFewPoints {
                path,
                declared: point_count,
                available,
            });
        }
    }
    let point_format = format.to_u8().map_err(|source| LasError::Header {
        path: path.clone(),
        source,
    })?;
    let b = header.bounds();
    let t = header.transforms();
    let crs = crs_of(header, &path);
    let raw_points = PointDataBuilder::new().for_header(header).build();
    let corrupt = |reason: String| LasError::Corrupt {
        path: path.clone(),
        read: 0,
        declared: point_count,
        reason,
    };
    let laz_vlr = if compressed {
        Some(
            header
                .laz_vlr()
                .map_err(|e| corrupt(crate::error::chain(&e)))?,
        )
    } else {
        None
    };
    // The decoders write records of the LAZ items' size into buffers of the header's
    // record length: the two must agree.
    if let Some(vlr) = &laz_vlr {
        let record_len = u64::from(raw.point_data_record_length);
        if vlr.items_size() != record_len {
            return Err(corrupt(format!(
                "the LAZ items describe {}-byte points, the header {record_len}-byte ones",
                vlr.items_size()
            )));
        }
    }
    let laz = match laz_vlr.filter(|_| parallel) {
        Some(vlr) => {
            let file = File::open(&path).map_err(io_err)?;
            let start = u64::from(raw.offset_to_point_data);
            LazChunks::open(file, vlr, start, point_count, file_len).map_err(corrupt)?
        }
        None => None,
    };
    Ok(LasSource {
        version: (header.version().major, header.version().minor),
        point_format,
        compressed,
        point_count,
        bounds: Bounds3 {
            min: [b.min.x, b.min.y, b.min.z],
            max: [b.max.x, b.max.y, b.max.z],
        },
        scale: [t.x.scale, t.y.scale, t.z.scale],
        offset: [t.x.offset, t.y.offset, t.z.offset],
        crs,
        reader,
        laz,
        read: 0,
        raw: raw_points,
        points: Vec::new(),
        path,
    })
}

impl LasSource {
    /// Points decoded so far.
    pub fn points_read(&self) -> u64 {
        self.read
    }

    /// Decodes the next at most `chunk` points into the reused buffer; `Ok(None)` at
    /// the end. Fewer points in the data than the header declares is an error.
    pub fn next_chunk(&mut self, chunk: usize) -> Result<Option<&[LidarPoint]>, LasError> {
        let left = self.point_count - self.read;
        if left == 0 {
            return Ok(None);
        }
        let want = left.min(chunk.max(1) as u64);
        let corrupt = |read: u64, reason: String| LasError::Corrupt {
            path: self.path.clone(),
            read,
            declared: self.point_count,
            reason,
        };
        let ends_early = |read: u64| corrupt(read, "the point data ends early".into());
        // The parallel decoder hands out what is left of its batch, at most `want`
        // points; the sequential reader fills `want` unless the data ends.
        let (bytes, record_len) = match self.laz.as_mut() {
            Some(laz) => {
                let record_len = laz.record_len();
                let bytes = laz
                    .next(want, self.read)
                    .map_err(|e| corrupt(e.first_point, e.reason))?;
                if bytes.is_empty() {
                    return Err(ends_early(self.read));
                }
                (bytes, record_len)
            }
            None => {
                fill_sequential(&mut self.reader, &mut self.raw, want, self.read)
                    .map_err(|(read, reason)| corrupt(read, reason))?;
                (self.raw.raw_bytes(), self.raw.record_len())
            }
        };
        decode_into(bytes, record_len, &self.raw, &mut self.points);
        self.read += self.points.len() as u64;
        Ok(Some(&self.points))
    }

    /// The file's points in chunks that [`LasSource::read_chunk`] decodes one by one:
    /// the LAZ chunk table's chunks, or for uncompressed LAS runs of `las_chunk_points`.
    /// `None` for a LAZ file that is decoded sequentially (opened so, or a chunk too
    /// large for whole-chunk decoding).
    pub fn chunk_layout(&self, las_chunk_points: u64) -> Option<ChunkLayout> {
        if let Some(laz) = &self.laz {
            return Some(ChunkLayout::from_sizes(laz.chunk_points()));
        }
        if self.compressed {
            return None;
        }
        let size = las_chunk_points.max(1);
        let full = self.point_count / size;
        let rest = self.point_count % size;
        let sizes = std::iter::repeat_n(size, full as usize).chain((rest > 0).then_some(rest));
        Some(ChunkLayout::from_sizes(sizes))
    }

    /// Decodes the points of chunk `chunk` of `layout` (this file's
    /// [`LasSource::chunk_layout`]) into the reused buffer. Random access: do not mix
    /// with [`LasSource::next_chunk`] on one source.
    pub fn read_chunk(
        &mut self,
        layout: &ChunkLayout,
        chunk: usize,
    ) -> Result<&[LidarPoint], LasError> {
        let corrupt = |read: u64, reason: String| LasError::Corrupt {
            path: self.path.clone(),
            read,
            declared: self.point_count,
            reason,
        };
        let range = layout
            .points(chunk)
            .filter(|r| r.end <= self.point_count)
            .ok_or_else(|| {
                corrupt(
                    0,
                    format!("there is no chunk {chunk} (the file has {})", layout.len()),
                )
            })?;
        let (bytes, record_len) = match self.laz.as_mut() {
            Some(laz) => {
                let record_len = laz.record_len();
                let bytes = laz
                    .decode_one(chunk, range.start)
                    .map_err(|e| corrupt(e.first_point, e.reason))?;
                (bytes, record_len)
            }
            None if !self.compressed => {
                self.reader
                    .seek(range.start)
                    .map_err(|e| corrupt(range.start, crate::error::chain(&e)))?;
                let want = range.end - range.start;
                fill_sequential(&mut self.reader, &mut self.raw, want, range.start)
                    .map_err(|(read, reason)| corrupt(read, reason))?;
                (self.raw.raw_bytes(), self.raw.record_len())
            }
            None => {
                return Err(corrupt(
                    0,
                    "the LAZ file has no chunk table to read its chunks one by one".into(),
                ))
            }
        };
        decode_into(bytes, record_len, &self.raw, &mut self.points);
        Ok(&self.points)
    }

    /// Streams all remaining points through `f`, `chunk` points at a time, in file
    /// order; returns the number of points passed. Stops at the first error of `f`.
    pub fn read_chunks<E>(
        &mut self,
        chunk: usize,
        mut f: impl FnMut(&[LidarPoint]) -> Result<(), E>,
    ) -> Result<u64, E>
    where
        E: From<LasError>,
    {
        let mut n = 0;
        while let Some(points) = self.next_chunk(chunk)? {
            n += points.len() as u64;
            f(points)?;
        }
        Ok(n)
    }
}

/// A file's points in chunks that decode one by one: the LAZ chunk table's, or runs
/// of a fixed number of points for uncompressed LAS ([`LasSource::chunk_layout`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChunkLayout {
    /// The first point of every chunk, then the number of points.
    starts: Vec<u64>,
}

impl ChunkLayout {
    /// Chunks of the given sizes, in file order.
    fn from_sizes(sizes: impl IntoIterator<Item = u64>) -> ChunkLayout {
        let mut starts = vec![0];
        for n in sizes {
            let last = starts[starts.len() - 1];
            starts.push(last + n);
        }
        ChunkLayout { starts }
    }

    /// Number of chunks.
    pub fn len(&self) -> usize {
        self.starts.len() - 1
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The chunk holding point `index` (0-based, in file order); `None` past the end.
    pub fn chunk_of(&self, index: u64) -> Option<usize> {
        let k = self.starts.partition_point(|&s| s <= index);
        (k > 0 && k < self.starts.len()).then(|| k - 1)
    }

    /// The points of chunk `chunk`, as indexes in file order; `None` past the end.
    pub fn points(&self, chunk: usize) -> Option<std::ops::Range<u64>> {
        Some(*self.starts.get(chunk)?..*self.starts.get(chunk + 1)?)
    }
}

/// Fills `raw` with the next `want` points of the sequential reader, under the stack
/// guard; `first` is the index of the first one. Fewer points than asked for is an error:
/// the index where the data ended and why.
fn fill_sequential(
    reader: &mut Reader,
    raw: &mut PointData,
    want: u64,
    first: u64,
) -> Result<(), (u64, String)> {
    let got = guarded(|| {
        reader
            .fill_points(want, raw)
            .map_err(|e| crate::error::chain(&e))
    })
    .map_err(|reason| (first, reason))?;
    if got < want {
        return Err((first + got, "the point data ends early".into()));
    }
    Ok(())
}

/// Replaces `out` with the points of `bytes`, records of `raw`'s format.
fn decode_into(bytes: &[u8], record_len: usize, raw: &PointData, out: &mut Vec<LidarPoint>) {
    out.clear();
    decode_records(
        bytes,
        record_len,
        raw.format().is_extended,
        raw.transforms(),
        out,
    );
}

/// Converts raw point records (`record_len` bytes each, `extended` for formats 6-10)
/// to [`LidarPoint`]s in one pass over the bytes.
///
/// Offsets are the LAS record layout shared by all formats: x, y, z as i32 at 0, 4,
/// 8; the return byte at 14 (3+3 bits in formats 0-5, 4+4 bits in 6-10); the class
/// in the low 5 bits of byte 15 (0-5) or byte 16 (6-10). Values equal those of
/// `PointData::x()`, `classification()`, etc., which walk the bytes once per column.
fn decode_records(
    bytes: &[u8],
    record_len: usize,
    extended: bool,
    t: &las::Vector<las::Transform>,
    out: &mut Vec<LidarPoint>,
) {
    let record_len = record_len.max(17);
    let i32_at = |r: &[u8], o: usize| i32::from_le_bytes([r[o], r[o + 1], r[o + 2], r[o + 3]]);
    out.reserve(bytes.len() / record_len);
    for r in bytes.chunks_exact(record_len) {
        let returns = r[14];
        let (return_number, number_of_returns, class) = if extended {
            (returns & 0x0f, returns >> 4, r[16])
        } else {
            (returns & 0x07, (returns >> 3) & 0x07, r[15] & 0x1f)
        };
        out.push(LidarPoint {
            x: t.x.scale * f64::from(i32_at(r, 0)) + t.x.offset,
            y: t.y.scale * f64::from(i32_at(r, 4)) + t.y.offset,
            z: t.z.scale * f64::from(i32_at(r, 8)) + t.z.offset,
            class,
            return_number,
            number_of_returns,
        });
    }
}

/// How far the stack may grow below [`LasSource::next_chunk`] while the LAZ decoder
/// runs, bytes. Sound data needs a few kilobytes; the threads that read points have
/// at least 2 MiB (tokio's blocking pool, rayon, std's default).
pub const LAZ_STACK_BUDGET: usize = 512 << 10;

thread_local! {
    /// Stack address where the running `next_chunk` call on this thread started
    /// decoding, 0 when none is.
    static DECODE_BASE: Cell<usize> = const { Cell::new(0) };
}

/// An address in the caller's stack frame (stacks grow down on every supported
/// target: x86_64, aarch64).
#[inline(never)]
fn stack_address() -> usize {
    let marker = 0u8;
    std::hint::black_box(&marker) as *const u8 as usize
}

/// Runs `decode` with the stack guard armed on this thread (its base is here; see the
/// module doc), a panic inside the decoder coming back as its message.
fn guarded<T>(decode: impl FnOnce() -> Result<T, String>) -> Result<T, String> {
    DECODE_BASE.with(|b| b.set(stack_address()));
    let decoded = catch_unwind(AssertUnwindSafe(decode));
    DECODE_BASE.with(|b| b.set(0));
    decoded.map_err(|panic| panic_message(&*panic))?
}

/// The file as the LAS/LAZ reader sees it. While a decoder runs under [`guarded`] on
/// this thread, every read first checks the stack depth against [`LAZ_STACK_BUDGET`] and fails
/// beyond it; see the module doc.
struct StackGuard<R>(R);

impl<R: Read> Read for StackGuard<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let base = DECODE_BASE.with(Cell::get);
        if base != 0 && base.saturating_sub(stack_address()) > LAZ_STACK_BUDGET {
            return Err(std::io::Error::other(
                "the LAZ decoder recursed too deep (corrupt GPS time data)",
            ));
        }
        self.0.read(buf)
    }
}

impl<R: Seek> Seek for StackGuard<R> {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        self.0.seek(pos)
    }
}

/// The chunk count of a LAZ chunk table, found as `laz` finds it: the i64 at the start
/// of the point data, else the last 8 bytes of the file, gives its offset; the count
/// is the u32 after the table's version. `None` when there is no table to read (`laz`
/// then reports the error).
fn laz_chunk_count(file: &mut File, data_start: u64) -> std::io::Result<Option<u32>> {
    let mut b = [0u8; 8];
    let mut read_i64_at = |file: &mut File, pos: SeekFrom| -> std::io::Result<Option<i64>> {
        file.seek(pos)?;
        Ok((read_up_to(file, &mut b)? == 8).then(|| i64::from_le_bytes(b)))
    };
    let start = i64::try_from(data_start).unwrap_or(i64::MAX);
    let mut table = read_i64_at(file, SeekFrom::Start(data_start))?;
    if table.is_some_and(|t| t <= start) {
        table = match file.seek(SeekFrom::End(-8)) {
            Ok(_) => read_i64_at(file, SeekFrom::End(-8))?,
            Err(_) => None,
        };
    }
    let Some(table) = table.filter(|&t| t > start) else {
        return Ok(None);
    };
    let Some(entry) = read_i64_at(file, SeekFrom::Start(table as u64))? else {
        return Ok(None);
    };
    // version (u32), then number of chunks (u32)
    Ok(Some((entry as u64 >> 32) as u32))
}

fn read_up_to(file: &mut File, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut got = 0;
    while got < buf.len() {
        match file.read(&mut buf[got..])? {
            0 => break,
            n => got += n,
        }
    }
    Ok(got)
}

fn panic_message(panic: &(dyn std::any::Any + Send)) -> String {
    let msg = panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown".into());
    format!("decoder panicked: {msg}")
}

/// Reads the CRS records of a header, applying the module doc's rule.
fn crs_of(header: &las::Header, path: &Path) -> CrsInfo {
    let wkt = header.get_wkt_crs_bytes().map(|b| {
        let end = b.iter().position(|&c| c == 0).unwrap_or(b.len());
        String::from_utf8_lossy(&b[..end]).trim().to_string()
    });
    let geotiff = match header.get_geotiff_crs() {
        Ok(g) => g.map(|g| geotiff_crs(&g.entries)),
        Err(e) => {
            tracing::warn!(path = %path.display(), error = %e, "unreadable GeoTIFF CRS keys, ignored");
            None
        }
    };
    let from_wkt = wkt.as_deref().map(wkt_crs);
    match (from_wkt, geotiff) {
        (Some(w), g) => {
            let disagree = g.is_some_and(|g| g.epsg != w.epsg || g.units != w.units);
            if disagree {
                tracing::warn!(
                    path = %path.display(),
                    wkt_epsg = ?w.epsg,
                    geotiff_epsg = ?g.and_then(|g| g.epsg),
                    wkt_units = ?w.units,
                    geotiff_units = ?g.map(|g| g.units),
                    "WKT and GeoTIFF CRS records disagree; using the WKT"
                );
            }
            CrsInfo {
                epsg: w.epsg,
                vertical_epsg: w.vertical_epsg,
                source: CrsSource::Wkt,
                units: w.units,
                both_present_and_disagree: disagree,
                geotiff_epsg: g.and_then(|g| g.epsg),
                wkt,
            }
        }
        (None, Some(g)) => CrsInfo {
            epsg: g.epsg,
            vertical_epsg: g.vertical_epsg,
            source: CrsSource::GeoTiff,
            units: g.units,
            both_present_and_disagree: false,
            geotiff_epsg: g.epsg,
            wkt: None,
        },
        (None, None) => CrsInfo::none(),
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct ParsedCrs {
    epsg: Option<u32>,
    vertical_epsg: Option<u32>,
    units: LinearUnit,
}

fn geotiff_crs(entries: &[las::crs::GeoTiffKeyEntry]) -> ParsedCrs {
    let key = |id: u16| {
        entries
            .iter()
            .find(|e| e.id == id)
            .and_then(|e| match e.data {
                GeoTiffData::U16(v) => Some(v),
                _ => None,
            })
    };
    let code = |v: Option<u16>| v.filter(|v| (1024..=32766).contains(v)).map(u32::from);
    ParsedCrs {
        epsg: code(key(3072)).or_else(|| code(key(2048))),
        vertical_epsg: code(key(4096)),
        units: key(3076)
            .map(|u| LinearUnit::from_epsg(u32::from(u)))
            .unwrap_or(LinearUnit::Unknown),
    }
}

/// A node of a WKT tree: `KEYWORD[child, ...]`.
#[derive(Debug, Clone, PartialEq)]
enum WktItem {
    Node(String, Vec<WktItem>),
    Text(String),
    Bare(String),
}

/// Parses WKT (1 or 2) into a tree; `None` when it is not well formed.
fn parse_wkt(s: &str) -> Option<WktItem> {
    let chars: Vec<char> = s.chars().collect();
    let mut pos = 0;
    let item = parse_wkt_item(&chars, &mut pos, 0)?;
    Some(item)
}

fn parse_wkt_item(c: &[char], pos: &mut usize, depth: usize) -> Option<WktItem> {
    if depth > 64 {
        return None;
    }
    skip_ws(c, pos);
    if c.get(*pos) == Some(&'"') {
        *pos += 1;
        let mut text = String::new();
        loop {
            match c.get(*pos)? {
                '"' if c.get(*pos + 1) == Some(&'"') => {
                    text.push('"');
                    *pos += 2;
                }
                '"' => {
                    *pos += 1;
                    return Some(WktItem::Text(text));
                }
                ch => {
                    text.push(*ch);
                    *pos += 1;
                }
            }
        }
    }
    let start = *pos;
    while let Some(ch) = c.get(*pos) {
        if matches!(ch, '[' | '(' | ']' | ')' | ',') {
            break;
        }
        *pos += 1;
    }
    let word: String = c[start..*pos].iter().collect::<String>().trim().to_string();
    skip_ws(c, pos);
    if matches!(c.get(*pos), Some('[') | Some('(')) {
        *pos += 1;
        let mut children = Vec::new();
        loop {
            skip_ws(c, pos);
            if matches!(c.get(*pos)?, ']' | ')') {
                *pos += 1;
                break;
            }
            children.push(parse_wkt_item(c, pos, depth + 1)?);
            skip_ws(c, pos);
            match c.get(*pos)? {
                ',' => *pos += 1,
                ']' | ')' => {
                    *pos += 1;
                    break;
                }
                _ => return None,
            }
        }
        Some(WktItem::Node(word.to_ascii_uppercase(), children))
    } else if word.is_empty() {
        None
    } else {
        Some(WktItem::Bare(word))
    }
}

fn skip_ws(c: &[char], pos: &mut usize) {
    while c.get(*pos).is_some_and(|ch| ch.is_whitespace()) {
        *pos += 1;
    }
}

fn wkt_children(item: &WktItem) -> &[WktItem] {
    match item {
        WktItem::Node(_, ch) => ch,
        _ => &[],
    }
}

fn wkt_keyword(item: &WktItem) -> &str {
    match item {
        WktItem::Node(k, _) => k,
        _ => "",
    }
}

/// The EPSG code of the last `AUTHORITY`/`ID` child of `node` naming EPSG.
fn wkt_epsg_of(node: &WktItem) -> Option<u32> {
    wkt_children(node)
        .iter()
        .rev()
        .filter(|c| matches!(wkt_keyword(c), "AUTHORITY" | "ID"))
        .find_map(|c| {
            let ch = wkt_children(c);
            let auth = match ch.first()? {
                WktItem::Text(t) | WktItem::Bare(t) => t,
                _ => return None,
            };
            if !auth.eq_ignore_ascii_case("EPSG") {
                return None;
            }
            match ch.get(1)? {
                WktItem::Text(t) | WktItem::Bare(t) => t.trim().parse().ok(),
                _ => None,
            }
        })
}

fn wkt_unit_of(node: &WktItem) -> LinearUnit {
    let unit_node = wkt_children(node)
        .iter()
        .rev()
        .find(|c| matches!(wkt_keyword(c), "UNIT" | "LENGTHUNIT"))
        .or_else(|| {
            // WKT2 may give the unit per axis only.
            wkt_children(node)
                .iter()
                .filter(|c| wkt_keyword(c) == "AXIS")
                .find_map(|axis| {
                    wkt_children(axis)
                        .iter()
                        .find(|c| matches!(wkt_keyword(c), "UNIT" | "LENGTHUNIT"))
                })
        });
    let Some(unit) = unit_node else {
        return LinearUnit::Unknown;
    };
    if let Some(code) = wkt_epsg_of(unit) {
        let u = LinearUnit::from_epsg(code);
        if u != LinearUnit::Unknown {
            return u;
        }
    }
    let ch = wkt_children(unit);
    let by_factor = match ch.get(1) {
        Some(WktItem::Bare(f)) => f.parse().ok().map(LinearUnit::from_factor),
        _ => None,
    };
    match by_factor {
        Some(u) if u != LinearUnit::Unknown => u,
        _ => match ch.first() {
            Some(WktItem::Text(name)) => LinearUnit::from_name(name),
            _ => LinearUnit::Unknown,
        },
    }
}

fn wkt_crs(wkt: &str) -> ParsedCrs {
    let Some(root) = parse_wkt(wkt) else {
        return ParsedCrs {
            epsg: None,
            vertical_epsg: None,
            units: LinearUnit::Unknown,
        };
    };
    let kw = wkt_keyword(&root);
    if matches!(kw, "COMPD_CS" | "COMPOUNDCRS") {
        let horizontal = wkt_children(&root).iter().find(|c| {
            matches!(
                wkt_keyword(c),
                "PROJCS" | "GEOGCS" | "PROJCRS" | "PROJECTEDCRS" | "GEOGCRS" | "GEODCRS"
            )
        });
        let vertical = wkt_children(&root)
            .iter()
            .find(|c| matches!(wkt_keyword(c), "VERT_CS" | "VERTCRS" | "VERTICALCRS"));
        ParsedCrs {
            epsg: horizontal.and_then(wkt_epsg_of),
            vertical_epsg: vertical.and_then(wkt_epsg_of),
            units: horizontal.map(wkt_unit_of).unwrap_or(LinearUnit::Unknown),
        }
    } else {
        ParsedCrs {
            epsg: wkt_epsg_of(&root),
            vertical_epsg: None,
            units: wkt_unit_of(&root),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A shared data file; missing, it fails the test unless skips are allowed
    /// ([`crate::testing`]).
    fn data(rel: &str) -> Option<PathBuf> {
        crate::testing::require_data(rel)
    }

    fn count_all(src: &mut LasSource) -> Result<(u64, [u64; 256]), LasError> {
        let mut classes = [0u64; 256];
        let n = src.read_chunks(50_000, |pts| {
            for p in pts {
                classes[usize::from(p.class)] += 1;
            }
            Ok::<(), LasError>(())
        })?;
        Ok((n, classes))
    }

    /// Shared file `rel` with `patch` applied, written as `name` into a new temporary
    /// directory (removed when the returned guard drops); `None` as [`data`] gives it.
    fn patched_copy(
        rel: &str,
        name: &str,
        patch: impl FnOnce(&mut Vec<u8>),
    ) -> Option<(tempfile::TempDir, PathBuf)> {
        let mut bytes = std::fs::read(data(rel)?).unwrap();
        patch(&mut bytes);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(name);
        std::fs::write(&path, &bytes).unwrap();
        Some((dir, path))
    }

    #[test]
    fn a_chunk_layout_finds_each_points_chunk() {
        let layout = ChunkLayout::from_sizes([3, 5, 2]);
        assert_eq!(layout.len(), 3);
        let chunks: Vec<Option<usize>> = (0..11).map(|i| layout.chunk_of(i)).collect();
        let mut want = vec![Some(0); 3];
        want.extend([Some(1); 5]);
        want.extend([Some(2); 2]);
        want.push(None);
        assert_eq!(chunks, want);
        assert_eq!(layout.points(1), Some(3..8));
        assert_eq!(layout.points(3), None);
    }

    #[test]
    fn chunks_read_one_by_one_in_any_order_are_the_stream() {
        let Some(laz) = data("delft-3dfier-ahn3-bgt/ahn3/ahn3_cropped_1.laz") else {
            return;
        };
        // The same points uncompressed, for LAS's fixed-size chunks.
        let dir = tempfile::tempdir().unwrap();
        let las_path = dir.path().join("cropped_1.las");
        {
            let mut reader = las::Reader::from_path(&laz).unwrap();
            let header = reader.header().clone();
            let mut writer = las::Writer::from_path(&las_path, header).unwrap();
            writer.write_points(&reader.read_all().unwrap()).unwrap();
            writer.close().unwrap();
        }
        for path in [laz, las_path] {
            let mut stream = open(&path).unwrap();
            let mut all = Vec::new();
            stream
                .read_chunks(100_000, |pts| {
                    all.extend_from_slice(pts);
                    Ok::<(), LasError>(())
                })
                .unwrap();
            let mut src = open(&path).unwrap();
            let layout = src.chunk_layout(30_000).unwrap();
            assert!(
                layout.len() > 2,
                "{}: {} chunks",
                path.display(),
                layout.len()
            );
            let mut chunks = vec![Vec::new(); layout.len()];
            for c in (0..layout.len()).rev() {
                let pts = src.read_chunk(&layout, c).unwrap().to_vec();
                let range = layout.points(c).unwrap();
                assert_eq!(pts.len() as u64, range.end - range.start);
                chunks[c] = pts;
            }
            assert_eq!(chunks.concat(), all, "{}", path.display());
            let past = src.read_chunk(&layout, layout.len()).unwrap_err();
            assert!(
                past.to_string().contains(&path.display().to_string()),
                "{past}"
            );
        }
    }

    #[test]
    fn delft_laz_reads_all_points_with_classes_and_no_crs() {
        let (Some(a), Some(b)) = (
            data("delft-3dfier-ahn3-bgt/ahn3/ahn3_cropped_1.laz"),
            data("delft-3dfier-ahn3-bgt/ahn3/ahn3_cropped_2.laz"),
        ) else {
            return;
        };
        let mut total = 0;
        let mut classes = [0u64; 256];
        for p in [a, b] {
            let mut src = open(&p).unwrap();
            assert_eq!(src.version, (1, 2));
            assert_eq!(src.point_format, 1);
            assert_eq!(src.crs.source, CrsSource::None);
            assert_eq!(src.crs.epsg, None);
            let (n, c) = count_all(&mut src).unwrap();
            assert_eq!(n, src.point_count);
            total += n;
            for (t, x) in classes.iter_mut().zip(c) {
                *t += x;
            }
        }
        assert_eq!(total, 848_942);
        assert_eq!(classes[1], 282_445);
        assert_eq!(classes[2], 283_118);
        assert_eq!(classes[6], 280_065);
        assert_eq!(classes[9], 835);
        assert_eq!(classes[26], 2_479);
    }

    #[test]
    fn delft_points_lie_in_header_bounds_with_sane_returns() {
        let Some(p) = data("delft-3dfier-ahn3-bgt/ahn3/ahn3_cropped_2.laz") else {
            return;
        };
        let mut src = open_with(&p, false).unwrap();
        let b = src.bounds;
        let mut max_ret = 0;
        src.read_chunks(10_000, |pts| {
            for q in pts {
                assert!(q.x >= b.min[0] - 1e-3 && q.x <= b.max[0] + 1e-3);
                assert!(q.y >= b.min[1] - 1e-3 && q.y <= b.max[1] + 1e-3);
                assert!(q.z >= b.min[2] - 1e-3 && q.z <= b.max[2] + 1e-3);
                assert!(q.return_number <= q.number_of_returns);
                max_ret = max_ret.max(q.number_of_returns);
            }
            Ok::<(), LasError>(())
        })
        .unwrap();
        assert_eq!(max_ret, 5);
        assert!(b.min[0] > 84_808.0 && b.max[0] < 85_073.0);
    }

    /// The one-pass decoder agrees with the `las` crate's column accessors, for a
    /// legacy (1) and an extended (8) point format.
    #[test]
    fn one_pass_decoding_matches_las_columns() {
        for rel in [
            "delft-3dfier-ahn3-bgt/ahn3/ahn3_cropped_2.laz",
            "france-ignlidarhd-lidarprod/870000_6618000.subset.postValidation.laz",
        ] {
            let Some(p) = data(rel) else { return };
            let mut reader = las::Reader::from_path(&p).unwrap();
            let pd = reader.read_points(20_000).unwrap();
            let mut ours = Vec::new();
            let extended = pd.format().is_extended;
            decode_records(
                pd.raw_bytes(),
                pd.record_len(),
                extended,
                pd.transforms(),
                &mut ours,
            );
            assert_eq!(ours.len(), 20_000);
            let theirs: Vec<LidarPoint> = pd
                .points()
                .map(|q| {
                    let q = q.unwrap();
                    LidarPoint {
                        x: q.x,
                        y: q.y,
                        z: q.z,
                        class: u8::from(q.classification),
                        return_number: q.return_number,
                        number_of_returns: q.number_of_returns,
                    }
                })
                .collect();
            assert_eq!(ours, theirs, "{rel}");
        }
    }

    #[test]
    fn france_las14_has_epsg_2154_from_wkt() {
        let Some(p) = data("france-ignlidarhd-lidarprod/870000_6618000.subset.postValidation.laz")
        else {
            return;
        };
        let mut src = open(&p).unwrap();
        assert_eq!(src.version, (1, 4));
        assert_eq!(src.point_format, 8);
        assert_eq!(src.crs.epsg, Some(2154));
        assert_eq!(src.crs.source, CrsSource::Wkt);
        assert_eq!(src.crs.units, LinearUnit::Metre);
        assert!(!src.crs.both_present_and_disagree);
        let (n, c) = count_all(&mut src).unwrap();
        assert_eq!(n, 70_840);
        assert_eq!(c[6], 6_453);
        assert_eq!(c[208], 468);
    }

    #[test]
    fn autzen_is_in_feet_without_epsg() {
        let Some(p) = data("format-edge-cases/pdal_autzen_trim.laz") else {
            return;
        };
        let mut src = open(&p).unwrap();
        assert_eq!(src.point_format, 3);
        assert_eq!(src.crs.units, LinearUnit::Foot);
        assert_eq!(src.crs.source, CrsSource::Wkt);
        // Both records are user-defined: neither names an EPSG code, and they agree.
        assert_eq!(src.crs.epsg, None);
        assert!(!src.crs.both_present_and_disagree);
        let (n, c) = count_all(&mut src).unwrap();
        assert_eq!(n, 110_000);
        assert_eq!(c[1], 83_893);
        assert_eq!(c[2], 26_107);
    }

    #[test]
    fn nebraska_wkt_wins_over_disagreeing_geotiff() {
        let Some(p) = data("format-edge-cases/laspy_nebraska_wkt_and_geotiff_vlrs.las") else {
            return;
        };
        let mut src = open(&p).unwrap();
        assert_eq!(src.version, (1, 4));
        assert_eq!(src.point_format, 6);
        assert_eq!(src.crs.source, CrsSource::Wkt);
        assert_eq!(src.crs.units, LinearUnit::UsFoot);
        // The WKT names no code; the GeoTIFF keys name 32104 (a metre CRS).
        assert_eq!(src.crs.epsg, None);
        assert_eq!(src.crs.geotiff_epsg, Some(32104));
        assert!(src.crs.both_present_and_disagree);
        let (n, c) = count_all(&mut src).unwrap();
        assert_eq!(n, 25_408);
        assert_eq!(c[6], 3_737);
        assert_eq!(c[5], 10_956);
    }

    #[test]
    fn zero_point_laz_yields_no_chunks() {
        let Some(p) = data("format-edge-cases/bag3d_ahn3_unit_25gn1_1_zero_points.laz") else {
            return;
        };
        let mut src = open(&p).unwrap();
        assert_eq!(src.point_count, 0);
        assert!(src.next_chunk(1000).unwrap().is_none());
    }

    #[test]
    fn missing_file_is_named() {
        let e = open("/nonexistent/tile.laz").unwrap_err();
        assert!(matches!(e, LasError::NotFound { .. }));
        assert!(e.to_string().contains("/nonexistent/tile.laz"), "{e}");
    }

    #[test]
    fn text_named_laz_is_not_las() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("fake.laz");
        std::fs::write(&p, "hello, this is not a point cloud\n").unwrap();
        let e = open(&p).unwrap_err();
        assert!(matches!(e, LasError::NotLas { .. }), "{e}");
        assert!(e.to_string().contains("fake.laz"));
    }

    /// Every truncation of a LAZ file fails cleanly, at open or while reading.
    #[test]
    fn truncated_laz_is_an_error_not_a_panic() {
        let Some(p) = data("delft-3dfier-ahn3-bgt/ahn3/ahn3_cropped_2.laz") else {
            return;
        };
        let bytes = std::fs::read(&p).unwrap();
        let dir = tempfile::tempdir().unwrap();
        for parallel in [true, false] {
            for frac in [0.02, 0.3, 0.5, 0.9, 0.999] {
                let cut = (bytes.len() as f64 * frac) as usize;
                let t = dir.path().join(format!("cut_{cut}.laz"));
                std::fs::write(&t, &bytes[..cut]).unwrap();
                let result = open_with(&t, parallel).and_then(|mut s| count_all(&mut s));
                let e = result.expect_err("a truncated file must not read fully");
                assert!(e.to_string().contains(&format!("cut_{cut}.laz")), "{e}");
                assert!(matches!(e, LasError::LazIndex { .. }), "{e}");
            }
        }
    }

    #[test]
    fn truncated_las_reports_how_many_points_fit() {
        let Some(p) = data("format-edge-cases/laspy_nebraska_wkt_and_geotiff_vlrs.las") else {
            return;
        };
        let bytes = std::fs::read(&p).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let t = dir.path().join("cut.las");
        std::fs::write(&t, &bytes[..bytes.len() / 2]).unwrap();
        let e = open(&t).unwrap_err();
        assert!(
            matches!(e, LasError::TooFewPoints { declared: 25_408, available, .. } if available < 25_408 / 2 + 10),
            "{e}"
        );
    }

    /// A LAZ whose chunk bytes are overwritten with garbage fails with an error.
    #[test]
    fn corrupt_laz_is_an_error_not_a_panic() {
        let Some((_dir, t)) = patched_copy(
            "delft-3dfier-ahn3-bgt/ahn3/ahn3_cropped_2.laz",
            "garbled.laz",
            |bytes| {
                let mid = bytes.len() / 2;
                let mut x: u32 = 12345;
                for b in &mut bytes[mid..mid + 20_000] {
                    x = x.wrapping_mul(1_103_515_245).wrapping_add(12_345);
                    *b = (x >> 16) as u8;
                }
            },
        ) else {
            return;
        };
        for parallel in [true, false] {
            // LAZ has no checksums, so garbage could decode to wrong points; here the
            // arithmetic decoder trips an assertion (a panic inside `laz`), which
            // must come back as an error.
            let e = open_with(&t, parallel)
                .and_then(|mut s| count_all(&mut s))
                .expect_err("garbled chunk must not decode");
            assert!(
                matches!(&e, LasError::Corrupt { read, .. } if *read < 208_432),
                "{e}"
            );
            assert!(e.to_string().contains("garbled.laz"));
        }
    }

    /// tetto's parallel LAZ decoder (`laz_chunks`) hands out the same points, in the
    /// same order, as `las`'s sequential reader, whatever the request size: point
    /// formats 1 and 3 (point-wise, GPS time) and 6 (layered), several chunks each.
    #[test]
    fn parallel_laz_decoding_gives_the_sequential_points() {
        let files = [
            "delft-3dfier-ahn3-bgt/ahn3/ahn3_cropped_2.laz",
            "format-edge-cases/pdal_autzen_trim.laz",
            "france-ignlidarhd-lidarprod/870000_6618000.subset.postCompletion.laz",
        ];
        for rel in files {
            let Some(p) = data(rel) else {
                continue;
            };
            let all =
                |parallel: bool, chunk: usize| {
                    let mut s = open_with(&p, parallel).unwrap();
                    let mut pts = Vec::new();
                    s.read_chunks(chunk, |c| {
                        pts.extend(c.iter().map(|q| {
                            (q.x, q.y, q.z, q.class, q.return_number, q.number_of_returns)
                        }));
                        Ok::<(), LasError>(())
                    })
                    .unwrap();
                    (s.point_format, s.point_count, pts)
                };
            let (format, count, sequential) = all(false, 1_000_000);
            assert_eq!(sequential.len() as u64, count, "{rel}");
            // LASzip's default chunk holds 50,000 points.
            assert!(
                count > 50_000,
                "{rel}: {count} points fill more than one chunk"
            );
            for chunk in [1_000_000, 50_000, 7_777] {
                let (_, _, parallel) = all(true, chunk);
                assert!(
                    parallel == sequential,
                    "{rel} (format {format}), chunk {chunk}"
                );
            }
        }
    }

    /// A LAZ header whose record length is not the LAZ items' size is refused at open,
    /// in both modes: the decoders would write records of one size into buffers of the
    /// other.
    #[test]
    fn laz_items_that_disagree_with_the_record_length_are_an_error() {
        let Some((_dir, t)) = patched_copy(
            "delft-3dfier-ahn3-bgt/ahn3/ahn3_cropped_2.laz",
            "record.laz",
            |bytes| {
                let len = u16::from_le_bytes([bytes[105], bytes[106]]);
                bytes[105..107].copy_from_slice(&(len + 2).to_le_bytes());
            },
        ) else {
            return;
        };
        for parallel in [true, false] {
            let e = open_with(&t, parallel).unwrap_err();
            assert!(matches!(e, LasError::Corrupt { .. }), "{e}");
            assert!(e.to_string().contains("record.laz"), "{e}");
            assert!(e.to_string().contains("LAZ items"), "{e}");
        }
    }

    /// A run of 0xFF bytes in the point data sends `laz`'s GPS-time decoder into a
    /// recursion without end; the stack guard turns it into an error. Test threads
    /// have 2 MiB of stack, like the importer's.
    #[test]
    fn ff_run_in_laz_is_an_error_not_a_stack_overflow() {
        let Some((_dir, t)) = patched_copy(
            "delft-3dfier-ahn3-bgt/ahn3/ahn3_cropped_2.laz",
            "ff.laz",
            |bytes| {
                let mid = bytes.len() / 2;
                bytes[mid..mid + 20_000].fill(0xff);
            },
        ) else {
            return;
        };
        for parallel in [true, false] {
            let e = open_with(&t, parallel)
                .and_then(|mut s| count_all(&mut s))
                .expect_err("a run of 0xFF must not decode");
            assert!(matches!(&e, LasError::Corrupt { .. }), "{e}");
            assert!(e.to_string().contains("ff.laz"), "{e}");
            assert!(e.to_string().contains("recursed too deep"), "{e}");
        }
    }

    /// Found by fuzzing: `laz` reserved room for the chunk table's claimed count
    /// before reading it, so a corrupt count aborted the process.
    #[test]
    fn huge_laz_chunk_count_is_an_error_not_an_abort() {
        let Some((_dir, t)) = patched_copy(
            "delft-3dfier-ahn3-bgt/ahn3/ahn3_cropped_2.laz",
            "chunks.laz",
            |bytes| {
                let start = u32::from_le_bytes(bytes[96..100].try_into().unwrap()) as usize;
                let table =
                    i64::from_le_bytes(bytes[start..start + 8].try_into().unwrap()) as usize;
                bytes[table + 4..table + 8].copy_from_slice(&0xffff_fff0u32.to_le_bytes());
            },
        ) else {
            return;
        };
        for parallel in [true, false] {
            let e = open_with(&t, parallel).unwrap_err();
            assert!(matches!(e, LasError::LazChunkCount { .. }), "{e}");
            assert!(e.to_string().contains("chunks.laz"), "{e}");
        }
    }

    fn patch_point_count(bytes: &mut [u8], n: u32) {
        bytes[107..111].copy_from_slice(&n.to_le_bytes());
    }

    #[test]
    fn header_count_beyond_data_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        if let Some(p) = data("format-edge-cases/laspy_nebraska_wkt_and_geotiff_vlrs.las") {
            let mut bytes = std::fs::read(&p).unwrap();
            patch_point_count(&mut bytes, 30_000);
            // LAS 1.4 also has the 64-bit count at 247.
            bytes[247..255].copy_from_slice(&30_000u64.to_le_bytes());
            let t = dir.path().join("more.las");
            std::fs::write(&t, &bytes).unwrap();
            let e = open(&t).unwrap_err();
            assert!(
                matches!(
                    e,
                    LasError::TooFewPoints {
                        declared: 30_000,
                        available: 25_408,
                        ..
                    }
                ),
                "{e}"
            );
        }
        if let Some(p) = data("delft-3dfier-ahn3-bgt/ahn3/ahn3_cropped_2.laz") {
            let mut bytes = std::fs::read(&p).unwrap();
            patch_point_count(&mut bytes, 250_000);
            let t = dir.path().join("more.laz");
            std::fs::write(&t, &bytes).unwrap();
            for parallel in [true, false] {
                let e = open_with(&t, parallel)
                    .and_then(|mut s| count_all(&mut s))
                    .expect_err("must not read 250,000 points");
                assert!(e.to_string().contains("more.laz"), "{e}");
            }
        }
    }

    #[test]
    fn zero_scale_is_rejected() {
        let Some((_dir, t)) = patched_copy(
            "format-edge-cases/laspy_nebraska_wkt_and_geotiff_vlrs.las",
            "zero_scale.las",
            |bytes| {
                bytes[139..147].copy_from_slice(&0f64.to_le_bytes()); // y scale
            },
        ) else {
            return;
        };
        let e = open(&t).unwrap_err();
        assert!(matches!(e, LasError::Scale { axis: 'y', .. }), "{e}");
        let mut bytes = std::fs::read(&t).unwrap();
        bytes[139..147].copy_from_slice(&f64::NAN.to_le_bytes());
        std::fs::write(&t, &bytes).unwrap();
        assert!(matches!(open(&t).unwrap_err(), LasError::Scale { .. }));
    }

    #[test]
    fn wkt1_compound_uses_horizontal_code() {
        let w = r#"COMPD_CS["Amersfoort / RD New + NAP height",PROJCS["Amersfoort / RD New",GEOGCS["Amersfoort",DATUM["Amersfoort",SPHEROID["Bessel 1841",6377397.155,299.1528128,AUTHORITY["EPSG","7004"]],AUTHORITY["EPSG","6289"]],UNIT["degree",0.0174532925199433,AUTHORITY["EPSG","9122"]],AUTHORITY["EPSG","4289"]],PROJECTION["Oblique_Stereographic"],UNIT["metre",1,AUTHORITY["EPSG","9001"]],AUTHORITY["EPSG","28992"]],VERT_CS["NAP height",VERT_DATUM["Normaal Amsterdams Peil",2005,AUTHORITY["EPSG","5109"]],UNIT["metre",1,AUTHORITY["EPSG","9001"]],AUTHORITY["EPSG","5709"]],AUTHORITY["EPSG","7415"]]"#;
        let c = wkt_crs(w);
        assert_eq!(c.epsg, Some(28992));
        assert_eq!(c.vertical_epsg, Some(5709));
        assert_eq!(c.units, LinearUnit::Metre);
    }

    #[test]
    fn wkt2_id_and_axis_units() {
        let w = r#"PROJCRS["NAD83(2011) / Nebraska (ftUS)",BASEGEOGCRS["NAD83(2011)",DATUM["NAD83 (National Spatial Reference System 2011)",ELLIPSOID["GRS 1980",6378137,298.257222101,LENGTHUNIT["metre",1]]],ID["EPSG",6318]],CONVERSION["SPCS83 Nebraska zone (US Survey feet)",METHOD["Lambert Conic Conformal (2SP)",ID["EPSG",9802]]],CS[Cartesian,2],AXIS["easting (X)",east,ORDER[1],LENGTHUNIT["US survey foot",0.304800609601219,ID["EPSG",9003]]],AXIS["northing (Y)",north,ORDER[2],LENGTHUNIT["US survey foot",0.304800609601219,ID["EPSG",9003]]],ID["EPSG",6493]]"#;
        let c = wkt_crs(w);
        assert_eq!(c.epsg, Some(6493));
        assert_eq!(c.units, LinearUnit::UsFoot);
    }

    #[test]
    fn malformed_wkt_gives_no_code() {
        let c = wkt_crs(r#"PROJCS["x",AUTHORITY["EPSG","2154"]"#);
        assert_eq!(c.epsg, None);
    }
}
