-- detect_extent_insert: the areas a detection scanned, one per cloud.
-- $1 bytea[]: polygons as WKB (database CRS), $2 text[]: the cloud files.
INSERT INTO tetto.detect_extent (geom, file)
SELECT st_setsrid(st_geomfromwkb(w), (SELECT srid FROM tetto.settings)), f
FROM unnest($1::bytea[], $2::text[]) AS t(w, f)
