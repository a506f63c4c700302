//! File formats: LAS/LAZ, footprint files (GeoJSON, GeoPackage), GeoTIFF, CityJSON, OBJ and
//! 3D Tiles writers, the HTML run report. Readers stream and report errors naming the file and the record.

pub mod cityjson;
pub mod footprints;
pub mod geotiff;
pub mod las;
pub mod obj;
pub mod pgraster;
pub mod qgis_project;
pub mod report;
pub mod tiles3d;
