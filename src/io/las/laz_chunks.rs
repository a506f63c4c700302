//! Parallel LAZ decoding with the stack guard on every decoding thread.
//!
//! `las`'s parallel reader gives each chunk to a rayon thread behind an in-memory
//! reader of its own, where [`StackGuard`] cannot see the reads. This decoder reads
//! the chunk table once, then, batch by batch, reads the chunks' bytes from the file
//! and decodes each chunk on a rayon thread through a [`StackGuard`] over those bytes,
//! with the guard's base set on that thread. The point-wise decoders (formats 0-5)
//! read their input byte by byte as they decode, so the guard bounds the GPS-time
//! recursion there whatever the thread. The layered decoder (formats 6-10) reads each
//! layer into its own buffer first; for it the guard still has nothing to check (see
//! the parent module's doc).

use std::fs::File;
use std::io::{BufReader, Cursor, Read, Seek, SeekFrom};

use laz::laszip::{ChunkTable, ChunkTableEntry};
use laz::{LasZipDecompressor, LazVlr};
use rayon::prelude::*;

use super::{guarded, StackGuard};

/// One LAZ chunk: where its bytes are in the file and how many points it holds.
#[derive(Debug, Clone, Copy)]
struct Chunk {
    start: u64,
    bytes: u64,
    points: u64,
}

/// The chunks of one LAZ file, decoded in batches in parallel.
pub(super) struct LazChunks {
    file: File,
    vlr: LazVlr,
    chunks: Vec<Chunk>,
    /// The first chunk not decoded yet.
    next: usize,
    /// The records of the last batch, and how many bytes of them were handed out.
    batch: Vec<u8>,
    handed_out: usize,
}

/// Why a batch could not be decoded: the first point of the chunk that failed, and
/// the decoder's message.
pub(super) struct ChunkError {
    pub(super) first_point: u64,
    pub(super) reason: String,
}

/// The most points one chunk may hold for parallel decoding, which decodes whole
/// chunks (LASzip writes 50,000; COPC chunks hold up to some hundred thousand). A file
/// whose table lists a larger chunk is decoded sequentially, request by request, so
/// that a corrupt count cannot make one batch allocate without bound.
const MAX_PARALLEL_CHUNK_POINTS: u64 = 1 << 22;

impl LazChunks {
    /// Reads the chunk table of the LAZ data that starts at `data_start` and keeps the
    /// chunks that hold the header's `point_count` points (a fixed-size table counts a
    /// full chunk for the last one too). A chunk that would end past the file's end is
    /// an error here, before anything is decoded. `Ok(None)`: a chunk holds more than
    /// [`MAX_PARALLEL_CHUNK_POINTS`]; decode the file sequentially.
    pub(super) fn open(
        mut file: File,
        vlr: LazVlr,
        data_start: u64,
        point_count: u64,
        file_len: u64,
    ) -> Result<Option<LazChunks>, String> {
        file.seek(SeekFrom::Start(data_start))
            .map_err(|e| e.to_string())?;
        let table = ChunkTable::read_from(BufReader::new(&mut file), &vlr)
            .map_err(|e| format!("the LAZ chunk table cannot be read: {e}"))?;
        let mut chunks = Vec::with_capacity(table.len());
        let (mut start, mut left) = (data_start + ChunkTable::OFFSET_SIZE as u64, point_count);
        for entry in table.as_ref() {
            if left == 0 {
                break;
            }
            let end = start.saturating_add(entry.byte_count);
            if end > file_len {
                return Err(format!(
                    "the LAZ chunk table puts a chunk at bytes {start}..{end}, past the file's end ({file_len})"
                ));
            }
            let points = entry.point_count.min(left);
            if points > MAX_PARALLEL_CHUNK_POINTS {
                return Ok(None);
            }
            chunks.push(Chunk {
                start,
                bytes: entry.byte_count,
                points,
            });
            left -= points;
            start = end;
        }
        Ok(Some(LazChunks {
            file,
            vlr,
            chunks,
            next: 0,
            batch: Vec::new(),
            handed_out: 0,
        }))
    }

    /// Points in each chunk, in file order.
    pub(super) fn chunk_points(&self) -> impl Iterator<Item = u64> + '_ {
        self.chunks.iter().map(|c| c.points)
    }

    /// Decodes chunk `index` alone, whatever has been streamed: its records. Used for
    /// reading a few chunks of a file ([`super::LasSource::read_chunk`]), never mixed
    /// with [`LazChunks::next`] on one decoder. `first_point` is the chunk's first
    /// point, for the error.
    pub(super) fn decode_one(
        &mut self,
        index: usize,
        first_point: u64,
    ) -> Result<&[u8], ChunkError> {
        let error = |reason: String| ChunkError {
            first_point,
            reason,
        };
        let c = *self
            .chunks
            .get(index)
            .ok_or_else(|| error(format!("there is no chunk {index}")))?;
        let data = read_chunk(&mut self.file, &c, &self.vlr).map_err(|e| error(e.to_string()))?;
        let record_len = self.record_len();
        self.batch.clear();
        self.batch.resize(c.points as usize * record_len, 0);
        self.handed_out = self.batch.len();
        decode_chunk(&self.vlr, data, &mut self.batch).map_err(error)?;
        Ok(&self.batch)
    }

    /// Bytes of one decoded point record.
    pub(super) fn record_len(&self) -> usize {
        self.vlr.items_size() as usize
    }

    /// The records of the next at most `want` points, from the decoded batch; when it
    /// is used up, the next batch is decoded first. Empty when no chunk is left.
    /// `first_point` is the index of the first point asked for, for the error.
    pub(super) fn next(&mut self, want: u64, first_point: u64) -> Result<&[u8], ChunkError> {
        if self.handed_out == self.batch.len() {
            if let Err(e) = self.decode_batch(want, first_point) {
                // Nothing of a failed batch is handed out.
                self.batch.clear();
                self.handed_out = 0;
                return Err(e);
            }
        }
        let len = self.record_len();
        let left = (self.batch.len() - self.handed_out) / len;
        let bytes = left.min(want as usize) * len;
        let from = self.handed_out;
        self.handed_out += bytes;
        Ok(&self.batch[from..from + bytes])
    }

    /// Decodes the next whole chunks, as many as fit in `max_points` but at least one,
    /// into `batch`: read one after the other (one file position), decoded in parallel.
    fn decode_batch(&mut self, max_points: u64, first_point: u64) -> Result<(), ChunkError> {
        let begin = self.next;
        let mut points = 0u64;
        while let Some(c) = self.chunks.get(self.next) {
            if self.next > begin && points + c.points > max_points {
                break;
            }
            points += c.points;
            self.next += 1;
        }
        let record_len = self.record_len();
        self.batch.clear();
        self.batch.resize(points as usize * record_len, 0);
        self.handed_out = 0;
        let mut jobs = Vec::with_capacity(self.next - begin);
        let (mut at, mut rest) = (first_point, self.batch.as_mut_slice());
        for c in &self.chunks[begin..self.next] {
            let data = read_chunk(&mut self.file, c, &self.vlr).map_err(|e| ChunkError {
                first_point: at,
                reason: e.to_string(),
            })?;
            let (out, tail) = rest.split_at_mut(c.points as usize * record_len);
            jobs.push((at, data, out));
            (at, rest) = (at + c.points, tail);
        }
        let vlr = &self.vlr;
        jobs.into_par_iter()
            .try_for_each(|(first_point, data, out)| {
                decode_chunk(vlr, data, out).map_err(|reason| ChunkError {
                    first_point,
                    reason,
                })
            })
    }
}

/// The chunk's bytes laid out as the whole LAZ data of a file with this one chunk:
/// the offset to the chunk table, the chunk, and a table with its one entry. That is
/// the input `LasZipDecompressor` reads.
fn read_chunk(file: &mut File, c: &Chunk, vlr: &LazVlr) -> std::io::Result<Vec<u8>> {
    let offset = ChunkTable::OFFSET_SIZE;
    let mut data = vec![0u8; offset + c.bytes as usize];
    data[..offset].copy_from_slice(&(offset as u64 + c.bytes).to_le_bytes());
    file.seek(SeekFrom::Start(c.start))?;
    file.read_exact(&mut data[offset..])?;
    let mut table = ChunkTable::with_capacity(1);
    table.push(ChunkTableEntry {
        point_count: c.points,
        byte_count: c.bytes,
    });
    table.write_to(&mut data, vlr)?;
    Ok(data)
}

/// Decodes one chunk on the calling thread, under the stack guard.
fn decode_chunk(vlr: &LazVlr, data: Vec<u8>, out: &mut [u8]) -> Result<(), String> {
    guarded(|| {
        let mut d = LasZipDecompressor::new(StackGuard(Cursor::new(data)), vlr.clone())
            .map_err(|e| e.to_string())?;
        d.decompress_many(out).map_err(|e| e.to_string())
    })
}
