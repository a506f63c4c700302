-- job_status_errors: the commonest reasons of failed jobs, with the footprint id taken
-- out (most reasons start "footprint <id>: "), so that one cause is one line however
-- many buildings it failed.
--
-- $1 bigint  how many reasons
--
-- Returns: last_error text, jobs bigint
SELECT regexp_replace(
           regexp_replace(coalesce(last_error, '(no reason recorded)'), '^footprint [0-9]+: ', ''),
           '\mfootprint [0-9]+', 'footprint <id>', 'g') AS last_error,
       count(*) AS jobs
FROM tetto.job
WHERE state = 'failed'
GROUP BY 1
ORDER BY 2 DESC, 1
LIMIT $1
