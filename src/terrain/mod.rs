//! Terrain: DTM grids with bilinear sampling, footprint x grid crossings, ground from points.
