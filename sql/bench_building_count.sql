-- bench_building_count: buildings stored, for a bench's progress after its reset
-- cleared them (far fewer rows to count than the done jobs). No parameters.
-- Returns stored bigint.
SELECT count(*) AS stored FROM tetto.building
