-- detect_footprint_ids: the ids of footprints by ref. $1 text[] refs.
-- Returns ref, id.
SELECT ref, id FROM tetto.footprint WHERE ref = ANY($1::text[])
