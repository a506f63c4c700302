-- detect_outlines: the outlines detection traced, for scoring; with a box, those
-- meeting it. $1..$4 float8 min x, min y, max x, max y (database CRS), or all NULL.
-- Returns id, WKB geometry, confidence.
SELECT id, st_asbinary(geom) AS wkb, confidence
FROM tetto.footprint_detected
WHERE $1::float8 IS NULL
   OR geom && st_makeenvelope($1, $2, $3, $4, (SELECT srid FROM tetto.settings))
ORDER BY id
