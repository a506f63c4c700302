-- footprint_points_copy: bulk load of packed point chunks (binary COPY).
COPY tetto.footprint_points (footprint_id, file_id, chunk, npoints, ox, oy, oz, data) FROM STDIN BINARY
