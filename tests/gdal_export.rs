//! GDAL reads the results as other GIS tools will: `ogrinfo` sees tetto.building as 3D
//! multipolygons, one per footprint, and `ogr2ogr` exports it to GeoPackage, FlatGeobuf
//! and a multipatch Shapefile with every feature, with the commands docs/VIEWING.md
//! gives.
//!
//! tetto.building has one geometry column per LoD, so GDAL names its layers
//! `tetto.building(geom)`, `tetto.building(geom_lod22)`, ...; `val3dity_codes` is an
//! integer list, which FlatGeobuf and Shapefile cannot hold (`-mapFieldType
//! IntegerList=String`).
//!
//! Needs `ogrinfo` and `ogr2ogr` (Debian `gdal-bin`, installed by scripts/deps.sh).
//! Without them the tests say so and pass, except under `CI=true` where they fail.

mod common;
#[path = "qgis_fixture.rs"]
mod fixture;

use std::path::Path;
use std::process::Command;

use common::{output_text, TestDb};
use tokio_postgres::config::Host;

const SRID: i32 = 28992;

fn gdal_available() -> bool {
    let ok = ["ogrinfo", "ogr2ogr"].iter().all(|tool| {
        Command::new(tool)
            .arg("--version")
            .output()
            .map(|o| o.status.success())
            .unwrap_or(false)
    });
    if !ok {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "GDAL is missing (ogrinfo/ogr2ogr): run scripts/deps.sh"
        );
        eprintln!("skipping: GDAL is missing (ogrinfo/ogr2ogr)");
    }
    ok
}

async fn street_db() -> (TestDb, Vec<fixture::Building>) {
    let db = TestDb::migrated(SRID).await;
    let street = fixture::street();
    db.connect()
        .await
        .batch_execute(&fixture::insert_sql(&street, SRID))
        .await
        .expect("inserting the fixture buildings");
    (db, street)
}

/// The GDAL PostgreSQL data source of a test database, as the docs tell users to write
/// it.
fn pg_source(db: &TestDb) -> String {
    let c = db.target.config();
    let host = match c.get_hosts().first() {
        Some(Host::Tcp(h)) => h.clone(),
        #[cfg(unix)]
        Some(Host::Unix(p)) => p.display().to_string(),
        None => "localhost".to_string(),
    };
    format!(
        "PG:host={host} port={} dbname={} user={}",
        c.get_ports().first().copied().unwrap_or(5432),
        db.name,
        c.get_user().unwrap_or("postgres")
    )
}

fn run(cmd: &mut Command) -> String {
    let out = cmd.output().expect("running a GDAL tool");
    assert!(out.status.success(), "{cmd:?}: {}", output_text(&out));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// `ogrinfo -so` of one layer: (geometry type, feature count).
fn summary(source: &str, layer: &str) -> (String, usize) {
    let text = run(Command::new("ogrinfo").args(["-ro", "-so", source, layer]));
    let field = |name: &str| {
        text.lines()
            .find_map(|l| l.strip_prefix(name))
            .map(|v| v.trim().to_string())
            .unwrap_or_else(|| panic!("ogrinfo gave no {name:?} for {layer}:\n{text}"))
    };
    let count = field("Feature Count:")
        .parse()
        .unwrap_or_else(|e| panic!("ogrinfo feature count of {layer}: {e}\n{text}"));
    (field("Geometry:"), count)
}

/// `ogr2ogr -f DRIVER OUT PG:... tetto.building(geom) -nln building EXTRA...`
fn export(source: &str, driver: &str, out: &Path, extra: &[&str]) {
    run(Command::new("ogr2ogr")
        .args(["-f", driver])
        .arg(out)
        .arg(source)
        .args([BUILDING, "-nln", "building"])
        .args(extra));
}

/// The building layer with its best-LoD geometry.
const BUILDING: &str = "tetto.building(geom)";

#[tokio::test(flavor = "multi_thread")]
async fn ogrinfo_sees_buildings_as_3d_multipolygons_one_per_footprint() {
    if !gdal_available() {
        return;
    }
    let (db, street) = street_db().await;
    let source = pg_source(&db);
    assert_eq!(
        summary(&source, BUILDING),
        ("3D Multi Polygon".to_string(), street.len())
    );
    let (roofs, walls, grounds) = fixture::face_counts(&street);
    assert_eq!(
        summary(&source, "tetto.surface"),
        ("3D Polygon".to_string(), roofs + walls + grounds)
    );
    assert_eq!(
        summary(&source, "tetto.roof_solar"),
        ("3D Polygon".to_string(), roofs)
    );
    // Attributes come along under their own names.
    let text = run(Command::new("ogrinfo").args(["-ro", "-so", &source, BUILDING]));
    for field in ["ref: String", "roof_type: String", "h_70p: Real", "valid:"] {
        assert!(text.contains(field), "no {field:?} in\n{text}");
    }
}

#[tokio::test(flavor = "multi_thread")]
async fn ogr2ogr_exports_buildings_to_geopackage_flatgeobuf_and_multipatch_shapefile() {
    if !gdal_available() {
        return;
    }
    let (db, street) = street_db().await;
    let source = pg_source(&db);
    let dir = tempfile::tempdir().expect("tempdir");
    let n = street.len();

    let gpkg = dir.path().join("buildings.gpkg");
    export(&source, "GPKG", &gpkg, &[]);
    assert_eq!(
        summary(&gpkg.to_string_lossy(), "building"),
        ("3D Multi Polygon".to_string(), n)
    );

    let fgb = dir.path().join("buildings.fgb");
    export(
        &source,
        "FlatGeobuf",
        &fgb,
        &["-mapFieldType", "IntegerList=String"],
    );
    assert_eq!(
        summary(&fgb.to_string_lossy(), "building"),
        ("3D Multi Polygon".to_string(), n)
    );

    let shp = dir.path().join("buildings.shp");
    export(
        &source,
        "ESRI Shapefile",
        &shp,
        &[
            "-lco",
            "SHPT=MULTIPATCH",
            "-mapFieldType",
            "IntegerList=String,DateTime=String",
        ],
    );
    let shp_s = shp.to_string_lossy();
    let (_, count) = summary(&shp_s, "buildings");
    assert_eq!(count, n);
    // The header says multipatch (shape type 31 at byte 32, little endian) and the
    // patches read back as 3D multipolygons.
    let header = std::fs::read(&shp).expect("reading the shapefile");
    assert_eq!(header.get(32..36), Some(&31i32.to_le_bytes()[..]));
    let feature = run(Command::new("ogrinfo").args(["-ro", "-fid", "0", &shp_s, "buildings"]));
    assert!(
        feature.contains("MULTIPOLYGON Z ((("),
        "multipatch feature 0 read back as\n{feature}"
    );
    assert!(feature.contains("ref (String) = G1"), "{feature}");
}
