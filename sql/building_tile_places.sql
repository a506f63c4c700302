-- building_tile_places: where each building to export as 3D Tiles goes, its footprint's
-- centroid, in footprint id order. {filter} is building_export_filter.sql ($1..$5); $6 the
-- LoD to write ('1.2', '1.3', '2.2'; NULL: each building's best). Returns footprint_id,
-- x, y, and whether the building has that LoD.
SELECT b.footprint_id, st_x(c.p), st_y(c.p),
       CASE $6::text WHEN '1.2' THEN b.geom_lod12 IS NOT NULL
                     WHEN '1.3' THEN b.geom_lod13 IS NOT NULL
                     WHEN '2.2' THEN b.geom_lod22 IS NOT NULL
                     ELSE true END
FROM tetto.building b
JOIN tetto.footprint f ON f.id = b.footprint_id
CROSS JOIN LATERAL (SELECT st_centroid(f.geom) AS p) c
WHERE {filter}
ORDER BY b.footprint_id
