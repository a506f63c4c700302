-- building_inputs_points: the packed point chunks of a claimed batch (see migration V1).
--
-- $1 bigint[]  footprint ids
--
-- Returns: footprint_id bigint, ox float8, oy float8, oz float8, npoints integer,
--          data bytea; ordered by footprint, file and chunk so loading is deterministic
SELECT footprint_id, ox, oy, oz, npoints, data
FROM tetto.footprint_points
WHERE footprint_id = ANY ($1)
ORDER BY footprint_id, file_id, chunk
