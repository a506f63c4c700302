-- dtm_clear_file: remove the tiles an earlier import of this file stored. $1 filename.
DELETE FROM tetto.dtm WHERE filename = $1
