-- grant_reader: read-only access for GIS users (QGIS, ogr2ogr): every table and view of
-- the schema. {role} is replaced by a checked, quoted role name.
GRANT USAGE ON SCHEMA tetto TO {role};
GRANT SELECT ON ALL TABLES IN SCHEMA tetto TO {role};
