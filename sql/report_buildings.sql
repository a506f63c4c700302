-- report_buildings: the buildings a run report shows, in footprint id order.
-- {filter} is building_export_filter.sql ($1..$5). Returns footprint_id, ref, lod, lod_reason,
-- roof_type, rmse, elapsed_ms, point_density, valid and the footprint as 2D WKB.
SELECT b.footprint_id, b.ref, b.lod, b.lod_reason, b.roof_type, b.rmse, b.elapsed_ms,
       b.point_density, b.valid, st_asbinary(st_force2d(f.geom))
FROM tetto.building b
JOIN tetto.footprint f ON f.id = b.footprint_id
WHERE {filter}
ORDER BY b.footprint_id
