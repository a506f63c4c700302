-- job_status: job counts per state and completions over the last minute.
--
-- No parameters.
-- Returns: pending bigint, running bigint, done bigint, failed bigint,
--          done_last_minute bigint, ready bigint (pending and claimable now)
SELECT count(*) FILTER (WHERE state = 'pending') AS pending,
       count(*) FILTER (WHERE state = 'running') AS running,
       count(*) FILTER (WHERE state = 'done') AS done,
       count(*) FILTER (WHERE state = 'failed') AS failed,
       count(*) FILTER (WHERE state = 'done' AND finished_at > now() - interval '1 minute') AS done_last_minute,
       count(*) FILTER (WHERE state = 'pending' AND run_after <= now()) AS ready
FROM tetto.job
