-- detect_clear: forget what an earlier detection saw over an area about to be scanned
-- again: its outlines and changes (by their point on surface) and the extents it
-- covers. $1 bytea: the area as WKB (database CRS).
-- Returns the number of outlines forgotten (PostgreSQL runs every DELETE of the WITH,
-- read or not).
WITH area AS (SELECT st_setsrid(st_geomfromwkb($1), (SELECT srid FROM tetto.settings)) AS g),
changes AS (
    DELETE FROM tetto.footprint_change c USING area
    WHERE st_intersects(st_pointonsurface(c.geom), area.g)
    RETURNING 1),
outlines AS (
    DELETE FROM tetto.footprint_detected d USING area
    WHERE st_intersects(st_pointonsurface(d.geom), area.g)
    RETURNING 1),
extents AS (
    DELETE FROM tetto.detect_extent e USING area
    WHERE st_coveredby(e.geom, area.g)
    RETURNING 1)
SELECT count(*) AS forgotten FROM outlines
