-- point_file_finish: record how many points were kept and the file's extent.
-- $1 file id, $2 points kept, $3..$6 xmin, ymin, xmax, ymax.
UPDATE tetto.point_file
SET points_kept = $2,
    extent = st_makeenvelope($3, $4, $5, $6, (SELECT srid FROM tetto.settings))
WHERE id = $1
