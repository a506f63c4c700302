-- bench_job_reset: makes the jobs of the first $1 footprints (in id order) pending and
-- claimable, and every other job done, all unleased with fresh counters. Only the rows
-- not so already are rewritten, so a reset after a run costs what the run changed,
-- not the whole table (at 10 M jobs a full rewrite takes minutes). The state wanted is
-- written out twice, in SET and WHERE, rather than joining the table to itself.
-- $1 bigint  how many pending
WITH cut AS (
    -- The first footprint whose job is to be done; NULL when every job is pending.
    SELECT (SELECT footprint_id FROM tetto.job ORDER BY footprint_id OFFSET $1 LIMIT 1) AS first_done
)
UPDATE tetto.job j
SET state = CASE WHEN c.first_done IS NULL OR j.footprint_id < c.first_done
                 THEN 'pending' ELSE 'done' END::tetto.job_state,
    run_after = CASE WHEN c.first_done IS NULL OR j.footprint_id < c.first_done
                     THEN now() ELSE j.run_after END,
    finished_at = CASE WHEN c.first_done IS NULL OR j.footprint_id < c.first_done
                       THEN NULL ELSE now() END,
    attempts = 0, finishes = 0,
    lease_owner = NULL, lease_until = NULL, lease_token = NULL
FROM cut c
WHERE j.state <> CASE WHEN c.first_done IS NULL OR j.footprint_id < c.first_done
                      THEN 'pending' ELSE 'done' END::tetto.job_state
   OR j.attempts <> 0 OR j.finishes <> 0 OR j.lease_token IS NOT NULL
   OR ((c.first_done IS NULL OR j.footprint_id < c.first_done) AND j.run_after > now())
