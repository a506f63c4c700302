-- job_claim: lease up to $2 claimable jobs to one worker, in claim order.
--
-- One statement, one short transaction: the CTE walks job_claimable_idx (priority DESC,
-- run_after, footprint_id) and locks rows with SKIP LOCKED, so concurrent workers take
-- disjoint batches without waiting for each other; the UPDATE stamps the lease.
--
-- $1 text     lease owner (worker id host:pid:uuid)
-- $2 bigint   batch size
-- $3 float8   lease length in seconds
-- $4 integer  max_attempts to stamp on the job, or NULL to keep the job's own
--
-- Returns: footprint_id bigint, lease_token bigint, attempts integer,
--          max_attempts integer, params jsonb
WITH claimable AS (
    SELECT footprint_id
    FROM tetto.job
    WHERE state = 'pending' AND run_after <= now()
    ORDER BY priority DESC, run_after, footprint_id
    LIMIT $2
    FOR UPDATE SKIP LOCKED
)
UPDATE tetto.job j
SET state = 'running',
    attempts = j.attempts + 1,
    max_attempts = COALESCE($4, j.max_attempts),
    lease_owner = $1,
    lease_until = now() + make_interval(secs => $3),
    lease_token = nextval('tetto.lease_token_seq'),
    updated_at = now()
FROM claimable c
WHERE j.footprint_id = c.footprint_id
RETURNING j.footprint_id, j.lease_token, j.attempts, j.max_attempts, j.params
