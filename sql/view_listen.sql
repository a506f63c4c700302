-- view_listen: the viewer's tile cache is dropped when the workers store results
-- (they NOTIFY qgis after every stored batch, sql/building_notify_stored.sql).
LISTEN qgis
