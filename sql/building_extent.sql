-- building_extent: the extent of tetto.building: the planner's estimate when the table has
-- been analysed (instant on millions of rows), else the exact extent (a full scan,
-- which only an unanalysed, hence new or small, table gets). No parameters.
-- Returns xmin, ymin, xmax, ymax; no row when the table is empty.
SELECT ST_XMin(e) AS xmin, ST_YMin(e) AS ymin, ST_XMax(e) AS xmax, ST_YMax(e) AS ymax
FROM (SELECT coalesce(ST_EstimatedExtent('tetto', 'building', 'geom'),
                      (SELECT ST_Extent(geom) FROM tetto.building)) AS e) x
WHERE e IS NOT NULL
