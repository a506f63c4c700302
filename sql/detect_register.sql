-- detect_register: the footprints meeting the area a detection scanned, to judge the
-- detection against. $1 bytea: the area as WKB (database CRS).
-- Returns id, ref, WKB geometry, source, and whether the footprint lies wholly inside.
WITH area AS (SELECT st_setsrid(st_geomfromwkb($1), (SELECT srid FROM tetto.settings)) AS g)
SELECT f.id, f.ref, st_asbinary(f.geom) AS wkb, f.source, st_coveredby(f.geom, area.g) AS inside
FROM tetto.footprint f, area
WHERE st_intersects(f.geom, area.g)
ORDER BY f.id
