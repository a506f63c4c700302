-- tetto schema, version 12: points that stay in their files (`import points
-- --points-mode reference`).
--
-- A national cloud is far larger than the database should be (14 bytes a point: 10 M
-- buildings x 1,000 points = 140 GB). In reference mode an import still reads every
-- point once, to find which footprints it belongs to, but stores only, per footprint and
-- file, how many points there are, their bounding box and which of the file's chunks
-- hold them. A worker reads those chunks from the file itself, which must be at its
-- recorded path, size and modification time on every worker (a shared filesystem).
--
-- Chunks are the LAZ chunk table's for compressed files; for uncompressed LAS they are
-- runs of `chunk_points` points from the start of the point data.
ALTER TABLE tetto.point_file
    ADD COLUMN points_mode text NOT NULL DEFAULT 'stored'
        CONSTRAINT point_file_points_mode_check CHECK (points_mode IN ('stored', 'reference')),
    ADD COLUMN chunk_points integer CONSTRAINT point_file_chunk_points_check CHECK (chunk_points > 0);
COMMENT ON COLUMN tetto.point_file.points_mode IS 'stored: points in tetto.footprint_points; reference: points left in the file, tetto.footprint_point_ref says where';
COMMENT ON COLUMN tetto.point_file.chunk_points IS 'reference mode, uncompressed LAS: points per chunk of tetto.footprint_point_ref.chunks (NULL: the LAZ chunk table)';

CREATE TABLE tetto.footprint_point_ref (
    footprint_id bigint NOT NULL REFERENCES tetto.footprint (id) ON DELETE CASCADE,
    file_id      integer NOT NULL REFERENCES tetto.point_file (id) ON DELETE CASCADE,
    npoints      integer NOT NULL CHECK (npoints > 0),
    min_x        double precision NOT NULL,
    min_y        double precision NOT NULL,
    min_z        double precision NOT NULL,
    max_x        double precision NOT NULL,
    max_y        double precision NOT NULL,
    max_z        double precision NOT NULL,
    chunks       integer[] NOT NULL CHECK (cardinality(chunks) > 0),
    PRIMARY KEY (footprint_id, file_id)
);
CREATE INDEX footprint_point_ref_file_idx ON tetto.footprint_point_ref (file_id);
COMMENT ON TABLE tetto.footprint_point_ref IS 'LiDAR points per footprint left in their file: count, bounding box and the file chunks that hold them (see migration V12)';
COMMENT ON COLUMN tetto.footprint_point_ref.chunks IS 'indexes of the file''s chunks holding the footprint''s points, ascending';

-- Footprints whose referenced points come or go are rebuilt, as for stored points.
CREATE TRIGGER point_ref_queue_inserted AFTER INSERT ON tetto.footprint_point_ref
    REFERENCING NEW TABLE AS new_rows
    FOR EACH STATEMENT EXECUTE FUNCTION tetto.points_queue_inserted();
CREATE TRIGGER point_ref_queue_deleted AFTER DELETE ON tetto.footprint_point_ref
    REFERENCING OLD TABLE AS old_rows
    FOR EACH STATEMENT EXECUTE FUNCTION tetto.points_queue_deleted();
