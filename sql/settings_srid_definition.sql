-- settings_srid_definition: the database's SRID and its definition, for clients such
-- as the QGIS project. No parameters.
-- Returns srid, auth_name, auth_srid, proj4, wkt (empty strings and the SRID itself
-- when spatial_ref_sys lacks it), known (whether spatial_ref_sys has it).
SELECT s.srid,
       coalesce(r.auth_name, 'EPSG') AS auth_name,
       coalesce(r.auth_srid, s.srid) AS auth_srid,
       coalesce(r.proj4text, '') AS proj4,
       coalesce(r.srtext, '') AS wkt,
       r.srid IS NOT NULL AS known
FROM tetto.settings s LEFT JOIN spatial_ref_sys r ON r.srid = s.srid
