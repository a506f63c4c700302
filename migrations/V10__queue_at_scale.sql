-- tetto schema, version 10: the queue at a country's size (issue 18).
--
-- 1. Job counts kept, not counted. `tetto status` ran count(*) over every job, linear in
--    the table (1 s at 1 M jobs). tetto.job_count now holds what each statement on
--    tetto.job moved between states, one row per statement and state, appended by an
--    AFTER ... FOR EACH STATEMENT trigger from its transition tables. Appending takes
--    no lock another writer waits for (a counter row updated in place would serialise
--    the workers and could deadlock two of them); a row commits or rolls back with the
--    change it counts, so the sum under any snapshot equals count(*) under it. Now and
--    then (one writing transaction in 64) rows older than a minute are folded into
--    one row per state; rows another transaction is folding are skipped (SKIP LOCKED),
--    so folding never waits. `finished` counts the successful finishes of the
--    statement, for the rate over the last minute.
--    The view tetto.queue_status reads them, for `tetto status`, KEDA and dashboards.
-- 2. Failed jobs get a partial index: the commonest errors and reprocess_failed read
--    only them.
-- 3. Autovacuum on tetto.job at 1 % dead rows, not the default 20 %: at 10 M jobs the
--    default waits for 2 M dead rows, while claims walk the dead entries at the front
--    of the claim index (bench scale at 10 M saw 182,000 dead rows and no autovacuum).
-- 4. Reprocessing by id range, in batches that commit one by one: tetto.queue_range
--    queues the footprints of one batch with a plain UPDATE of the jobs they have
--    (jobs already pending, claimable and with the same parameters are left as they
--    are) and an INSERT of the ones they lack; CALL tetto.reprocess_all_batched() runs
--    it over every footprint, committing each batch, so a worker finishing a job waits
--    for one batch, not for the whole table. tetto.reprocess_all() stays one
--    transaction (all or nothing) on the same range statement.

CREATE TABLE tetto.job_count (
    at       timestamptz NOT NULL DEFAULT now(),
    state    tetto.job_state NOT NULL,
    jobs     bigint NOT NULL,
    finished bigint NOT NULL DEFAULT 0
);
COMMENT ON TABLE tetto.job_count IS 'jobs per state as appended deltas (sum jobs by state = count of tetto.job by state); maintained by triggers on tetto.job';
COMMENT ON COLUMN tetto.job_count.at IS 'start of the transaction that made the change; -infinity for folded rows';
COMMENT ON COLUMN tetto.job_count.finished IS 'successful finishes counted in this row (0 once folded)';

INSERT INTO tetto.job_count (at, state, jobs)
SELECT '-infinity', state, count(*) FROM tetto.job GROUP BY state;

-- Folds the rows older than a minute (past the rate's window) into one row per state;
-- never waits.
CREATE FUNCTION tetto.job_count_fold() RETURNS void
LANGUAGE sql SECURITY DEFINER SET search_path = pg_catalog, tetto AS $$
    WITH folded AS (
        DELETE FROM tetto.job_count c
        WHERE c.ctid = ANY (ARRAY(
            SELECT ctid FROM tetto.job_count
            WHERE at < now() - interval '1 minute'
            FOR UPDATE SKIP LOCKED))
        RETURNING c.state, c.jobs
    )
    INSERT INTO tetto.job_count (at, state, jobs)
    SELECT '-infinity', state, sum(jobs) FROM folded GROUP BY state HAVING sum(jobs) <> 0
$$;
COMMENT ON FUNCTION tetto.job_count_fold() IS 'fold tetto.job_count rows older than a minute into one per state';

-- Security definer: every role that may change jobs (workers, editors whose footprint
-- edits queue jobs) keeps the counts without a grant on the count table.
CREATE FUNCTION tetto.job_count_moved() RETURNS trigger
LANGUAGE plpgsql SECURITY DEFINER SET search_path = pg_catalog, tetto AS $$
BEGIN
    IF TG_OP = 'INSERT' THEN
        INSERT INTO tetto.job_count (state, jobs, finished)
        SELECT n.state, count(*), coalesce(sum(n.finishes) FILTER (WHERE n.state = 'done'), 0)
        FROM new_rows n GROUP BY n.state;
    ELSIF TG_OP = 'DELETE' THEN
        INSERT INTO tetto.job_count (state, jobs)
        SELECT o.state, -count(*) FROM old_rows o GROUP BY o.state;
    ELSE
        -- Per state, the rows that left it and the rows that entered it, counted
        -- apart: no join of the two transition tables (which the planner, without
        -- statistics on them, can make a nested loop over both). Finishes only ever
        -- grow by one on a successful finish, so their net growth is the statement's.
        WITH moved AS (
            SELECT o.state, -count(*) AS jobs, -sum(o.finishes) AS finishes
            FROM old_rows o GROUP BY o.state
            UNION ALL
            SELECT n.state, count(*), sum(n.finishes)
            FROM new_rows n GROUP BY n.state
        ),
        per_state AS (
            SELECT m.state, sum(m.jobs) AS jobs FROM moved m GROUP BY m.state
        ),
        finished AS (
            SELECT greatest(coalesce(sum(m.finishes), 0), 0) AS n FROM moved m
        )
        INSERT INTO tetto.job_count (state, jobs, finished)
        SELECT s.state, coalesce(p.jobs, 0), CASE WHEN s.state = 'done' THEN f.n ELSE 0 END
        FROM unnest(enum_range(NULL::tetto.job_state)) AS s(state)
        LEFT JOIN per_state p ON p.state = s.state
        CROSS JOIN finished f
        WHERE coalesce(p.jobs, 0) <> 0 OR (s.state = 'done' AND f.n > 0);
    END IF;
    IF txid_current() % 64 = 0 THEN
        PERFORM tetto.job_count_fold();
    END IF;
    RETURN NULL;
END
$$;
CREATE TRIGGER job_count_inserted AFTER INSERT ON tetto.job
    REFERENCING NEW TABLE AS new_rows
    FOR EACH STATEMENT EXECUTE FUNCTION tetto.job_count_moved();
CREATE TRIGGER job_count_updated AFTER UPDATE ON tetto.job
    REFERENCING OLD TABLE AS old_rows NEW TABLE AS new_rows
    FOR EACH STATEMENT EXECUTE FUNCTION tetto.job_count_moved();
CREATE TRIGGER job_count_deleted AFTER DELETE ON tetto.job
    REFERENCING OLD TABLE AS old_rows
    FOR EACH STATEMENT EXECUTE FUNCTION tetto.job_count_moved();

CREATE FUNCTION tetto.job_count_truncated() RETURNS trigger
LANGUAGE plpgsql SECURITY DEFINER SET search_path = pg_catalog, tetto AS $$
BEGIN
    DELETE FROM tetto.job_count;
    RETURN NULL;
END
$$;
CREATE TRIGGER job_count_truncated AFTER TRUNCATE ON tetto.job
    FOR EACH STATEMENT EXECUTE FUNCTION tetto.job_count_truncated();

-- What `tetto status`, KEDA's scaler and a dashboard read: the job counts per state
-- from tetto.job_count, the successful finishes of the last minute, and `ready`, the
-- pending jobs claimable now: pending less those waiting out a retry backoff, found
-- per priority in the claim index (a loose index scan over the few priorities, then
-- run_after > now() in each), so only the waiting jobs are read.
CREATE VIEW tetto.queue_status AS
WITH RECURSIVE counts AS (
    SELECT coalesce(sum(jobs) FILTER (WHERE state = 'pending'), 0)::bigint AS pending,
           coalesce(sum(jobs) FILTER (WHERE state = 'running'), 0)::bigint AS running,
           coalesce(sum(jobs) FILTER (WHERE state = 'done'), 0)::bigint AS done,
           coalesce(sum(jobs) FILTER (WHERE state = 'failed'), 0)::bigint AS failed,
           coalesce(sum(finished) FILTER (WHERE at > now() - interval '1 minute'), 0)::bigint AS done_last_minute
    FROM tetto.job_count
),
priorities(priority) AS (
    (SELECT priority FROM tetto.job WHERE state = 'pending' ORDER BY priority DESC LIMIT 1)
    UNION ALL
    SELECT (SELECT j.priority FROM tetto.job j
            WHERE j.state = 'pending' AND j.priority < p.priority
            ORDER BY j.priority DESC LIMIT 1)
    FROM priorities p
    WHERE p.priority IS NOT NULL
),
waiting AS (
    SELECT coalesce(sum((SELECT count(*) FROM tetto.job j
                         WHERE j.state = 'pending' AND j.priority = p.priority
                           AND j.run_after > now())), 0)::bigint AS jobs
    FROM priorities p
    WHERE p.priority IS NOT NULL
)
SELECT c.pending, c.running, c.done, c.failed, c.done_last_minute,
       c.pending - w.jobs AS ready
FROM counts c, waiting w;
COMMENT ON VIEW tetto.queue_status IS 'job counts per state (kept by triggers), finishes in the last minute, and the pending jobs claimable now';

CREATE INDEX job_failed_idx ON tetto.job (footprint_id) WHERE state = 'failed';

ALTER TABLE tetto.job SET (autovacuum_vacuum_scale_factor = 0.01, autovacuum_analyze_scale_factor = 0.02);

-- Queues the footprints with ids in [lo, hi]: the jobs they have are made pending again
-- (as tetto.queue_footprints does; a job already pending, claimable now, never tried
-- and with these parameters is left alone), the ones they lack are added. Returns how
-- many footprints the range holds, all of them pending afterwards.
CREATE FUNCTION tetto.queue_range(lo bigint, hi bigint, new_params jsonb DEFAULT NULL)
RETURNS bigint
LANGUAGE plpgsql AS $$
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
    ON CONFLICT (footprint_id) DO NOTHING;
    GET DIAGNOSTICS added = ROW_COUNT;
    IF moved + added > 0 THEN
        PERFORM pg_notify('tetto_jobs', '');
    END IF;
    RETURN (SELECT count(*) FROM tetto.footprint f WHERE f.id BETWEEN lo AND hi);
END
$$;
COMMENT ON FUNCTION tetto.queue_range(bigint, bigint, jsonb) IS 'make the jobs of footprints lo..hi pending (optionally with new parameters); returns the footprints in the range';

-- The upper id of the batch of at most `size` footprints starting at `lo`, or NULL
-- past the last footprint.
CREATE FUNCTION tetto.footprint_batch_end(lo bigint, size integer)
RETURNS bigint
LANGUAGE sql STABLE AS $$
    SELECT max(id) FROM (SELECT id FROM tetto.footprint WHERE id >= lo ORDER BY id LIMIT size) b
$$;

CREATE OR REPLACE FUNCTION tetto.reprocess_all(new_params jsonb DEFAULT NULL)
RETURNS integer LANGUAGE sql AS $$
    SELECT tetto.queue_range(min(id), max(id), new_params)::integer FROM tetto.footprint
$$;
COMMENT ON FUNCTION tetto.reprocess_all(jsonb) IS 'rebuild every footprint, in one transaction (for many footprints: CALL tetto.reprocess_all_batched())';

CREATE PROCEDURE tetto.reprocess_all_batched(new_params jsonb DEFAULT NULL, batch integer DEFAULT 10000,
                                             INOUT queued bigint DEFAULT 0)
LANGUAGE plpgsql AS $$
DECLARE
    lo bigint := (SELECT min(id) FROM tetto.footprint);
    hi bigint;
BEGIN
    IF batch IS NULL OR batch < 1 THEN
        RAISE EXCEPTION USING ERRCODE = 'invalid_parameter_value',
            MESSAGE = format('reprocess_all_batched: batch must be a whole number >= 1, got %s', coalesce(batch::text, 'null'));
    END IF;
    IF new_params IS NOT NULL THEN
        PERFORM tetto.job_params_check(new_params);
    END IF;
    queued := 0;
    LOOP
        hi := tetto.footprint_batch_end(lo, batch);
        EXIT WHEN hi IS NULL;
        queued := queued + tetto.queue_range(lo, hi, new_params);
        COMMIT;
        lo := hi + 1;
    END LOOP;
END
$$;
COMMENT ON PROCEDURE tetto.reprocess_all_batched(jsonb, integer, bigint) IS 'rebuild every footprint, committing every batch footprints (call outside a transaction block)';
