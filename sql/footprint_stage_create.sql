-- footprint_stage_create: the temporary table a footprint file is copied into before it
-- is checked and merged, dropped at commit. No parameters.
CREATE TEMP TABLE footprint_stage (
    idx   integer NOT NULL,
    ref   text NOT NULL,
    wkb   bytea NOT NULL,
    attrs jsonb NOT NULL,
    geom  geometry
) ON COMMIT DROP
