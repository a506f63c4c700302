-- spatial_ref_sys_has: whether PostGIS knows an SRID.
-- $1 integer  the SRID
-- Returns known boolean.
SELECT EXISTS (SELECT 1 FROM spatial_ref_sys WHERE srid = $1) AS known
