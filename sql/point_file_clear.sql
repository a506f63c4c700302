-- point_file_clear: forget the points an earlier import of this file stored.
-- $1 file id.
DELETE FROM tetto.footprint_points WHERE file_id = $1
