-- footprint_point_ref_copy: bulk load of where each footprint's points are in a file
-- imported by reference (binary COPY; see migration V12).
COPY tetto.footprint_point_ref (footprint_id, file_id, npoints, min_x, min_y, min_z, max_x, max_y, max_z, chunks) FROM STDIN BINARY
