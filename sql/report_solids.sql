-- report_solids: the best solid (geom) of the buildings $1, as WKB.
SELECT footprint_id, st_asbinary(geom) FROM tetto.building WHERE footprint_id = ANY($1)
