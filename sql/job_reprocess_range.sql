-- job_reprocess_range: queue the next batch of footprints in id order, in this
-- statement's own transaction (`tetto reprocess --all`: a worker finishing a job waits
-- for one batch at most, never for the whole table). Past the last footprint the range
-- is empty and only the parameters are checked.
--
-- $1 bigint   first footprint id of the batch
-- $2 integer  most footprints in the batch
-- $3 jsonb    new parameters, or NULL
--
-- Returns: last_id bigint (the batch's last footprint id; NULL past the last
--          footprint), queued bigint (footprints in the batch, all pending now)
SELECT b.last_id, tetto.queue_range($1, b.last_id, $3::jsonb) AS queued
FROM (SELECT tetto.footprint_batch_end($1, $2) AS last_id) b
