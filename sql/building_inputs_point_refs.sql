-- building_inputs_point_refs: where the points of a claimed batch are in files imported
-- by reference (see migration V12), with what a worker checks of each file before it
-- reads it.
--
-- $1 bigint[]  footprint ids
--
-- Returns: footprint_id bigint, file_id integer, path text, size_bytes bigint,
--          mtime_us bigint (NULL: unknown), buffer_m float8, chunk_points integer
--          (NULL: the LAZ chunk table), npoints integer, chunks integer[]; ordered by
--          footprint and file path so loading is deterministic
SELECT r.footprint_id, r.file_id, f.path, f.size_bytes,
       (extract(epoch FROM f.mtime) * 1000000)::bigint AS mtime_us,
       f.buffer_m, f.chunk_points, r.npoints, r.chunks
FROM tetto.footprint_point_ref r
JOIN tetto.point_file f ON f.id = r.file_id
WHERE r.footprint_id = ANY ($1)
ORDER BY r.footprint_id, f.path
