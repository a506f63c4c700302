-- building_tile_content: the buildings of one 3D Tiles tile. $1 their footprint ids, $2
-- the LoD (as in building_tile_places). Returns footprint_id, ref, the LoD written,
-- roof_type, lod_reason, rmse, h_max, the height above the ground (h_max - ground_height), the solid as WKB in the database CRS and in ECEF
-- (EPSG:4978), and its box in EPSG:4979 (lon, lat in degrees, ellipsoidal height in m:
-- a height in a CRS without a vertical datum is taken as ellipsoidal, as PROJ does).
SELECT b.footprint_id, b.ref, coalesce($2::text, b.lod), b.roof_type, b.lod_reason, b.rmse, b.h_max, b.h_max - b.ground_height,
       st_asbinary(s.g), st_asbinary(st_transform(s.g, 4978)),
       st_xmin(e.box), st_ymin(e.box), st_xmax(e.box), st_ymax(e.box), st_zmin(e.box), st_zmax(e.box)
FROM tetto.building b
CROSS JOIN LATERAL (SELECT CASE $2::text WHEN '1.2' THEN b.geom_lod12
                                         WHEN '1.3' THEN b.geom_lod13
                                         WHEN '2.2' THEN b.geom_lod22
                                         ELSE b.geom END AS g) s
CROSS JOIN LATERAL (SELECT box3d(st_transform(s.g, 4979)) AS box) e
WHERE b.footprint_id = ANY($1) AND s.g IS NOT NULL
ORDER BY b.footprint_id
