-- footprint_in_box: footprints whose bounding box meets a box, for assigning points.
-- $1 xmin, $2 ymin, $3 xmax, $4 ymax (database CRS). Returns id, WKB geometry.
SELECT id, st_asbinary(geom) AS wkb
FROM tetto.footprint
WHERE geom && st_makeenvelope($1, $2, $3, $4, (SELECT srid FROM tetto.settings))
ORDER BY id
