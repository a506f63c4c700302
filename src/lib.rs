//! tetto reconstructs LoD2.2 building solids from footprints, airborne LiDAR and a
//! terrain model kept in PostGIS, and writes them back for GIS clients.
//!
//! # Layout
//!
//! - [`geom`]: shared geometry types (LiDAR points, faces, solids), the result model
//!   (face attributes, buildings as exported), predicates, validation with val3dity's
//!   error numbers and (E)WKB encoding.
//! - [`recon`]: pure reconstruction, plain data in, solid out; no I/O, no async.
//! - [`detect`]: pure footprint detection from classified points (regions, traced and
//!   regularised outlines, confidence) and its scores against a reference.
//! - [`terrain`]: DTM sampling, footprint x grid intersection, bases on the terrain,
//!   ground from points.
//! - [`io`]: file formats (LAS/LAZ, GeoJSON/GeoPackage footprints, GeoTIFF,
//!   CityJSON and OBJ writers).
//! - [`error`]: errors as one line of text, every cause included.
//! - [`params`]: the job parameters ([`params::JobParams`]), their keys and the one-line
//!   refusals of bad ones.
//! - [`db`]: tokio-postgres: connection, migrations, the job queue, loading inputs and
//!   storing models. The only module that knows SQL (its statements are in `sql/`).
//! - [`import`]: footprint, point and DTM files into the database, with typed configs;
//!   reads with `io`, writes with `db`.
//! - [`synth`]: synthetic towns with exact truth (footprints, LiDAR, DTM) for the demo,
//!   the benches and the acceptance tests.
//! - [`worker`]: the claim -> reconstruct -> store loop, leases, heartbeats, shutdown.
//! - [`cli`]: one file per subcommand, turning flags into configuration.
//! - `testing` (hidden): what a test needs from outside the repository (tools, shared
//!   data) and the one policy for when it is missing: fail, or skip and say so.
//!
//! Dependencies point one way: `cli -> worker/import -> db/io/synth -> params ->
//! recon/terrain -> geom`.

pub mod cli;
pub mod db;
pub mod detect;
pub mod error;
pub mod geom;
pub mod import;
pub mod io;
pub mod params;
pub mod recon;
pub mod synth;
pub mod terrain;
#[doc(hidden)]
pub mod testing;
pub mod worker;
