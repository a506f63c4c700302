-- building_export: buildings for export, in footprint id order. {filter} is
-- building_export_filter.sql ($1..$5 and the user's --where).
-- Returns footprint_id, ref, footprint WKB, ground_height, LoD 1.2 / 1.3 / 2.2 WKB and
-- the other columns as a JSON object.
SELECT b.footprint_id, b.ref, st_asbinary(f.geom), b.ground_height,
       st_asbinary(b.geom_lod12), st_asbinary(b.geom_lod13), st_asbinary(b.geom_lod22),
       to_jsonb(b) - ARRAY['footprint_id', 'ref', 'geom', 'geom_lod12', 'geom_lod13', 'geom_lod22', 'lease_token']
FROM tetto.building b
JOIN tetto.footprint f ON f.id = b.footprint_id
WHERE {filter}
ORDER BY b.footprint_id
