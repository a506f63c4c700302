-- point_file_upsert: register (or re-register) a point file by its path.
-- $1 path, $2 size in bytes, $3 points in the file, $4 modification time in
-- microseconds since 1970 (NULL: unknown), $5 footprint buffer in m, $6 points mode
-- ('stored' | 'reference'), $7 points per chunk of an uncompressed file imported by
-- reference (NULL otherwise). Returns id.
INSERT INTO tetto.point_file AS p (path, size_bytes, point_count, points_kept, mtime, buffer_m, points_mode, chunk_points)
VALUES ($1, $2, $3, 0, timestamptz 'epoch' + $4::bigint * interval '1 microsecond', $5, $6, $7)
ON CONFLICT (path) DO UPDATE
    SET size_bytes = EXCLUDED.size_bytes, point_count = EXCLUDED.point_count,
        mtime = EXCLUDED.mtime, buffer_m = EXCLUDED.buffer_m,
        points_mode = EXCLUDED.points_mode, chunk_points = EXCLUDED.chunk_points,
        imported_at = now()
RETURNING id
