-- building_inputs_point_counts: stored points per footprint of a claimed batch, so the
-- worker can load a batch in parts of bounded size.
--
-- $1 bigint[]  footprint ids
--
-- Returns: footprint_id bigint, npoints bigint (footprints without points are absent)
SELECT footprint_id, sum(npoints)::bigint AS npoints
FROM tetto.footprint_points
WHERE footprint_id = ANY ($1)
GROUP BY footprint_id
