//! (E)WKB encoding of tetto's geometries for PostGIS, and decoding of footprints.
