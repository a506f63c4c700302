-- tetto schema, version 2: what puts buildings on the queue.
--
-- One function, tetto.queue_footprints, makes a footprint's job pending again (new or
-- not) and wakes the workers with NOTIFY tetto_jobs. Triggers call it when a footprint
-- is inserted or its geometry changes, when points or DTM tiles under it change; users
-- call it through tetto.reprocess(...). Requeueing a running job clears its lease, so
-- the stale result of the worker holding it is refused at finish (fencing token).

CREATE FUNCTION tetto.queue_footprints(ids bigint[], new_params jsonb DEFAULT NULL)
RETURNS integer
LANGUAGE plpgsql AS $$
DECLARE
    n integer;
BEGIN
    INSERT INTO tetto.job AS j (footprint_id, params)
    SELECT DISTINCT id, new_params FROM unnest(ids) AS t(id)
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
COMMENT ON FUNCTION tetto.queue_footprints(bigint[], jsonb) IS 'make these footprints'' jobs pending (optionally with new parameters) and notify the workers';

-- Footprints: new ones and changed geometries go on the queue.
CREATE FUNCTION tetto.footprint_touch() RETURNS trigger
LANGUAGE plpgsql AS $$
BEGIN
    IF NEW.geom IS DISTINCT FROM OLD.geom OR NEW.attrs IS DISTINCT FROM OLD.attrs THEN
        NEW.updated_at := now();
    END IF;
    RETURN NEW;
END
$$;
CREATE TRIGGER footprint_touch BEFORE UPDATE ON tetto.footprint
    FOR EACH ROW EXECUTE FUNCTION tetto.footprint_touch();

CREATE FUNCTION tetto.footprint_queue_inserted() RETURNS trigger
LANGUAGE plpgsql AS $$
BEGIN
    PERFORM tetto.queue_footprints(ARRAY(SELECT id FROM new_rows));
    RETURN NULL;
END
$$;
CREATE TRIGGER footprint_queue_inserted AFTER INSERT ON tetto.footprint
    REFERENCING NEW TABLE AS new_rows
    FOR EACH STATEMENT EXECUTE FUNCTION tetto.footprint_queue_inserted();

CREATE FUNCTION tetto.footprint_queue_updated() RETURNS trigger
LANGUAGE plpgsql AS $$
BEGIN
    PERFORM tetto.queue_footprints(ARRAY(
        SELECT n.id FROM new_rows n JOIN old_rows o ON o.id = n.id
        WHERE n.geom IS DISTINCT FROM o.geom));
    RETURN NULL;
END
$$;
CREATE TRIGGER footprint_queue_updated AFTER UPDATE ON tetto.footprint
    REFERENCING OLD TABLE AS old_rows NEW TABLE AS new_rows
    FOR EACH STATEMENT EXECUTE FUNCTION tetto.footprint_queue_updated();

-- Points: any footprint whose points were added or removed is rebuilt.
CREATE FUNCTION tetto.points_queue_inserted() RETURNS trigger
LANGUAGE plpgsql AS $$
BEGIN
    PERFORM tetto.queue_footprints(ARRAY(SELECT DISTINCT footprint_id FROM new_rows));
    RETURN NULL;
END
$$;
CREATE TRIGGER points_queue_inserted AFTER INSERT ON tetto.footprint_points
    REFERENCING NEW TABLE AS new_rows
    FOR EACH STATEMENT EXECUTE FUNCTION tetto.points_queue_inserted();

CREATE FUNCTION tetto.points_queue_deleted() RETURNS trigger
LANGUAGE plpgsql AS $$
BEGIN
    -- Rows deleted by a footprint's own deletion cascade have no footprint left.
    PERFORM tetto.queue_footprints(ARRAY(
        SELECT DISTINCT o.footprint_id FROM old_rows o
        WHERE EXISTS (SELECT 1 FROM tetto.footprint f WHERE f.id = o.footprint_id)));
    RETURN NULL;
END
$$;
CREATE TRIGGER points_queue_deleted AFTER DELETE ON tetto.footprint_points
    REFERENCING OLD TABLE AS old_rows
    FOR EACH STATEMENT EXECUTE FUNCTION tetto.points_queue_deleted();

-- DTM tiles: the footprints under a new, changed or removed tile are rebuilt.
CREATE FUNCTION tetto.dtm_queue_changed() RETURNS trigger
LANGUAGE plpgsql AS $$
BEGIN
    IF TG_OP IN ('INSERT', 'UPDATE') THEN
        PERFORM tetto.queue_footprints(ARRAY(
            SELECT DISTINCT f.id FROM new_rows t JOIN tetto.footprint f
                ON f.geom && st_convexhull(t.rast)));
    END IF;
    IF TG_OP IN ('DELETE', 'UPDATE') THEN
        PERFORM tetto.queue_footprints(ARRAY(
            SELECT DISTINCT f.id FROM old_rows t JOIN tetto.footprint f
                ON f.geom && st_convexhull(t.rast)));
    END IF;
    RETURN NULL;
END
$$;
CREATE TRIGGER dtm_queue_inserted AFTER INSERT ON tetto.dtm
    REFERENCING NEW TABLE AS new_rows
    FOR EACH STATEMENT EXECUTE FUNCTION tetto.dtm_queue_changed();
CREATE TRIGGER dtm_queue_updated AFTER UPDATE ON tetto.dtm
    REFERENCING OLD TABLE AS old_rows NEW TABLE AS new_rows
    FOR EACH STATEMENT EXECUTE FUNCTION tetto.dtm_queue_changed();
CREATE TRIGGER dtm_queue_deleted AFTER DELETE ON tetto.dtm
    REFERENCING OLD TABLE AS old_rows
    FOR EACH STATEMENT EXECUTE FUNCTION tetto.dtm_queue_changed();

-- What users call from SQL (and `tetto reprocess` calls for them).
CREATE FUNCTION tetto.reprocess(ids bigint[], new_params jsonb DEFAULT NULL)
RETURNS integer LANGUAGE sql AS $$
    SELECT tetto.queue_footprints(ARRAY(SELECT id FROM tetto.footprint WHERE id = ANY (ids)), new_params)
$$;
COMMENT ON FUNCTION tetto.reprocess(bigint[], jsonb) IS 'rebuild these footprints';

CREATE FUNCTION tetto.reprocess(area geometry, new_params jsonb DEFAULT NULL)
RETURNS integer LANGUAGE sql AS $$
    SELECT tetto.queue_footprints(ARRAY(
        SELECT id FROM tetto.footprint
        WHERE geom && st_transform(area, (SELECT srid FROM tetto.settings))
          AND st_intersects(geom, st_transform(area, (SELECT srid FROM tetto.settings)))), new_params)
$$;
COMMENT ON FUNCTION tetto.reprocess(geometry, jsonb) IS 'rebuild every footprint intersecting this geometry';

CREATE FUNCTION tetto.reprocess_failed(new_params jsonb DEFAULT NULL)
RETURNS integer LANGUAGE sql AS $$
    SELECT tetto.queue_footprints(ARRAY(SELECT footprint_id FROM tetto.job WHERE state = 'failed'), new_params)
$$;
COMMENT ON FUNCTION tetto.reprocess_failed(jsonb) IS 'retry every failed footprint';

CREATE FUNCTION tetto.reprocess_all(new_params jsonb DEFAULT NULL)
RETURNS integer LANGUAGE sql AS $$
    SELECT tetto.queue_footprints(ARRAY(SELECT id FROM tetto.footprint), new_params)
$$;
COMMENT ON FUNCTION tetto.reprocess_all(jsonb) IS 'rebuild every footprint';
