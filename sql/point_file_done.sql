-- point_file_done: which of these files are already imported as they are now: same
-- canonical path, size, modification time, footprint buffer and points mode. For each, the
-- footprints added or changed since, within its extent (+ buffer): those got none of
-- its points.
-- $1 paths text[], $2 sizes bigint[], $3 modification times in microseconds since 1970
-- bigint[], $4 buffer in m, $5 points mode. Returns path, changed (bigint).
SELECT t.path,
       (SELECT count(*) FROM tetto.footprint f
         WHERE f.geom && st_expand(p.extent, $4) AND f.updated_at > p.imported_at) AS changed
FROM unnest($1::text[], $2::bigint[], $3::bigint[]) AS t(path, size_bytes, mtime_us)
JOIN tetto.point_file p
  ON p.path = t.path
 AND p.size_bytes = t.size_bytes
 AND p.mtime = timestamptz 'epoch' + t.mtime_us * interval '1 microsecond'
 AND p.buffer_m = $4
 AND p.points_mode = $5
ORDER BY t.path
