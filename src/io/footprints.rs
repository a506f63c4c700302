//! footprints
