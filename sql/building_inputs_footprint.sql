-- building_inputs_footprint: the footprints of a claimed batch.
--
-- $1 bigint[]  footprint ids
--
-- Returns: id bigint, ref text, geom bytea (WKB, 2D MultiPolygon), attrs jsonb
SELECT id, ref, ST_AsBinary(geom) AS geom, attrs
FROM tetto.footprint
WHERE id = ANY ($1)
