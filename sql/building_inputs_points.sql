-- building_inputs_points: the packed point chunks of a claimed batch (see migration V1).
--
-- $1 bigint[]  footprint ids
--
-- Returns: footprint_id bigint, ox float8, oy float8, oz float8, npoints integer,
--          data bytea; ordered by footprint, file path and chunk so loading is
--          deterministic (by path, not file id: two files imported at once get their ids
--          in whichever order their transactions run)
SELECT p.footprint_id, p.ox, p.oy, p.oz, p.npoints, p.data
FROM tetto.footprint_points p
JOIN tetto.point_file f ON f.id = p.file_id
WHERE p.footprint_id = ANY ($1)
ORDER BY p.footprint_id, f.path, p.chunk
