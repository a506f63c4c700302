-- tetto schema, version 11: every statement that waits for job rows locks them in
-- footprint_id order.
--
-- Two statements that each lock several job rows, in different orders, can each hold
-- a row the other waits for. PostgreSQL then aborts one of them after
-- deadlock_timeout (1 s by default) with "deadlock detected": a worker's store stalls
-- and is retried, or a batch of `reprocess --all` fails. An UPDATE takes its rows in
-- the order of its plan (a bitmap heap scan goes in physical order, which after a few
-- updates is not footprint order). tests/queue_lock_order.rs makes these deadlocks
-- happen on V10 (session 17's bench scale had logged stores failing beside a sweep,
-- their reason then lost). With one order for everyone there is no cycle:
--   * tetto.queue_range (reprocess --all, reprocess_all) updates along the primary key,
--     and tetto.queue_footprints (every other reprocess, the footprint triggers)
--     inserts in footprint_id order;
--   * the worker's statements (sql/building_store.sql, job_fail.sql, job_release.sql)
--     lock their few jobs in footprint_id order first, and its heartbeat skips rows another transaction holds (a row held
--     is being finished or requeued: its lease is about to end anyway);
--   * claims and the rescue of expired leases already skip locked rows.

-- The UPDATE walks the primary key, so it takes the jobs in footprint_id order as it
-- goes: the function's own planner settings rule out a sequential or a bitmap heap
-- scan (physical order), whatever the session has set. One pass, as in V10. (A
-- separate `SELECT ... ORDER BY footprint_id FOR NO KEY UPDATE` first, materialised
-- and joined back, gave the order too, but at 10 M jobs it made reprocess_all() 3.4
-- times slower: the 10 M ids were sorted, stored and hash-joined on disk.)
CREATE OR REPLACE FUNCTION tetto.queue_range(lo bigint, hi bigint, new_params jsonb DEFAULT NULL)
RETURNS bigint
LANGUAGE plpgsql
SET enable_indexscan = on
SET enable_seqscan = off
SET enable_bitmapscan = off
AS $$
DECLARE
    moved bigint;
    added bigint;
BEGIN
    IF new_params IS NOT NULL THEN
        PERFORM tetto.job_params_check(new_params);
    END IF;
    UPDATE tetto.job j
    SET state = 'pending', attempts = 0, run_after = now(),
        lease_owner = NULL, lease_until = NULL, lease_token = NULL,
        last_error = NULL, params = COALESCE(new_params, j.params), updated_at = now()
    WHERE j.footprint_id BETWEEN lo AND hi
      AND NOT (j.state = 'pending' AND j.attempts = 0 AND j.run_after <= now()
               AND (new_params IS NULL OR j.params IS NOT DISTINCT FROM new_params));
    GET DIAGNOSTICS moved = ROW_COUNT;
    INSERT INTO tetto.job (footprint_id, params)
    SELECT f.id, new_params FROM tetto.footprint f
    WHERE f.id BETWEEN lo AND hi
      AND NOT EXISTS (SELECT 1 FROM tetto.job j WHERE j.footprint_id = f.id)
    ORDER BY f.id
    ON CONFLICT (footprint_id) DO NOTHING;
    GET DIAGNOSTICS added = ROW_COUNT;
    IF moved + added > 0 THEN
        PERFORM pg_notify('tetto_jobs', '');
    END IF;
    RETURN (SELECT count(*) FROM tetto.footprint f WHERE f.id BETWEEN lo AND hi);
END
$$;

-- As in V6; the rows go to ON CONFLICT in footprint_id order, so the jobs are locked
-- in that order.
CREATE OR REPLACE FUNCTION tetto.queue_footprints(ids bigint[], new_params jsonb DEFAULT NULL)
RETURNS integer
LANGUAGE plpgsql AS $$
DECLARE
    n integer;
BEGIN
    IF new_params IS NOT NULL THEN
        PERFORM tetto.job_params_check(new_params);
    END IF;
    INSERT INTO tetto.job AS j (footprint_id, params)
    SELECT DISTINCT id, new_params FROM unnest(ids) AS t(id)
    ORDER BY id
    ON CONFLICT (footprint_id) DO UPDATE
        SET state = 'pending', attempts = 0, run_after = now(),
            lease_owner = NULL, lease_until = NULL, lease_token = NULL,
            last_error = NULL, params = COALESCE(EXCLUDED.params, j.params),
            updated_at = now();
    GET DIAGNOSTICS n = ROW_COUNT;
    IF n > 0 THEN
        PERFORM pg_notify('tetto_jobs', '');
    END IF;
    RETURN n;
END
$$;
