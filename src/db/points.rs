//! The packed point format of `tetto.footprint_points` (see migration V1), and what
//! `tetto.footprint_point_ref` keeps of points left in their files (migration V12).
//!
//! 14 bytes a point, little endian: x, y, z as `i32` millimetres relative to the chunk's
//! origin `(ox, oy, oz)`, the ASPRS class, then return number (high nibble) and number of
//! returns (low nibble). Millimetres keep LiDAR's own precision (AHN, IGN: 1 mm scale)
//! and an i32 spans +-2,147 km around the origin, far beyond any footprint.
//!
//! A coordinate is rounded to the millimetre as a whole ([`to_millimetres`]) and the
//! origin, a whole metre, taken off after; unpacking adds the two as integers and
//! divides once. So a point reads back as the same `f64` whatever its chunk's origin,
//! and the same as a point read from its file by reference ([`millimetre_point`]).

use crate::geom::LidarPoint;

/// Bytes per packed point.
pub const POINT_BYTES: usize = 14;

/// How an import keeps a file's points (`tetto import points --points-mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PointsMode {
    /// Packed into `tetto.footprint_points`.
    #[default]
    Stored,
    /// Left in the file; `tetto.footprint_point_ref` says which chunks hold a
    /// footprint's points, and workers read them from the file.
    Reference,
}

impl PointsMode {
    /// The name in `tetto.point_file.points_mode` and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            PointsMode::Stored => "stored",
            PointsMode::Reference => "reference",
        }
    }
}

/// A coordinate in whole millimetres, as stored.
pub fn to_millimetres(v: f64) -> i64 {
    (v * 1000.0).round() as i64
}

/// The point as stored points read back: coordinates rounded to the millimetre,
/// return numbers kept to a nibble.
pub fn millimetre_point(p: &LidarPoint) -> LidarPoint {
    let m = |v: f64| to_millimetres(v) as f64 / 1000.0;
    LidarPoint {
        x: m(p.x),
        y: m(p.y),
        z: m(p.z),
        class: p.class,
        return_number: p.return_number.min(15),
        number_of_returns: p.number_of_returns.min(15),
    }
}

/// Where one footprint's points are in one file imported by reference: how many,
/// their bounding box and the file's chunks that hold them, ascending.
#[derive(Debug, Clone, PartialEq)]
pub struct PointRef {
    pub npoints: u64,
    pub min: [f64; 3],
    pub max: [f64; 3],
    pub chunks: Vec<i32>,
}

impl PointRef {
    fn new() -> PointRef {
        PointRef {
            npoints: 0,
            min: [f64::INFINITY; 3],
            max: [f64::NEG_INFINITY; 3],
            chunks: Vec::new(),
        }
    }

    /// Counts a point of chunk `chunk`; chunks come in ascending order.
    pub fn push(&mut self, p: &LidarPoint, chunk: i32) {
        self.npoints += 1;
        for (k, v) in [p.x, p.y, p.z].into_iter().enumerate() {
            self.min[k] = self.min[k].min(v);
            self.max[k] = self.max[k].max(v);
        }
        if self.chunks.last() != Some(&chunk) {
            self.chunks.push(chunk);
        }
    }
}

/// The [`PointRef`]s of one file, per footprint, built point by point in file order.
#[derive(Debug, Default)]
pub struct RefBuilder {
    refs: std::collections::BTreeMap<i64, PointRef>,
}

impl RefBuilder {
    /// Adds a point of footprint `id` found in chunk `chunk`.
    pub fn push(&mut self, id: i64, p: &LidarPoint, chunk: i32) {
        self.refs
            .entry(id)
            .or_insert_with(PointRef::new)
            .push(p, chunk);
    }

    /// Every footprint's reference, by ascending id.
    pub fn finish(self) -> std::collections::BTreeMap<i64, PointRef> {
        self.refs
    }
}

/// A chunk of points of one footprint, packed relative to its origin.
#[derive(Debug, Clone, PartialEq)]
pub struct PackedChunk {
    pub origin: [f64; 3],
    pub npoints: usize,
    pub data: Vec<u8>,
}

/// Why a stored chunk could not be read back.
#[derive(Debug, thiserror::Error, PartialEq)]
#[error("point chunk is {len} bytes, not {npoints} x {POINT_BYTES}")]
pub struct CorruptChunk {
    pub len: usize,
    pub npoints: usize,
}

/// Builds chunks point by point; the origin is the first point, rounded down to 1 m.
#[derive(Debug, Default)]
pub struct ChunkBuilder {
    origin: Option<[f64; 3]>,
    npoints: usize,
    data: Vec<u8>,
}

impl ChunkBuilder {
    pub fn new() -> ChunkBuilder {
        ChunkBuilder::default()
    }

    /// Appends a point.
    pub fn push(&mut self, p: &LidarPoint) {
        let o = *self
            .origin
            .get_or_insert_with(|| [p.x.floor(), p.y.floor(), p.z.floor()]);
        let mm = |v: f64, o: f64| {
            (to_millimetres(v) - to_millimetres(o)).clamp(i32::MIN as i64, i32::MAX as i64) as i32
        };
        self.data.extend_from_slice(&mm(p.x, o[0]).to_le_bytes());
        self.data.extend_from_slice(&mm(p.y, o[1]).to_le_bytes());
        self.data.extend_from_slice(&mm(p.z, o[2]).to_le_bytes());
        self.data.push(p.class);
        self.data
            .push((p.return_number.min(15) << 4) | p.number_of_returns.min(15));
        self.npoints += 1;
    }

    pub fn len(&self) -> usize {
        self.npoints
    }

    pub fn is_empty(&self) -> bool {
        self.npoints == 0
    }

    /// Takes the chunk built so far and starts a new one.
    pub fn take(&mut self) -> Option<PackedChunk> {
        let origin = self.origin.take()?;
        let chunk = PackedChunk {
            origin,
            npoints: self.npoints,
            data: std::mem::take(&mut self.data),
        };
        self.npoints = 0;
        Some(chunk)
    }
}

/// Sorts a stream of points into per-footprint chunks with bounded memory.
///
/// A footprint's chunk is emitted when it reaches `chunk_points`; when all open chunks
/// together hold more than `max_buffered` points, every open chunk is emitted. Emission
/// order is deterministic (ascending footprint id).
#[derive(Debug)]
pub struct PointBinner {
    open: std::collections::BTreeMap<i64, ChunkBuilder>,
    buffered: usize,
    chunk_points: usize,
    max_buffered: usize,
}

impl PointBinner {
    pub fn new(chunk_points: usize, max_buffered: usize) -> PointBinner {
        PointBinner {
            open: Default::default(),
            buffered: 0,
            chunk_points: chunk_points.max(1),
            max_buffered: max_buffered.max(1),
        }
    }

    /// Adds a point of footprint `id`; full chunks are appended to `out`.
    pub fn push(&mut self, id: i64, p: &LidarPoint, out: &mut Vec<(i64, PackedChunk)>) {
        let b = self.open.entry(id).or_default();
        b.push(p);
        self.buffered += 1;
        if b.len() >= self.chunk_points {
            if let Some(c) = b.take() {
                self.buffered -= c.npoints;
                out.push((id, c));
            }
        }
        if self.buffered > self.max_buffered {
            self.flush(out);
        }
    }

    /// Emits every open chunk.
    pub fn flush(&mut self, out: &mut Vec<(i64, PackedChunk)>) {
        for (id, mut b) in std::mem::take(&mut self.open) {
            if let Some(c) = b.take() {
                out.push((id, c));
            }
        }
        self.buffered = 0;
    }
}

/// Appends the points of a stored chunk to `out`.
pub fn unpack_into(
    origin: [f64; 3],
    npoints: usize,
    data: &[u8],
    out: &mut Vec<LidarPoint>,
) -> Result<(), CorruptChunk> {
    if data.len() != npoints * POINT_BYTES {
        return Err(CorruptChunk {
            len: data.len(),
            npoints,
        });
    }
    out.reserve(npoints);
    // Whole millimetres added as integers (exact in f64 below 2^53), then one division.
    let o = origin.map(|v| to_millimetres(v) as f64);
    for rec in data.chunks_exact(POINT_BYTES) {
        let i = |k: usize| {
            f64::from(i32::from_le_bytes([
                rec[k],
                rec[k + 1],
                rec[k + 2],
                rec[k + 3],
            ]))
        };
        out.push(LidarPoint {
            x: (o[0] + i(0)) / 1000.0,
            y: (o[1] + i(4)) / 1000.0,
            z: (o[2] + i(8)) / 1000.0,
            class: rec[12],
            return_number: rec[13] >> 4,
            number_of_returns: rec[13] & 0x0f,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_round_trip_to_the_millimetre() {
        let pts = [
            LidarPoint {
                x: 85012.3456,
                y: 447512.0014,
                z: 12.3456,
                class: 6,
                return_number: 1,
                number_of_returns: 1,
            },
            LidarPoint {
                x: 85000.0,
                y: 447500.999,
                z: -3.2,
                class: 2,
                return_number: 3,
                number_of_returns: 5,
            },
        ];
        let mut b = ChunkBuilder::new();
        pts.iter().for_each(|p| b.push(p));
        let chunk = b.take().unwrap();
        assert!(b.take().is_none());
        assert_eq!(chunk.data.len(), 2 * POINT_BYTES);
        let mut back = Vec::new();
        unpack_into(chunk.origin, chunk.npoints, &chunk.data, &mut back).unwrap();
        for (a, b) in pts.iter().zip(&back) {
            assert!(
                (a.x - b.x).abs() <= 0.0005
                    && (a.y - b.y).abs() <= 0.0005
                    && (a.z - b.z).abs() <= 0.0005
            );
            assert_eq!(
                (a.class, a.return_number, a.number_of_returns),
                (b.class, b.return_number, b.number_of_returns)
            );
        }
    }

    #[test]
    fn a_point_reads_back_the_same_whatever_its_chunks_origin() {
        // A first point a metre or a kilometre away changes the origin, not the value.
        let p = LidarPoint {
            x: 85012.3456,
            y: 447512.0015,
            z: 12.3445,
            class: 6,
            return_number: 2,
            number_of_returns: 3,
        };
        let want = millimetre_point(&p);
        assert_eq!((want.x, want.y, want.z), (85012.346, 447512.002, 12.345));
        for first in [(0.0, 0.0, 0.0), (-0.7, 0.4, -3.0), (-1200.25, 900.5, 41.0)] {
            let lead = LidarPoint {
                x: p.x + first.0,
                y: p.y + first.1,
                z: p.z + first.2,
                ..p
            };
            let mut b = ChunkBuilder::new();
            b.push(&lead);
            b.push(&p);
            let c = b.take().unwrap();
            let mut back = Vec::new();
            unpack_into(c.origin, c.npoints, &c.data, &mut back).unwrap();
            assert_eq!(back[1], want, "lead point offset by {first:?}");
        }
    }

    #[test]
    fn a_reference_counts_points_bounds_them_and_lists_each_chunk_once() {
        let at = |x: f64, z: f64| LidarPoint {
            x,
            y: 2.0,
            z,
            class: 6,
            return_number: 1,
            number_of_returns: 1,
        };
        let mut b = RefBuilder::default();
        b.push(7, &at(1.0, 5.0), 0);
        b.push(7, &at(3.0, 4.0), 0);
        b.push(9, &at(2.0, 1.0), 1);
        b.push(7, &at(-1.0, 6.0), 4);
        let refs = b.finish();
        assert_eq!(
            refs[&7],
            PointRef {
                npoints: 3,
                min: [-1.0, 2.0, 4.0],
                max: [3.0, 2.0, 6.0],
                chunks: vec![0, 4],
            }
        );
        assert_eq!(refs[&9].chunks, vec![1]);
    }

    #[test]
    fn the_binner_bounds_memory_and_keeps_every_point() {
        let p = LidarPoint {
            x: 1.0,
            y: 2.0,
            z: 3.0,
            class: 6,
            return_number: 1,
            number_of_returns: 1,
        };
        let mut binner = PointBinner::new(4, 10);
        let mut out = Vec::new();
        for i in 0..100 {
            binner.push(i % 7, &p, &mut out);
            let open: usize = binner.open.values().map(|b| b.len()).sum();
            assert!(open <= 10, "never more than max_buffered points held");
        }
        binner.flush(&mut out);
        assert_eq!(out.iter().map(|(_, c)| c.npoints).sum::<usize>(), 100);
        assert!(out.iter().all(|(_, c)| c.npoints <= 4));
    }

    #[test]
    fn a_truncated_chunk_is_an_error() {
        let mut out = Vec::new();
        assert_eq!(
            unpack_into([0.0; 3], 2, &[0u8; 20], &mut out),
            Err(CorruptChunk {
                len: 20,
                npoints: 2
            })
        );
    }
}
