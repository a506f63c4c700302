-- bench_done_recon_seconds: done jobs and the reconstruction time summed over the
-- stored buildings. No parameters.
-- Returns done bigint, recon_s double precision.
SELECT (SELECT count(*) FROM tetto.job WHERE state = 'done') AS done,
       coalesce(sum(elapsed_ms), 0) / 1000.0 AS recon_s
FROM tetto.building
