-- view_building: one building for the viewer's search, by ref $1: its attributes and
-- where to look from (the footprint's centroid in EPSG:4326 degrees, the solid's top as
-- the tiles have it, and the footprint's size, the square root of its area).
SELECT b.ref, b.footprint_id, b.lod, b.roof_type, b.rmse, b.h_max, b.lod_reason,
       st_x(c.p), st_y(c.p), st_zmax(b.geom), sqrt(st_area(f.geom))
FROM tetto.building b
JOIN tetto.footprint f ON f.id = b.footprint_id
CROSS JOIN LATERAL (SELECT st_transform(st_centroid(f.geom), 4326) AS p) c
WHERE b.ref = $1
ORDER BY b.footprint_id
LIMIT 1
