-- bench_job_keep_done: deletes all but a given number of done jobs, so the claim
-- latency is measured with that many done jobs in the table.
-- $1 bigint  done jobs to keep (those of the highest footprint ids)
DELETE FROM tetto.job
WHERE footprint_id IN (SELECT footprint_id FROM tetto.job WHERE state = 'done'
                       ORDER BY footprint_id DESC OFFSET $1)
