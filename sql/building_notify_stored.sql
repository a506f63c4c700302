-- building_notify_stored: tell QGIS layers with "refresh on notification" that
-- buildings were stored (the project tetto qgis-project writes listens on it).
NOTIFY qgis
