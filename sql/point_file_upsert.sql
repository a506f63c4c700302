-- point_file_upsert: register (or re-register) a point file by its path.
-- $1 path, $2 size in bytes, $3 points in the file. Returns id.
INSERT INTO tetto.point_file AS p (path, size_bytes, point_count, points_kept)
VALUES ($1, $2, $3, 0)
ON CONFLICT (path) DO UPDATE
    SET size_bytes = EXCLUDED.size_bytes, point_count = EXCLUDED.point_count, imported_at = now()
RETURNING id
