-- footprint_stage_copy: bulk load of a footprint file into footprint_stage (binary COPY).
COPY footprint_stage (idx, ref, wkb, attrs) FROM STDIN BINARY
