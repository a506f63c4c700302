-- building_export_filter: the WHERE condition every export shares, put in place of
-- {filter} (over tetto.building b, tetto.footprint f). $1..$4 xmin, ymin, xmax, ymax of a
-- box (all NULL: no box), $5 the box's SRID; {where} is the user's --where expression
-- (default: true). The statements run in READ ONLY transactions.
($1::float8 IS NULL
 OR b.geom && st_transform(st_makeenvelope($1, $2, $3, $4, $5::integer), (SELECT srid FROM tetto.settings)))
AND ({where})
