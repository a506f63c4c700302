-- surface_delete: remove the surfaces of buildings about to be rewritten.
--
-- $1 bigint[]  footprint ids
--
-- Returns: nothing
DELETE FROM tetto.surface WHERE footprint_id = ANY ($1)
