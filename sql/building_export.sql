-- building_export: buildings for export, in footprint id order.
-- $1..$4 xmin, ymin, xmax, ymax of a box (all NULL: no box), $5 the box's SRID.
-- {where} is replaced by the user's --where expression (default: true); the statement
-- runs in a READ ONLY transaction.
-- Returns footprint_id, ref, footprint WKB, ground_height, LoD 1.2 / 1.3 / 2.2 WKB and
-- the other columns as a JSON object.
SELECT b.footprint_id, b.ref, st_asbinary(f.geom), b.ground_height,
       st_asbinary(b.geom_lod12), st_asbinary(b.geom_lod13), st_asbinary(b.geom_lod22),
       to_jsonb(b) - ARRAY['footprint_id', 'ref', 'geom', 'geom_lod12', 'geom_lod13', 'geom_lod22', 'lease_token']
FROM tetto.building b
JOIN tetto.footprint f ON f.id = b.footprint_id
WHERE ($1::float8 IS NULL
       OR b.geom && st_transform(st_makeenvelope($1, $2, $3, $4, $5::integer), (SELECT srid FROM tetto.settings)))
  AND ({where})
ORDER BY b.footprint_id
