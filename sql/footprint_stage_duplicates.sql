-- footprint_stage_duplicates: refs that occur more than once in the file.
-- Returns ref, the feature indexes (first five duplicates).
SELECT ref, array_agg(idx ORDER BY idx) AS idxs
FROM footprint_stage
GROUP BY ref
HAVING count(*) > 1
ORDER BY min(idx)
LIMIT 5
