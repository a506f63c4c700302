-- tetto schema, version 6: job parameters are checked where they enter.
--
-- tetto.job_param_key lists every key a job's parameters may hold, with its type and
-- range: the list `tetto::params::keys()` derives from the Rust types (JobParams,
-- recon::Params), which tests/job_params.rs keeps equal to this table. A later
-- migration that adds a Rust field adds its row here.
--
-- tetto.queue_footprints (and so every tetto.reprocess*) refuses parameters that do
-- not fit, with one line naming the key, before anything is queued; tetto.reprocess(ids)
-- also refuses ids without a footprint. Both raise invalid_parameter_value (22023).

CREATE TABLE tetto.job_param_key (
    path text PRIMARY KEY,
    type text NOT NULL CHECK (type IN ('object', 'string', 'number', 'integer')),
    allowed text[] NOT NULL DEFAULT '{}',
    minimum numeric,
    exclusive_minimum boolean NOT NULL DEFAULT false,
    maximum numeric,
    expected text NOT NULL
);
COMMENT ON TABLE tetto.job_param_key IS 'the keys job parameters may hold (tetto::params::keys), checked by tetto.job_params_check';
COMMENT ON COLUMN tetto.job_param_key.path IS 'dotted path from the top: base_mode, recon.knn';
COMMENT ON COLUMN tetto.job_param_key.allowed IS 'the values a string key allows';
COMMENT ON COLUMN tetto.job_param_key.expected IS 'what the key takes, as refusals say it';

INSERT INTO tetto.job_param_key (path, type, allowed, minimum, exclusive_minimum, maximum, expected) VALUES
    ('base_mode', 'string', ARRAY['terrain','flat-min','flat-percentile'], NULL, false, NULL, 'one of terrain, flat-min, flat-percentile'),
    ('recon', 'object', '{}', NULL, false, NULL, 'an object'),
    ('recon.anchor_m', 'number', '{}', 0, false, NULL, 'a number >= 0'),
    ('recon.flat_roof_quantile', 'number', '{}', 0, false, 1, 'a number from 0 to 1'),
    ('recon.flat_slope_deg', 'number', '{}', 0, false, NULL, 'a number >= 0'),
    ('recon.ilp_max_vars', 'integer', '{}', 0, false, 2147483647, 'a whole number from 0 to 2147483647'),
    ('recon.ilp_time_limit_s', 'number', '{}', 0, true, NULL, 'a number > 0'),
    ('recon.knn', 'integer', '{}', 1, false, 2147483647, 'a whole number from 1 to 2147483647'),
    ('recon.line_min_length_m', 'number', '{}', 0, false, NULL, 'a number >= 0'),
    ('recon.lod13_step_m', 'number', '{}', 0, false, NULL, 'a number >= 0'),
    ('recon.max_lines', 'integer', '{}', 0, false, 2147483647, 'a whole number from 0 to 2147483647'),
    ('recon.max_points', 'integer', '{}', 1, false, 2147483647, 'a whole number from 1 to 2147483647'),
    ('recon.merge_angle_deg', 'number', '{}', 0, false, NULL, 'a number >= 0'),
    ('recon.min_cell_area_m2', 'number', '{}', 0, false, NULL, 'a number >= 0'),
    ('recon.min_height_m', 'number', '{}', 0, false, NULL, 'a number >= 0'),
    ('recon.mip_rel_gap', 'number', '{}', 0, false, NULL, 'a number >= 0'),
    ('recon.open_min_area_m2', 'number', '{}', 0, false, NULL, 'a number >= 0'),
    ('recon.open_min_ground_share', 'number', '{}', 0, false, 1, 'a number from 0 to 1'),
    ('recon.open_min_points', 'integer', '{}', 0, false, 2147483647, 'a whole number from 0 to 2147483647'),
    ('recon.open_min_width_m', 'number', '{}', 0, false, NULL, 'a number >= 0'),
    ('recon.plane_epsilon_m', 'number', '{}', 0, true, NULL, 'a number > 0'),
    ('recon.plane_min_area_m2', 'number', '{}', 0, false, NULL, 'a number >= 0'),
    ('recon.plane_min_points', 'integer', '{}', 0, false, 2147483647, 'a whole number from 0 to 2147483647'),
    ('recon.plane_normal_angle_deg', 'number', '{}', 0, true, NULL, 'a number > 0'),
    ('recon.residual_cap_m', 'number', '{}', 0, true, NULL, 'a number > 0'),
    ('recon.roof_preference', 'number', '{}', 0, false, NULL, 'a number >= 0'),
    ('recon.smoothness', 'number', '{}', 0, false, NULL, 'a number >= 0'),
    ('recon.snap_angle_deg', 'number', '{}', 0, false, NULL, 'a number >= 0'),
    ('recon.step_min_m', 'number', '{}', 0, false, NULL, 'a number >= 0'),
    ('recon.thin_above_density', 'number', '{}', 0, true, NULL, 'a number > 0');

-- Raises invalid_parameter_value naming the first key (in byte order, depth first) that
-- is unknown or whose value does not fit; `prefix` is the path of `params` itself.
CREATE FUNCTION tetto.job_params_check(params jsonb, prefix text DEFAULT '')
RETURNS void
LANGUAGE plpgsql STABLE AS $$
DECLARE
    key_name text;
    key_value jsonb;
    key_path text;
    k tetto.job_param_key;
    x numeric;
    fits boolean;
BEGIN
    IF jsonb_typeof(params) IS DISTINCT FROM 'object' THEN
        RAISE EXCEPTION USING ERRCODE = 'invalid_parameter_value',
            MESSAGE = format('job parameters: %smust be an object, got %s',
                             CASE WHEN prefix = '' THEN '' ELSE prefix || ' ' END,
                             coalesce(params::text, 'null'));
    END IF;
    FOR key_name, key_value IN
        SELECT e.key, e.value FROM jsonb_each(params) e ORDER BY e.key COLLATE "C"
    LOOP
        key_path := CASE WHEN prefix = '' THEN key_name ELSE prefix || '.' || key_name END;
        SELECT * INTO k FROM tetto.job_param_key j WHERE j.path = key_path;
        IF NOT FOUND THEN
            RAISE EXCEPTION USING ERRCODE = 'invalid_parameter_value',
                MESSAGE = format('job parameters: unknown key %s (allowed: %s)',
                    to_jsonb(key_path)::text,
                    (SELECT string_agg(substring(j.path FROM '[^.]*$'), ', ' ORDER BY j.path COLLATE "C")
                     FROM tetto.job_param_key j
                     WHERE coalesce(substring(j.path FROM '^(.*)\.[^.]*$'), '') = prefix));
        END IF;
        IF k.type = 'object' THEN
            PERFORM tetto.job_params_check(key_value, key_path);
            CONTINUE;
        END IF;
        IF k.type = 'string' THEN
            fits := jsonb_typeof(key_value) = 'string' AND (key_value #>> '{}') = ANY (k.allowed);
        ELSE
            fits := jsonb_typeof(key_value) = 'number';
            IF fits THEN
                x := key_value::numeric;
                fits := abs(x) <= 1.7976931348623157e308
                    AND (k.type <> 'integer' OR key_value::text ~ '^-?[0-9]+$')
                    AND (k.minimum IS NULL OR x > k.minimum OR (x = k.minimum AND NOT k.exclusive_minimum))
                    AND (k.maximum IS NULL OR x <= k.maximum);
            END IF;
        END IF;
        IF NOT fits THEN
            RAISE EXCEPTION USING ERRCODE = 'invalid_parameter_value',
                MESSAGE = format('job parameters: %s must be %s, got %s', key_path, k.expected, key_value::text);
        END IF;
    END LOOP;
END
$$;
COMMENT ON FUNCTION tetto.job_params_check(jsonb, text) IS 'refuse job parameters with an unknown key or a value that does not fit tetto.job_param_key';

-- As in V2, with the parameters checked first (NULL keeps each job's own).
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

-- Ids without a footprint refuse the whole call (V2 skipped them silently).
CREATE OR REPLACE FUNCTION tetto.reprocess(ids bigint[], new_params jsonb DEFAULT NULL)
RETURNS integer
LANGUAGE plpgsql AS $$
DECLARE
    missing bigint[];
BEGIN
    IF new_params IS NOT NULL THEN
        PERFORM tetto.job_params_check(new_params);
    END IF;
    SELECT array_agg(DISTINCT t.id ORDER BY t.id) INTO missing
    FROM unnest(ids) AS t(id)
    WHERE t.id IS NOT NULL AND NOT EXISTS (SELECT 1 FROM tetto.footprint f WHERE f.id = t.id);
    IF missing IS NOT NULL THEN
        RAISE EXCEPTION USING ERRCODE = 'invalid_parameter_value',
            MESSAGE = format('no footprint with id %s%s; nothing queued',
                array_to_string(missing[1:10], ', '),
                CASE WHEN cardinality(missing) > 10
                     THEN format(' (and %s more)', cardinality(missing) - 10) ELSE '' END);
    END IF;
    RETURN tetto.queue_footprints(ARRAY(SELECT DISTINCT t.id FROM unnest(ids) AS t(id) WHERE t.id IS NOT NULL), new_params);
END
$$;
COMMENT ON FUNCTION tetto.reprocess(bigint[], jsonb) IS 'rebuild these footprints (all must exist)';
