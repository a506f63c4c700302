-- Column comments QGIS shows in the attribute form, for a column V1 left undocumented.
COMMENT ON COLUMN tetto.building.dtm_filled IS 'DTM cells under the footprint (within one cell) that had no data and were filled, from ground points or neighbours';
