-- detect_footprint_delete: the footprints a detection replaces (their buildings and
-- jobs go with them). $1 bigint[]: footprint ids. Returns the number deleted.
WITH gone AS (DELETE FROM tetto.footprint WHERE id = ANY($1::bigint[]) RETURNING 1)
SELECT count(*) AS deleted FROM gone
