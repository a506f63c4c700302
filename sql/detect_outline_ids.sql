-- detect_outline_ids: ids for the outlines of a detection, drawn before they are
-- inserted so that the changes can name them. $1 integer: how many.
SELECT nextval(pg_get_serial_sequence('tetto.footprint_detected', 'id')) AS id
FROM generate_series(1, $1::integer)
