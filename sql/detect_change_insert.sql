-- detect_change_insert: where the register and the points disagree.
-- $1 text[] kind, $2 bytea[] WKB geometry (database CRS), $3 bigint[] footprint ids,
-- $4 bigint[] outline ids (NULL elements for none), $5 integer[] building returns,
-- $6 float8[] outline RMSE, m (NULL elements for none).
INSERT INTO tetto.footprint_change (kind, geom, footprint_id, detected_id, building_points, outline_rmse_m)
SELECT k, st_multi(st_setsrid(st_geomfromwkb(w), (SELECT srid FROM tetto.settings))), f, d, n, e
FROM unnest($1::text[], $2::bytea[], $3::bigint[], $4::bigint[], $5::integer[], $6::float8[])
    AS t(k, w, f, d, n, e)
