-- report_buildings: the buildings a run report shows, in footprint id order. $1..$5 and
-- {where} as in building_export.sql. Returns footprint_id, ref, lod, lod_reason,
-- roof_type, rmse, elapsed_ms, point_density, valid and the footprint as 2D WKB.
SELECT b.footprint_id, b.ref, b.lod, b.lod_reason, b.roof_type, b.rmse, b.elapsed_ms,
       b.point_density, b.valid, st_asbinary(st_force2d(f.geom))
FROM tetto.building b
JOIN tetto.footprint f ON f.id = b.footprint_id
WHERE ($1::float8 IS NULL
       OR b.geom && st_transform(st_makeenvelope($1, $2, $3, $4, $5::integer), (SELECT srid FROM tetto.settings)))
  AND ({where})
ORDER BY b.footprint_id
