-- bench_chaos_verdict: what a chaos run left behind. No parameters.
-- Returns footprints; lost (footprints without a building or whose job is not done);
-- duplicated (finishes beyond the first); bad_surfaces (surfaces orphaned, of another
-- LoD than their building's, or numbered outside its faces, plus buildings whose
-- surface count differs from their face count); failed jobs.
SELECT
  (SELECT count(*) FROM tetto.footprint) AS footprints,
  (SELECT count(*) FROM tetto.footprint f
     LEFT JOIN tetto.building b ON b.footprint_id = f.id
     LEFT JOIN tetto.job j ON j.footprint_id = f.id
    WHERE b.footprint_id IS NULL OR j.state IS DISTINCT FROM 'done') AS lost,
  (SELECT coalesce(sum(finishes - 1), 0)::bigint FROM tetto.job WHERE finishes > 1) AS duplicated,
  (SELECT count(*) FROM tetto.surface s
     LEFT JOIN tetto.building b USING (footprint_id)
    WHERE b.footprint_id IS NULL OR s.lod <> b.lod
       OR s.face < 0 OR s.face >= ST_NumGeometries(b.geom))
  + (SELECT count(*) FROM tetto.building b
      WHERE ST_NumGeometries(b.geom) <> (SELECT count(*) FROM tetto.surface s
            WHERE s.footprint_id = b.footprint_id AND s.lod = b.lod)) AS bad_surfaces,
  (SELECT count(*) FROM tetto.job WHERE state = 'failed') AS failed
