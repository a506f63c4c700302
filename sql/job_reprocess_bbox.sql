-- job_reprocess_bbox: queue every footprint intersecting a box in the database's SRID
-- (tetto.reprocess(area, params)).
--
-- $1..$4 float8  min x, min y, max x, max y
-- $5 jsonb       new parameters, or NULL
--
-- Returns: queued integer
SELECT tetto.reprocess(
           ST_MakeEnvelope($1, $2, $3, $4, (SELECT srid FROM tetto.settings)), $5::jsonb) AS queued
