-- job_status_errors: the commonest reasons of failed jobs.
--
-- $1 bigint  how many reasons
--
-- Returns: last_error text, jobs bigint
SELECT coalesce(last_error, '(no reason recorded)') AS last_error, count(*) AS jobs
FROM tetto.job
WHERE state = 'failed'
GROUP BY 1
ORDER BY 2 DESC, 1
LIMIT $1
