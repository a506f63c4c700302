//! GDAL reads the results as other GIS tools will: `ogrinfo` sees tetto.building as 3D
//! multipolygons, one per footprint, and `ogr2ogr` exports it to GeoPackage, FlatGeobuf
//! and a multipatch Shapefile with every feature, with the commands docs/VIEWING.md
//! gives. Twice: on the tables `tetto work` wrote for the demo town (types, counts
//! against the database, CRS, fields, a GeoPackage export), and on a hand-made street
//! (tests/qgis_fixture.rs) whose faces are known exactly.
//!
//! tetto.building has one geometry column per LoD, so GDAL names its layers
//! `tetto.building(geom)`, `tetto.building(geom_lod22)`, ...; `val3dity_codes` is an
//! integer list, which FlatGeobuf and Shapefile cannot hold (`-mapFieldType
//! IntegerList=String`).
//!
//! Needs `ogrinfo` and `ogr2ogr` (Debian `gdal-bin`, installed by `scripts/deps.sh
//! --test`): without them the tests fail, or with `TETTO_ALLOW_SKIP=1` skip and are
//! listed at the end of `make test` (`tetto::testing`).

mod common;
#[path = "qgis_fixture.rs"]
mod fixture;

use std::path::Path;
use std::process::Command;

use common::{host_of, output_text, TestDb};

const SRID: i32 = 28992;

/// Whether ogrinfo and ogr2ogr are there; missing, they fail the test unless skips are
/// allowed (`tetto::testing`).
fn gdal_available() -> bool {
    ["ogrinfo", "ogr2ogr"]
        .iter()
        .all(|tool| tetto::testing::require_tool(tool).is_some())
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
    format!(
        "PG:host={} port={} dbname={} user={}",
        host_of(db),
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

/// The layers docs/VIEWING.md tells users to open: (GDAL layer, table or view, geometry
/// type as ogrinfo names it, key and fields as ogrinfo lists them).
const VIEWING_LAYERS: [(&str, &str, &str, &[&str]); 4] = [
    (
        BUILDING,
        "tetto.building",
        "3D Multi Polygon",
        &[
            "FID Column = footprint_id",
            "ref: String",
            "lod: String",
            "roof_type: String",
            "h_70p: Real",
            "valid: Integer(Boolean)",
        ],
    ),
    (
        "tetto.surface",
        "tetto.surface",
        "3D Polygon",
        &[
            "FID Column = id",
            "footprint_id: Integer64",
            "kind: String",
            "area: Real",
            "slope: Real",
            "azimuth: Real",
        ],
    ),
    (
        "tetto.roof_solar",
        "tetto.roof_solar",
        "3D Polygon",
        &["slope: Real", "azimuth: Real", "roof_type: String"],
    ),
    (
        "tetto.footprint",
        "tetto.footprint",
        "Multi Polygon",
        &["FID Column = id", "ref: String"],
    ),
];

/// Rows of `table`, as the database counts them.
async fn db_count(db: &TestDb, table: &str) -> usize {
    let n: i64 = db
        .connect()
        .await
        .query_one(&format!("SELECT count(*) FROM {table}"), &[])
        .await
        .unwrap_or_else(|e| panic!("counting {table}: {e}"))
        .get(0);
    usize::try_from(n).expect("a count is not negative")
}

#[tokio::test(flavor = "multi_thread")]
async fn gdal_reads_what_tetto_work_wrote_with_its_types_counts_crs_and_fields() {
    if !gdal_available() {
        return;
    }
    let (db, _town) = common::worked_demo_town().await;
    let source = pg_source(&db);
    assert_eq!(
        db_count(&db, "tetto.building").await,
        120,
        "every footprint"
    );
    for (layer, table, geometry, fields) in VIEWING_LAYERS {
        let rows = db_count(&db, table).await;
        assert!(rows > 0, "tetto work wrote no {table}");
        assert_eq!(
            summary(&source, layer),
            (geometry.to_string(), rows),
            "{layer}: geometry type and feature count against the database"
        );
        let text = run(Command::new("ogrinfo").args(["-ro", "-so", &source, layer]));
        assert!(
            text.contains("ID[\"EPSG\",28992]]"),
            "{layer}: not in EPSG:28992:\n{text}"
        );
        for field in fields {
            assert!(text.contains(field), "{layer}: no {field:?} in\n{text}");
        }
    }

    // The GeoPackage recipe of docs/VIEWING.md: buildings, then surfaces into the same
    // file.
    let dir = tempfile::tempdir().expect("tempdir");
    let gpkg = dir.path().join("buildings.gpkg");
    export(&source, "GPKG", &gpkg, &[]);
    run(Command::new("ogr2ogr")
        .args(["-f", "GPKG", "-update"])
        .arg(&gpkg)
        .arg(&source)
        .args(["tetto.surface", "-nln", "surface"]));
    let gpkg_s = gpkg.to_string_lossy();
    for (layer, table, geometry) in [
        ("building", "tetto.building", "3D Multi Polygon"),
        ("surface", "tetto.surface", "3D Polygon"),
    ] {
        assert_eq!(
            summary(&gpkg_s, layer),
            (geometry.to_string(), db_count(&db, table).await),
            "GeoPackage layer {layer}"
        );
        let text = run(Command::new("ogrinfo").args(["-ro", "-so", &gpkg_s, layer]));
        assert!(
            text.contains("ID[\"EPSG\",28992]]"),
            "GeoPackage layer {layer}: not in EPSG:28992:\n{text}"
        );
    }
}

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
