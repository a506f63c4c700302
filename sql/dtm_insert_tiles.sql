-- dtm_insert_tiles: store tiles given as PostGIS raster WKB. $1 bytea[] tiles,
-- $2 filename. The triggers of migration V2 queue the footprints under them.
INSERT INTO tetto.dtm (rast, filename)
SELECT st_rastfromwkb(t), $2 FROM unnest($1::bytea[]) AS t
