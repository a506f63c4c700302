//! Points that stayed in their files (`import points --points-mode reference`): read
//! from the files, for a loaded batch, into the inputs that need them.
//!
//! The import recorded, per footprint and file, which of the file's chunks hold the
//! footprint's points (within its buffer). Here each file the batch needs is opened
//! once, checked against what was imported (size and modification time), and only
//! those chunks are decoded, one at a time and in file order. A chunk's points are
//! given to the footprints that listed it and whose footprint (+ the file's buffer)
//! they lie in, by the same test the import used ([`FootprintIndex`]), rounded to the
//! millimetre as stored points are ([`millimetre_point`]). So an unchanged footprint
//! gets the points, in the order and to the bit, that a stored import would have
//! given it, and memory holds one decoded chunk besides the batch's own points.
//!
//! Which chunks a footprint reads comes from the import alone, never from the batch it
//! is claimed in, so a model does not depend on its neighbours in the queue.
//!
//! Neighbouring footprints share chunks (a LAZ chunk holds 50,000 points, a flight
//! strip's worth of a block), and the batches of one worker follow each other along
//! the footprint ids. Decoded chunks are kept in a [`ChunkCache`] of bounded size, so
//! that a chunk is mostly decoded once per worker, not once per batch.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};

use lru::LruCache;

use crate::db::inputs::{BuildingInputs, FilePoints, InputError};
use crate::db::points::millimetre_point;
use crate::geom::footprint_index::FootprintIndex;
use crate::geom::LidarPoint;
use crate::io::las;

/// Where this worker finds files imported by reference when it does not see them at
/// their import paths (`tetto work --points-root FROM=TO`): a path under `from` is read
/// under `to`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PointsRoot {
    pub from: std::path::PathBuf,
    pub to: std::path::PathBuf,
}

impl PointsRoot {
    /// The path to read a file imported at `path` from.
    pub fn resolve(&self, path: &str) -> std::path::PathBuf {
        match std::path::Path::new(path).strip_prefix(&self.from) {
            Ok(rest) => self.to.join(rest),
            Err(_) => path.into(),
        }
    }
}

/// Points a worker's [`ChunkCache`] holds at most (32 bytes each: about 64 MB).
pub const CHUNK_CACHE_POINTS: usize = 2_000_000;

/// A decoded chunk as the file had it, known by the file's path, size and
/// modification time at import (a file imported again after a change is another key).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
struct ChunkKey {
    path: String,
    size_bytes: i64,
    mtime_us: Option<i64>,
    chunk: i32,
}

/// The most recently used decoded chunks, at most a given number of points in all.
pub struct ChunkCache {
    max_points: usize,
    inner: Mutex<CacheInner>,
}

struct CacheInner {
    chunks: LruCache<ChunkKey, Arc<Vec<LidarPoint>>>,
    points: usize,
}

impl ChunkCache {
    /// A cache of at most `max_points` points (0: keeps nothing).
    pub fn new(max_points: usize) -> ChunkCache {
        ChunkCache {
            max_points,
            inner: Mutex::new(CacheInner {
                chunks: LruCache::unbounded(),
                points: 0,
            }),
        }
    }

    fn get(&self, key: &ChunkKey) -> Option<Arc<Vec<LidarPoint>>> {
        let mut inner = self.inner.lock().ok()?;
        inner.chunks.get(key).cloned()
    }

    fn put(&self, key: ChunkKey, points: Arc<Vec<LidarPoint>>) {
        if points.len() > self.max_points {
            return;
        }
        let Ok(mut inner) = self.inner.lock() else {
            return;
        };
        inner.points += points.len();
        if let Some(old) = inner.chunks.put(key, points) {
            inner.points -= old.len();
        }
        while inner.points > self.max_points {
            match inner.chunks.pop_lru() {
                Some((_, old)) => inner.points -= old.len(),
                None => break,
            }
        }
    }

    /// Points held now.
    pub fn points(&self) -> usize {
        self.inner.lock().map_or(0, |i| i.points)
    }
}

/// One footprint's part of a file: where it is in the batch and its chunks.
struct Reader {
    slot: usize,
    footprint_id: i64,
    chunks: Vec<i32>,
}

/// Reads every referenced point of `batch` (as [`crate::db::inputs::load`] returns it)
/// into its inputs, files in path order. A footprint whose file cannot be read
/// becomes an `Err` naming the file; the others go on.
pub fn read_referenced(
    batch: &mut [(i64, Result<BuildingInputs, InputError>)],
    cache: &ChunkCache,
    root: Option<&PointsRoot>,
) {
    // Files by id, with what the first footprint's row says of the file and every
    // footprint's chunks of it.
    // By path, the order the rows come in (file ids depend on which import committed first).
    let mut files: BTreeMap<String, (FilePoints, Vec<Reader>)> = BTreeMap::new();
    for (slot, (_, input)) in batch.iter_mut().enumerate() {
        let Ok(input) = input else { continue };
        for mut r in std::mem::take(&mut input.point_refs) {
            let reader = Reader {
                slot,
                footprint_id: input.footprint_id,
                chunks: std::mem::take(&mut r.chunks),
            };
            files
                .entry(r.path.clone())
                .or_insert_with(|| (r, Vec::new()))
                .1
                .push(reader);
        }
    }
    for (file, readers) in files.into_values() {
        // Known to the index by their slot in the batch.
        let footprints: Vec<_> = readers
            .iter()
            .filter_map(|r| match &batch[r.slot].1 {
                Ok(input) => Some((r.slot as i64, input.footprint.clone())),
                Err(_) => None,
            })
            .collect();
        let path = match root {
            Some(root) => root.resolve(&file.path),
            None => file.path.clone().into(),
        };
        match read_file(&file, &path, &readers, footprints, cache) {
            Ok(mut points) => {
                for r in &readers {
                    if let (Ok(input), Some(p)) = (&mut batch[r.slot].1, points.remove(&r.slot)) {
                        input.points.extend(p);
                    }
                }
            }
            Err(e) => {
                for r in &readers {
                    let id = r.footprint_id;
                    if batch[r.slot].1.is_ok() {
                        batch[r.slot].1 = Err(e.for_footprint(id, &path.display().to_string()));
                    }
                }
            }
        }
    }
}

/// Why a file could not be read, before it is said of which footprint.
enum FileError {
    Unavailable(String),
    Unusable(String),
}

impl FileError {
    fn for_footprint(&self, id: i64, path: &str) -> InputError {
        let path = path.to_string();
        match self {
            FileError::Unavailable(reason) => InputError::PointFileUnavailable {
                id,
                path,
                reason: reason.clone(),
            },
            FileError::Unusable(reason) => InputError::PointFileUnusable {
                id,
                path,
                reason: reason.clone(),
            },
        }
    }
}

/// The points of `file`, read at `path`, for each reader, by slot, in file order.
fn read_file(
    file: &FilePoints,
    path: &std::path::Path,
    readers: &[Reader],
    footprints: Vec<(i64, geo::MultiPolygon<f64>)>,
    cache: &ChunkCache,
) -> Result<BTreeMap<usize, Vec<LidarPoint>>, FileError> {
    let meta = std::fs::metadata(path).map_err(|e| {
        FileError::Unavailable(format!(
            "{e} (imported by reference: every worker must see the file at this path, or be told where with --points-root)"
        ))
    })?;
    let size = meta.len() as i64;
    let mtime = crate::io::mtime_us(&meta);
    let mtime_changed = matches!((file.mtime_us, mtime), (Some(a), Some(b)) if a != b);
    if size != file.size_bytes || mtime_changed {
        return Err(FileError::Unusable(format!(
            "changed since it was imported ({} bytes then, {size} now{}); import it again",
            file.size_bytes,
            if mtime_changed {
                ", and a new modification time"
            } else {
                ""
            }
        )));
    }
    // Opened only when a chunk is not in the cache.
    let mut opened: Option<(las::LasSource, las::ChunkLayout)> = None;
    let unusable = |e: las::LasError| FileError::Unusable(crate::error::chain(&e));
    let mut decode = |chunk: usize| -> Result<Vec<LidarPoint>, FileError> {
        let (src, layout) = match &mut opened {
            Some(o) => o,
            none @ None => {
                let src = las::open(path).map_err(unusable)?;
                let chunk_points = file.chunk_points.map_or(1, |n| n.max(1) as u64);
                let layout = src.chunk_layout(chunk_points).ok_or_else(|| {
                    FileError::Unusable("the LAZ file can no longer be read chunk by chunk".into())
                })?;
                none.insert((src, layout))
            }
        };
        Ok(src.read_chunk(layout, chunk).map_err(unusable)?.to_vec())
    };

    // The slots reading each chunk; a footprint takes points only from its own.
    let mut by_chunk: BTreeMap<i32, Vec<i64>> = BTreeMap::new();
    for r in readers {
        for &c in &r.chunks {
            by_chunk.entry(c).or_default().push(r.slot as i64);
        }
    }
    let index = FootprintIndex::new(footprints, file.buffer_m);
    // Most of a chunk (a strip across the tile) lies away from a batch's footprints:
    // the index's box turns those points away before the index is asked.
    let Some([x0, y0, x1, y1]) = index.envelope() else {
        return Ok(BTreeMap::new());
    };
    let mut out: BTreeMap<usize, Vec<LidarPoint>> = BTreeMap::new();
    let (chunks, mut hits) = (by_chunk.len(), 0usize);
    for (chunk, slots) in by_chunk {
        let key = ChunkKey {
            path: file.path.clone(),
            size_bytes: file.size_bytes,
            mtime_us: file.mtime_us,
            chunk,
        };
        let points = match cache.get(&key) {
            Some(p) => {
                hits += 1;
                p
            }
            None => {
                let index = usize::try_from(chunk)
                    .map_err(|_| FileError::Unusable(format!("chunk {chunk} does not exist")))?;
                let p = Arc::new(decode(index)?);
                cache.put(key, p.clone());
                p
            }
        };
        for p in points.iter() {
            if p.x < x0 || p.x > x1 || p.y < y0 || p.y > y1 {
                continue;
            }
            index.for_each_owner(p.x, p.y, |id| {
                if slots.contains(&id) {
                    out.entry(id as usize)
                        .or_default()
                        .push(millimetre_point(p));
                }
            });
        }
    }
    tracing::debug!(
        file = %path.display(),
        footprints = readers.len(),
        chunks,
        cached = hits,
        cache_points = cache.points(),
        "referenced points read"
    );
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_points_root_moves_the_paths_under_it_and_no_other() {
        let root = PointsRoot {
            from: "/data/ahn".into(),
            to: "/mnt/share/ahn".into(),
        };
        assert_eq!(
            root.resolve("/data/ahn/37/C1.laz"),
            std::path::PathBuf::from("/mnt/share/ahn/37/C1.laz")
        );
        assert_eq!(
            root.resolve("/data/ahn4/C1.laz"),
            std::path::PathBuf::from("/data/ahn4/C1.laz"),
            "a prefix of a directory name is not the directory"
        );
    }
}
