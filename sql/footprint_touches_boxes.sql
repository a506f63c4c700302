-- footprint_touches_boxes: which boxes (tile extents) a footprint's bounding box meets,
-- so that tiles away from every footprint are never read. One index probe per box.
-- $1..$4 xmin, ymin, xmax, ymax float8[] in the CRS $5 (transformed to the database's
-- when it differs), $6 buffer in m added around each box. Returns the 1-based position
-- of each box that meets a footprint, ascending.
SELECT b.i
FROM unnest($1::float8[], $2::float8[], $3::float8[], $4::float8[])
         WITH ORDINALITY AS b(xmin, ymin, xmax, ymax, i),
     LATERAL (SELECT st_expand(st_transform(st_makeenvelope(b.xmin, b.ymin, b.xmax, b.ymax, $5),
                                            (SELECT srid FROM tetto.settings)), $6) AS g) e
WHERE EXISTS (SELECT 1 FROM tetto.footprint f WHERE f.geom && e.g)
ORDER BY b.i
