-- tetto schema, version 8: what a resumed point import compares.
--
-- A directory or tile-index import skips a file it already imported: same canonical
-- path, size and modification time, and the same footprint buffer (the buffer decides
-- which points were kept). Rows stored before this migration have NULL here, so their
-- files are imported once more.
ALTER TABLE tetto.point_file ADD COLUMN mtime timestamptz, ADD COLUMN buffer_m double precision;
COMMENT ON COLUMN tetto.point_file.mtime IS 'modification time of the file when it was imported (to the microsecond)';
COMMENT ON COLUMN tetto.point_file.buffer_m IS 'distance around footprints within which points were kept, m';
