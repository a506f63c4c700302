-- building_summary: what the results hold, for `tetto demo` and reports. No parameters.
-- Returns footprints, buildings, per LoD counts, valid count, failed jobs, RMSE median
-- and p90 (m), and the roof types compared with a `roof_type` footprint attribute
-- where the source has one (synthetic towns do): compared, equal.
SELECT
    (SELECT count(*) FROM tetto.footprint) AS footprints,
    count(b.*) AS buildings,
    count(*) FILTER (WHERE b.lod = '2.2') AS lod22,
    count(*) FILTER (WHERE b.lod = '1.3') AS lod13,
    count(*) FILTER (WHERE b.lod = '1.2') AS lod12,
    count(*) FILTER (WHERE b.valid) AS valid,
    (SELECT count(*) FROM tetto.job WHERE state = 'failed') AS failed,
    percentile_cont(0.5) WITHIN GROUP (ORDER BY b.rmse) AS rmse_p50,
    percentile_cont(0.9) WITHIN GROUP (ORDER BY b.rmse) AS rmse_p90,
    count(*) FILTER (WHERE f.attrs ? 'roof_type') AS typed,
    count(*) FILTER (WHERE b.roof_type = f.attrs ->> 'roof_type') AS typed_right
FROM tetto.building b
JOIN tetto.footprint f ON f.id = b.footprint_id
