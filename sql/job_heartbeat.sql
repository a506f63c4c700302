-- job_heartbeat: extend the leases of all jobs a worker has in hand, in one statement.
--
-- Token-checked: a lease that was rescued or requeued meanwhile is not extended, and
-- its id is missing from the result.
--
-- A job another transaction holds is skipped, not waited for (schema V11): it is being
-- finished by this worker's own store, or requeued, so its lease is about to end
-- anyway; waiting could close a lock cycle with them. A lease skipped while still
-- current is extended by the next heartbeat, well before it expires.
--
-- $1 bigint[]  footprint ids
-- $2 bigint[]  lease tokens held, same order
-- $3 float8    new lease length in seconds from now
--
-- Returns: footprint_id bigint (the leases extended)
WITH held AS MATERIALIZED (
    SELECT j.footprint_id
    FROM tetto.job j
    JOIN unnest($1::bigint[], $2::bigint[]) AS h(id, token) ON j.footprint_id = h.id
    WHERE j.state = 'running'
      AND j.lease_token = h.token
    FOR NO KEY UPDATE OF j SKIP LOCKED
)
UPDATE tetto.job j
SET lease_until = now() + make_interval(secs => $3)
FROM held
WHERE j.footprint_id = held.footprint_id
RETURNING j.footprint_id
