-- job_rescue_stuck: make running jobs whose lease expired claimable again.
--
-- Their worker died, hung or lost the database for longer than the lease. A job that
-- has used all its attempts ends `failed` instead. Rows a finishing worker has locked
-- are skipped: that finish is about to commit or be refused.
--
-- $1 bigint  at most this many jobs per tick
--
-- Returns: footprint_id bigint, state text (the new state)
WITH stuck AS (
    SELECT footprint_id
    FROM tetto.job
    WHERE state = 'running' AND lease_until < now()
    ORDER BY lease_until
    LIMIT $1
    FOR UPDATE SKIP LOCKED
)
UPDATE tetto.job j
SET state = CASE WHEN j.attempts >= j.max_attempts
                 THEN 'failed'::tetto.job_state ELSE 'pending'::tetto.job_state END,
    last_error = CASE WHEN j.attempts >= j.max_attempts
                      THEN format('lease expired %s times', j.rescues + 1) ELSE j.last_error END,
    finished_at = CASE WHEN j.attempts >= j.max_attempts THEN now() ELSE j.finished_at END,
    run_after = now(),
    rescues = j.rescues + 1,
    lease_owner = NULL,
    lease_until = NULL,
    lease_token = NULL,
    updated_at = now()
FROM stuck s
WHERE j.footprint_id = s.footprint_id
RETURNING j.footprint_id, j.state::text
