-- footprint_stage_drop: remove the given staged footprints. $1 feature indexes.
DELETE FROM footprint_stage WHERE idx = ANY ($1)
