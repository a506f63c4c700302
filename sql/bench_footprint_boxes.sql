-- bench_footprint_boxes: synthetic 10 x 8 m footprints on a 20 m grid of 1000 columns
-- (EPSG:28992), refs 'B' || i; the trigger queues their jobs.
-- $1 bigint  first i
-- $2 bigint  last i (inclusive)
INSERT INTO tetto.footprint (ref, geom)
SELECT 'B' || i, ST_Multi(ST_MakeEnvelope(85000 + (i % 1000) * 20, 447000 + (i / 1000) * 20,
       85010 + (i % 1000) * 20, 447008 + (i / 1000) * 20, 28992))
FROM generate_series($1::bigint, $2::bigint) AS i
