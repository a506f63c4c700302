-- point_file_clear_refs: forget where an earlier import by reference found this file's
-- points.
-- $1 file id.
DELETE FROM tetto.footprint_point_ref WHERE file_id = $1
