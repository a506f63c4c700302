-- job_count_done: how many jobs are done, for the benches' progress. No parameters.
-- Returns done bigint.
SELECT count(*) AS done FROM tetto.job WHERE state = 'done'
