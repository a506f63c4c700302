-- building_inputs_dtm: the DTM tiles under the footprints of a batch, each tile once.
--
-- Uses dtm_rast_gist (st_convexhull(rast)).
--
-- $1 bigint[]  footprint ids
-- $2 float8    margin around each footprint in CRS units
--
-- Returns: rid integer, rast bytea (PostGIS raster WKB), footprint_ids bigint[]
--          (the footprints of the batch the tile lies under), ordered by rid
SELECT d.rid, d.rast::bytea AS rast, array_agg(f.id ORDER BY f.id) AS footprint_ids
FROM tetto.footprint f
JOIN tetto.dtm d ON st_convexhull(d.rast) && ST_Expand(f.geom, $2)
WHERE f.id = ANY ($1)
GROUP BY d.rid
ORDER BY d.rid
