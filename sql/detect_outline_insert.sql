-- detect_outline_insert: every outline a detection traced.
-- $1 bigint[] ids (detect_outline_ids), $2 bytea[] WKB polygons (database CRS),
-- $3 float8[] confidence, $4 integer[] building returns, $5 float8[] highest return,
-- $6 boolean[] regularised, $7 float8[] share under imported footprints,
-- $8 bigint[] the footprint each became or lies under (NULL elements for none).
INSERT INTO tetto.footprint_detected
    (id, geom, area, confidence, points, top_z, regularized, covered, footprint_id)
SELECT id, g, st_area(g), c, n, z, r, v, f
FROM (SELECT id, st_multi(st_setsrid(st_geomfromwkb(w), (SELECT srid FROM tetto.settings))) AS g,
             c, n, z, r, v, f
      FROM unnest($1::bigint[], $2::bytea[], $3::float8[], $4::integer[], $5::float8[],
                  $6::boolean[], $7::float8[], $8::bigint[]) AS t(id, w, c, n, z, r, v, f)) d
