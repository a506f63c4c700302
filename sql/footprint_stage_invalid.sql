-- footprint_stage_invalid: staged footprints PostGIS considers invalid, with the reason.
-- Returns idx, ref, reason, in file order.
SELECT idx, ref, reason FROM (
    SELECT idx, ref,
           CASE WHEN st_isempty(geom) THEN 'empty geometry'
                WHEN NOT st_isvalid(geom) THEN st_isvalidreason(geom)
                WHEN st_area(geom) <= 0 THEN 'zero area'
           END AS reason
    FROM footprint_stage
) s
WHERE reason IS NOT NULL
ORDER BY idx
