-- footprint_stage_repair: ST_MakeValid on the given staged footprints, keeping the
-- polygonal part. $1 feature indexes. Returns idx, ref and whether anything with an
-- area was left.
UPDATE footprint_stage
SET geom = st_multi(st_collectionextract(st_makevalid(geom), 3))
WHERE idx = ANY ($1)
RETURNING idx, ref, NOT st_isempty(geom) AND st_area(geom) > 0 AS usable
