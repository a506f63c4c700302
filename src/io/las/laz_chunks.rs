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
use std::panic::{catch_unwind, AssertUnwindSafe};

use laz::laszip::{ChunkTable, ChunkTableEntry};
use laz::{LasZipDecompressor, LazVlr};
use rayon::prelude::*;

use super::{panic_message, stack_address, StackGuard, DECODE_BASE};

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
    next: usize,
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
        }))
    }

    /// Bytes of one decoded point record.
    pub(super) fn record_len(&self) -> usize {
        self.vlr.items_size() as usize
    }

    /// Decodes the next whole chunks, as many as fit in `max_points` but at least one,
    /// into `out` (replacing its contents) and returns the points decoded: 0 when the
    /// chunk table has no chunks left. `first_point` is the index of the first point
    /// of this batch, for the error.
    pub(super) fn decode_next(
        &mut self,
        max_points: u64,
        first_point: u64,
        out: &mut Vec<u8>,
    ) -> Result<u64, ChunkError> {
        let mut batch = Vec::new();
        let mut points = 0u64;
        while let Some(c) = self.chunks.get(self.next) {
            if !batch.is_empty() && points + c.points > max_points {
                break;
            }
            batch.push(*c);
            points += c.points;
            self.next += 1;
        }
        let record_len = self.record_len();
        out.clear();
        out.resize(points as usize * record_len, 0);
        // Read sequentially (one file position), decode in parallel.
        let mut inputs = Vec::with_capacity(batch.len());
        let mut at = first_point;
        for c in &batch {
            let data = read_chunk(&mut self.file, c, &self.vlr).map_err(|e| ChunkError {
                first_point: at,
                reason: e.to_string(),
            })?;
            inputs.push((at, data));
            at += c.points;
        }
        let mut outputs = Vec::with_capacity(batch.len());
        let mut rest = out.as_mut_slice();
        for c in &batch {
            let (head, tail) = rest.split_at_mut(c.points as usize * record_len);
            outputs.push(head);
            rest = tail;
        }
        let vlr = &self.vlr;
        inputs
            .into_par_iter()
            .zip(outputs)
            .try_for_each(|((first_point, data), out)| {
                decode_chunk(vlr, data, out).map_err(|reason| ChunkError {
                    first_point,
                    reason,
                })
            })?;
        Ok(points)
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

/// Decodes one chunk on the calling thread, with the stack guard's base set here.
fn decode_chunk(vlr: &LazVlr, data: Vec<u8>, out: &mut [u8]) -> Result<(), String> {
    DECODE_BASE.with(|b| b.set(stack_address()));
    let decoded = catch_unwind(AssertUnwindSafe(|| {
        let mut d = LasZipDecompressor::new(StackGuard(Cursor::new(data)), vlr.clone())
            .map_err(|e| e.to_string())?;
        d.decompress_many(out).map_err(|e| e.to_string())
    }));
    DECODE_BASE.with(|b| b.set(0));
    decoded.map_err(|panic| panic_message(&*panic))?
}
