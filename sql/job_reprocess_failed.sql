-- job_reprocess_failed: queue every failed footprint again.
--
-- $1 jsonb  new parameters, or NULL
--
-- Returns: queued integer
SELECT tetto.reprocess_failed($1::jsonb) AS queued
