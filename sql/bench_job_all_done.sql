-- bench_job_all_done: marks every job done and unleased, with fresh counters, so a
-- bench can make some pending again. No parameters.
UPDATE tetto.job
SET state = 'done', finished_at = now(), attempts = 0, finishes = 0,
    lease_owner = NULL, lease_until = NULL, lease_token = NULL
