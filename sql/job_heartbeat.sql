-- job_heartbeat: extend the leases of all jobs a worker has in hand, in one statement.
--
-- Token-checked: a lease that was rescued or requeued meanwhile is not extended, and
-- its id is missing from the result.
--
-- $1 bigint[]  footprint ids
-- $2 bigint[]  lease tokens held, same order
-- $3 float8    new lease length in seconds from now
--
-- Returns: footprint_id bigint (the leases still held)
UPDATE tetto.job j
SET lease_until = now() + make_interval(secs => $3)
FROM unnest($1::bigint[], $2::bigint[]) AS h(id, token)
WHERE j.footprint_id = h.id
  AND j.state = 'running'
  AND j.lease_token = h.token
RETURNING j.footprint_id
