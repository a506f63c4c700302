//! The packed point format of `tetto.footprint_points` (see migration V1).
//!
//! 14 bytes a point, little endian: x, y, z as `i32` millimetres relative to the chunk's
//! origin `(ox, oy, oz)`, the ASPRS class, then return number (high nibble) and number of
//! returns (low nibble). Millimetres keep LiDAR's own precision (AHN, IGN: 1 mm scale)
//! and an i32 spans +-2,147 km around the origin, far beyond any footprint.

use crate::geom::LidarPoint;

/// Bytes per packed point.
pub const POINT_BYTES: usize = 14;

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
            ((v - o) * 1000.0)
                .round()
                .clamp(i32::MIN as f64, i32::MAX as f64) as i32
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
    for rec in data.chunks_exact(POINT_BYTES) {
        let i = |k: usize| {
            i32::from_le_bytes([rec[k], rec[k + 1], rec[k + 2], rec[k + 3]]) as f64 / 1000.0
        };
        out.push(LidarPoint {
            x: origin[0] + i(0),
            y: origin[1] + i(4),
            z: origin[2] + i(8),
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
