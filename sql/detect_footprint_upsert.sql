-- detect_footprint_upsert: detected footprints into tetto.footprint by ref (source
-- 'lidar'): new refs inserted and queued, changed outlines updated and queued again,
-- the same outline left alone. An imported footprint is never overwritten, whatever
-- its ref.
-- $1 text[] refs, $2 bytea[] WKB polygons (database CRS), $3 float8[] confidence,
-- $4 jsonb[] attrs.
-- Returns id, ref, inserted (false = updated) per footprint written.
INSERT INTO tetto.footprint AS f (ref, geom, attrs, source, confidence)
SELECT r, st_multi(st_setsrid(st_geomfromwkb(w), (SELECT srid FROM tetto.settings))), a, 'lidar', c
FROM unnest($1::text[], $2::bytea[], $3::float8[], $4::jsonb[]) WITH ORDINALITY AS t(r, w, c, a, i)
ORDER BY i
ON CONFLICT (ref) DO UPDATE
    SET geom = EXCLUDED.geom, attrs = EXCLUDED.attrs, confidence = EXCLUDED.confidence
    WHERE f.source = 'lidar'
      AND (f.geom IS DISTINCT FROM EXCLUDED.geom OR f.attrs IS DISTINCT FROM EXCLUDED.attrs
           OR f.confidence IS DISTINCT FROM EXCLUDED.confidence)
RETURNING f.id, f.ref, (xmax = 0) AS inserted
