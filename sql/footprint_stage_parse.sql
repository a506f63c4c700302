-- footprint_stage_parse: decode the staged WKB in the file's CRS and bring it to the
-- database's. $1 file SRID, $2 database SRID.
UPDATE footprint_stage
SET geom = st_multi(st_transform(st_setsrid(st_geomfromwkb(wkb), $1::integer), $2::integer))
