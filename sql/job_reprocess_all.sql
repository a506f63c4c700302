-- job_reprocess_all: queue every footprint again.
--
-- $1 jsonb  new parameters, or NULL
--
-- Returns: queued integer
SELECT tetto.reprocess_all($1::jsonb) AS queued
