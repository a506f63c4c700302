-- job_status: job counts per state and completions over the last minute, from the
-- view tetto.queue_status (schema V10: counts kept by triggers, so this reads a few
-- thousand rows however many jobs there are).
--
-- No parameters.
-- Returns: pending bigint, running bigint, done bigint, failed bigint,
--          done_last_minute bigint, ready bigint (pending and claimable now)
SELECT pending, running, done, failed, done_last_minute, ready FROM tetto.queue_status
