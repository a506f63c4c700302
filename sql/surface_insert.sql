-- surface_insert: the semantic surfaces of a batch of buildings, one statement.
--
-- $1 bigint[] footprint_id  $2 text[] lod        $3 integer[] face (index in the solid)
-- $4 text[] kind            $5 bytea[] geom (PolygonZ EWKB with SRID)
-- $6 float8[] area (m2)     $7 float8[] slope (degrees)  $8 float8[] azimuth (degrees)
--
-- Returns: nothing
INSERT INTO tetto.surface (footprint_id, lod, face, kind, geom, area, slope, azimuth)
SELECT u.id, u.lod, u.face, u.kind, ST_GeomFromEWKB(u.geom), u.area, u.slope, u.azimuth
FROM unnest($1::bigint[], $2::text[], $3::integer[], $4::text[], $5::bytea[],
            $6::float8[], $7::float8[], $8::float8[])
     AS u(id, lod, face, kind, geom, area, slope, azimuth)
