-- job_reprocess_ids: queue these footprints again (tetto.reprocess(ids, params));
-- ids without a footprint refuse the whole call (invalid_parameter_value, naming them).
--
-- $1 bigint[]  footprint ids
-- $2 jsonb     new reconstruction parameters, or NULL to keep each job's own
--
-- Returns: queued integer
SELECT tetto.reprocess($1::bigint[], $2::jsonb) AS queued
