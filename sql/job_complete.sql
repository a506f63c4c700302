-- job_complete: mark jobs done, but only those whose lease we still hold.
--
-- Runs first in the finish transaction; the caller then writes buildings only for the
-- ids returned, so a finish whose token is no longer current writes nothing. The row
-- locks taken here make a concurrent requeue (tetto.queue_footprints) wait for our
-- commit and then supersede it, never interleave.
--
-- $1 bigint[]  footprint ids
-- $2 bigint[]  the lease tokens we hold, same order
--
-- Returns: footprint_id bigint (the jobs completed)
UPDATE tetto.job j
SET state = 'done',
    finishes = j.finishes + 1,
    finished_at = now(),
    last_error = NULL,
    lease_owner = NULL,
    lease_until = NULL,
    lease_token = NULL,
    updated_at = now()
FROM unnest($1::bigint[], $2::bigint[]) AS f(id, token)
WHERE j.footprint_id = f.id
  AND j.state = 'running'
  AND j.lease_token = f.token
RETURNING j.footprint_id
