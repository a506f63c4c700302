-- job_release: give back jobs claimed but not worked on (shutdown), token-checked.
--
-- The attempt did not happen, so it is not counted.
--
-- $1 bigint[]  footprint ids
-- $2 bigint[]  lease tokens held, same order
--
-- Returns: footprint_id bigint (the jobs released)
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
SET state = 'pending',
    attempts = greatest(j.attempts - 1, 0),
    run_after = now(),
    lease_owner = NULL,
    lease_until = NULL,
    lease_token = NULL,
    updated_at = now()
FROM unnest($1::bigint[], $2::bigint[]) AS r(id, token)
JOIN locked l ON l.footprint_id = r.id
WHERE j.footprint_id = r.id
  AND j.state = 'running'
  AND j.lease_token = r.token
RETURNING j.footprint_id
