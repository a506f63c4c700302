-- footprint_merge: insert new refs, update those whose geometry or attributes changed,
-- leave the rest alone (the triggers of migration V2 queue what changed).
-- Returns one row per inserted or updated footprint: inserted (false = updated).
INSERT INTO tetto.footprint AS f (ref, geom, attrs)
SELECT ref, geom, attrs FROM footprint_stage ORDER BY idx
ON CONFLICT (ref) DO UPDATE
    SET geom = EXCLUDED.geom, attrs = EXCLUDED.attrs
    WHERE f.geom IS DISTINCT FROM EXCLUDED.geom OR f.attrs IS DISTINCT FROM EXCLUDED.attrs
RETURNING (xmax = 0) AS inserted
