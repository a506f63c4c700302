-- job_fail: record failed attempts, but only for leases we still hold.
--
-- A permanent failure, or a retryable one on the last attempt, ends `failed` with its
-- reason; otherwise the job goes back to `pending`, claimable after the backoff.
--
-- $1 bigint[]   footprint ids
-- $2 bigint[]   lease tokens held, same order
-- $3 text[]     error messages
-- $4 boolean[]  true when retrying cannot help
-- $5 float8[]   backoff in seconds before the next attempt (jitter already applied)
--
-- Returns: footprint_id bigint, state text (the new state)
-- Locked in footprint_id order, as every statement that waits for job rows does
-- (schema V11).
WITH locked AS MATERIALIZED (
    SELECT footprint_id
    FROM tetto.job
    WHERE footprint_id = ANY ($1::bigint[])
    ORDER BY footprint_id
    FOR NO KEY UPDATE
)
UPDATE tetto.job j
SET state = CASE WHEN f.permanent OR j.attempts >= j.max_attempts
                 THEN 'failed'::tetto.job_state ELSE 'pending'::tetto.job_state END,
    run_after = CASE WHEN f.permanent OR j.attempts >= j.max_attempts
                     THEN j.run_after ELSE now() + make_interval(secs => f.backoff) END,
    finished_at = CASE WHEN f.permanent OR j.attempts >= j.max_attempts
                       THEN now() ELSE j.finished_at END,
    last_error = f.error,
    lease_owner = NULL,
    lease_until = NULL,
    lease_token = NULL,
    updated_at = now()
FROM unnest($1::bigint[], $2::bigint[], $3::text[], $4::boolean[], $5::float8[])
     AS f(id, token, error, permanent, backoff)
JOIN locked l ON l.footprint_id = f.id
WHERE j.footprint_id = f.id
  AND j.state = 'running'
  AND j.lease_token = f.token
RETURNING j.footprint_id, j.state::text
