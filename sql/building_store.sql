-- building_store: complete jobs and write their models, in ONE statement (so one
-- transaction and one round trip), for leases still held only.
--
-- `done` marks the jobs done where state = 'running' and the lease token is the one the
-- result was computed under; everything else joins `done`, so a finish whose token is
-- no longer current writes nothing. A rebuilt building replaces its row and its faces
-- (faces beyond the new count, or of another LoD, are deleted): results are
-- idempotent. The row locks taken by `done` make a concurrent requeue wait for this
-- commit and then supersede it. Geometries arrive as EWKB with their SRID; `ref` is
-- taken from the footprint as it is now.
--
-- Buildings, one element each:
-- $1 bigint[] footprint_id   $2 text[] lod           $3 bytea[] geom (best LoD)
-- $4 bytea[] geom_lod12      $5 bytea[] geom_lod13   $6 bytea[] geom_lod22
-- $7 text[] lod_reason       $8 text[] roof_type     $9 integer[] roof_planes
-- $10 float8[] ground_height $11 text[] ground_source $12 text[] base_mode
-- $13 integer[] dtm_filled   $14 float8[] h_min      $15 float8[] h_50p
-- $16 float8[] h_70p         $17 float8[] h_max      $18 float8[] volume
-- $19 float8[] roof_area     $20 float8[] rmse       $21 integer[] point_count
-- $22 float8[] point_density $23 boolean[] valid
-- $24 text[] val3dity_codes, each an array literal such as '{203,302}'
-- $25 text[] params_hash     $26 text[] tetto_version $27 float8[] elapsed_ms
-- $28 bigint[] lease_token (the lease the result was computed under)
-- $29 float8[] open_area (m2 of footprint the solid leaves open)
-- Faces of the best solid, one element each:
-- $30 bigint[] footprint_id  $31 bigint[] lease_token $32 integer[] face (index)
-- $33 text[] kind            $34 bytea[] geom (PolygonZ EWKB)
-- $35 float8[] area (m2)     $36 float8[] slope (deg) $37 float8[] azimuth (deg)
-- Buildings again (added with schema V7, after the faces to keep their numbers):
-- $38 jsonb[] density_params (the density-scaled thresholds used)
--
-- Returns: footprint_id bigint, token bigint (the buildings stored, their jobs done)
WITH input AS (
    SELECT *
    FROM unnest($1::bigint[], $2::text[], $3::bytea[], $4::bytea[], $5::bytea[], $6::bytea[],
                $7::text[], $8::text[], $9::integer[], $10::float8[], $11::text[], $12::text[],
                $13::integer[], $14::float8[], $15::float8[], $16::float8[], $17::float8[],
                $18::float8[], $19::float8[], $20::float8[], $21::integer[], $22::float8[],
                $23::boolean[], $24::text[], $25::text[], $26::text[], $27::float8[],
                $28::bigint[], $29::float8[], $38::jsonb[])
         AS u(id, lod, geom, g12, g13, g22, lod_reason, roof_type, roof_planes,
              ground_height, ground_source, base_mode, dtm_filled, h_min, h_50p, h_70p,
              h_max, volume, roof_area, rmse, point_count, point_density, valid, codes,
              params_hash, tetto_version, elapsed_ms, token, open_area, density_params)
),
-- Jobs are locked in footprint_id order, as every statement that waits for job rows
-- does (schema V11): two orders could deadlock with a reprocess sweeping the table.
locked AS MATERIALIZED (
    SELECT j.footprint_id
    FROM tetto.job j
    WHERE j.footprint_id = ANY ($1::bigint[])
    ORDER BY j.footprint_id
    FOR NO KEY UPDATE
),
done AS (
    UPDATE tetto.job j
    SET state = 'done',
        finishes = j.finishes + 1,
        finished_at = now(),
        last_error = NULL,
        lease_owner = NULL,
        lease_until = NULL,
        lease_token = NULL,
        updated_at = now()
    FROM input u
    JOIN locked l ON l.footprint_id = u.id
    WHERE j.footprint_id = u.id
      AND j.state = 'running'
      AND j.lease_token = u.token
    RETURNING j.footprint_id, u.token
),
stored AS (
    INSERT INTO tetto.building AS b (
        footprint_id, ref, lod, geom, geom_lod12, geom_lod13, geom_lod22, lod_reason,
        roof_type, roof_planes, ground_height, ground_source, base_mode, dtm_filled,
        h_min, h_50p, h_70p, h_max, volume, roof_area, rmse, point_count, point_density,
        valid, val3dity_codes, params_hash, tetto_version, elapsed_ms, lease_token, updated_at,
        open_area, density_params)
    SELECT u.id, f.ref, u.lod, ST_GeomFromEWKB(u.geom), ST_GeomFromEWKB(u.g12),
           ST_GeomFromEWKB(u.g13), ST_GeomFromEWKB(u.g22), u.lod_reason, u.roof_type,
           u.roof_planes, u.ground_height, u.ground_source, u.base_mode, u.dtm_filled,
           u.h_min, u.h_50p, u.h_70p, u.h_max, u.volume, u.roof_area, u.rmse,
           u.point_count, u.point_density, u.valid, u.codes::integer[], u.params_hash,
           u.tetto_version, u.elapsed_ms, u.token, now(), u.open_area, u.density_params
    FROM input u
    JOIN done d ON d.footprint_id = u.id AND d.token = u.token
    JOIN tetto.footprint f ON f.id = u.id
    ON CONFLICT (footprint_id) DO UPDATE SET
        ref = EXCLUDED.ref, lod = EXCLUDED.lod, geom = EXCLUDED.geom,
        geom_lod12 = EXCLUDED.geom_lod12, geom_lod13 = EXCLUDED.geom_lod13,
        geom_lod22 = EXCLUDED.geom_lod22, lod_reason = EXCLUDED.lod_reason,
        roof_type = EXCLUDED.roof_type, roof_planes = EXCLUDED.roof_planes,
        ground_height = EXCLUDED.ground_height, ground_source = EXCLUDED.ground_source,
        base_mode = EXCLUDED.base_mode, dtm_filled = EXCLUDED.dtm_filled,
        h_min = EXCLUDED.h_min, h_50p = EXCLUDED.h_50p, h_70p = EXCLUDED.h_70p,
        h_max = EXCLUDED.h_max, volume = EXCLUDED.volume, roof_area = EXCLUDED.roof_area,
        rmse = EXCLUDED.rmse, point_count = EXCLUDED.point_count,
        point_density = EXCLUDED.point_density, valid = EXCLUDED.valid,
        val3dity_codes = EXCLUDED.val3dity_codes, params_hash = EXCLUDED.params_hash,
        tetto_version = EXCLUDED.tetto_version, elapsed_ms = EXCLUDED.elapsed_ms,
        lease_token = EXCLUDED.lease_token, updated_at = EXCLUDED.updated_at,
        open_area = EXCLUDED.open_area, density_params = EXCLUDED.density_params
    RETURNING b.footprint_id
),
faces AS (
    SELECT n.*, u.lod
    FROM unnest($30::bigint[], $31::bigint[], $32::integer[], $33::text[], $34::bytea[],
                $35::float8[], $36::float8[], $37::float8[])
         AS n(id, token, face, kind, geom, area, slope, azimuth)
    JOIN done d ON d.footprint_id = n.id AND d.token = n.token
    JOIN input u ON u.id = n.id AND u.token = n.token
),
-- All sub-statements see one snapshot, so this DELETE never sees the faces written
-- below; it removes the old faces that no new face replaces.
stale_faces AS (
    DELETE FROM tetto.surface s
    USING done d
    WHERE s.footprint_id = d.footprint_id
      AND NOT EXISTS (SELECT 1 FROM faces n
                      WHERE n.id = s.footprint_id AND n.lod = s.lod AND n.face = s.face)
),
new_faces AS (
    INSERT INTO tetto.surface AS s (footprint_id, lod, face, kind, geom, area, slope, azimuth)
    SELECT n.id, n.lod, n.face, n.kind, ST_GeomFromEWKB(n.geom), n.area, n.slope, n.azimuth
    FROM faces n
    ON CONFLICT (footprint_id, lod, face) DO UPDATE SET
        kind = EXCLUDED.kind, geom = EXCLUDED.geom, area = EXCLUDED.area,
        slope = EXCLUDED.slope, azimuth = EXCLUDED.azimuth
)
SELECT footprint_id, token FROM done
