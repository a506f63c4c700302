-- bench_job_first_pending: makes the jobs of the first footprints pending, claimable now.
-- $1 bigint  how many, in footprint id order
UPDATE tetto.job SET state = 'pending', run_after = now()
WHERE footprint_id IN (SELECT footprint_id FROM tetto.job ORDER BY footprint_id LIMIT $1)
