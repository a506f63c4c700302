-- building_inputs_point_counts: points per footprint of a claimed batch, stored or
-- referenced in their files, so the worker can load a batch in parts of bounded size.
--
-- $1 bigint[]  footprint ids
--
-- Returns: footprint_id bigint, npoints bigint (footprints without points are absent)
SELECT footprint_id, sum(npoints)::bigint AS npoints
FROM (
    SELECT footprint_id, npoints FROM tetto.footprint_points WHERE footprint_id = ANY ($1)
    UNION ALL
    SELECT footprint_id, npoints FROM tetto.footprint_point_ref WHERE footprint_id = ANY ($1)
) AS p
GROUP BY footprint_id
