-- detect_extents: the areas detection scanned, as WKB (database CRS). No parameters.
SELECT st_asbinary(geom) AS wkb FROM tetto.detect_extent ORDER BY id
