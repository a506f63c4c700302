//! QGIS (PyQGIS 3.22, headless) opens the results straight from PostGIS and through the
//! project `tetto qgis-project` writes: geometry types, counts, attributes, CRS,
//! renderers, 3D renderers, a rendered map that shows each roof in its slope class
//! colour, and a repaint of every layer on `NOTIFY qgis`.
//!
//! Needs /usr/bin/python3 with the `qgis` module (Debian `python3-qgis`, installed by
//! scripts/deps.sh). Without it the tests say so and pass, except under `CI=true`
//! where they fail.

mod common;
#[path = "qgis_fixture.rs"]
mod fixture;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{output_text, TestDb};
use tokio_postgres::config::Host;

const PYTHON: &str = "/usr/bin/python3";
const SRID: i32 = 28992;

/// Whether PyQGIS can run; under CI its absence is a failure.
fn pyqgis_available() -> bool {
    let ok = Command::new(PYTHON)
        .args(["-c", "import qgis.core"])
        .env("QT_QPA_PLATFORM", "offscreen")
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !ok {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "PyQGIS is missing ({PYTHON} cannot import qgis.core): run scripts/deps.sh"
        );
        eprintln!("skipping: PyQGIS is missing ({PYTHON} cannot import qgis.core)");
    }
    ok
}

/// The street of the fixture in a fresh database, analysed as autovacuum would.
async fn street_db() -> (TestDb, Vec<fixture::Building>) {
    let db = TestDb::migrated(SRID).await;
    let street = fixture::street();
    let client = db.connect().await;
    client
        .batch_execute(&fixture::insert_sql(&street, SRID))
        .await
        .expect("inserting the fixture buildings");
    client.batch_execute("ANALYZE").await.expect("analyze");
    (db, street)
}

fn host_of(db: &TestDb) -> String {
    match db.target.config().get_hosts().first() {
        Some(Host::Tcp(h)) => h.clone(),
        #[cfg(unix)]
        Some(Host::Unix(p)) => p.display().to_string(),
        None => "localhost".to_string(),
    }
}

/// A probe point inside each roof face (the mean of its distinct vertices pulled
/// towards the face's first edge midpoint, to stay off ridge lines), with the colour
/// of its slope class.
fn roof_probes(street: &[fixture::Building]) -> Vec<serde_json::Value> {
    let mut probes = Vec::new();
    for b in street {
        for f in b.faces.iter().filter(|f| f.kind == "RoofSurface") {
            let pts = &f.ring[..f.ring.len() - 1];
            let n = pts.len() as f64;
            let cx = pts.iter().map(|p| p[0]).sum::<f64>() / n;
            let cy = pts.iter().map(|p| p[1]).sum::<f64>() / n;
            let mx = (pts[0][0] + pts[1][0]) / 2.0;
            let my = (pts[0][1] + pts[1][1]) / 2.0;
            let (_, slope, _) = fixture::area_slope_azimuth(&f.ring);
            probes.push(serde_json::json!({
                "what": format!("{} roof, slope {slope:.1}", b.reference),
                "x": (cx + mx) / 2.0,
                "y": (cy + my) / 2.0,
                "rgb": slope_colour(slope),
            }));
        }
    }
    probes
}

/// The fill colours of the project's roof slope classes (src/io/qgis_project.rs).
fn slope_colour(slope: f64) -> [u8; 3] {
    match slope {
        s if s < 5.0 => [158, 202, 225],
        s if s < 20.0 => [254, 217, 118],
        s if s < 35.0 => [253, 141, 60],
        s if s < 50.0 => [227, 26, 28],
        _ => [128, 0, 38],
    }
}

/// Writes the project with `tetto qgis-project` (given a password, to check it stays
/// out of the file) and runs tests/clients/qgis_check.py on it.
fn run_qgis_check(
    db: &TestDb,
    street: &[fixture::Building],
    out_dir: &Path,
    size: [u32; 2],
) -> serde_json::Value {
    let project = out_dir.join("tetto.qgs");
    let url_with_password =
        db.url
            .replacen("postgres://postgres@", "postgres://postgres:Sekr1t@", 1);
    let out = common::tetto_cmd()
        .args(["--db", &url_with_password, "qgis-project"])
        .arg(&project)
        .output()
        .expect("running tetto qgis-project");
    assert!(out.status.success(), "{}", output_text(&out));
    let xml = std::fs::read_to_string(&project).expect("reading the project");
    assert!(
        !xml.contains("Sekr1t"),
        "the project must not contain the password"
    );
    assert!(
        xml.contains(&format!("dbname='{}'", db.name))
            || xml.contains(&format!("dbname=&apos;{}&apos;", db.name))
    );

    let (roofs, walls, grounds) = fixture::face_counts(street);
    let spec = serde_json::json!({
        "host": host_of(db),
        "port": db.target.config().get_ports().first().copied().unwrap_or(5432),
        "dbname": db.name,
        "user": db.target.config().get_user().unwrap_or("postgres"),
        "project": project,
        "authid": format!("EPSG:{SRID}"),
        "expected": {
            "buildings": street.len(),
            "surfaces": roofs + walls + grounds,
            "roofs": roofs,
        },
        "out_dir": out_dir,
        "size": size,
        "probes": roof_probes(street),
    });
    let spec_path = out_dir.join("spec.json");
    std::fs::write(&spec_path, spec.to_string()).expect("writing the spec");
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/clients/qgis_check.py");
    let out = Command::new(PYTHON)
        .arg(script)
        .arg(&spec_path)
        .env("QT_QPA_PLATFORM", "offscreen")
        .env("XDG_RUNTIME_DIR", out_dir)
        .env("HOME", out_dir)
        .output()
        .expect("running qgis_check.py");
    assert!(out.status.success(), "qgis_check.py: {}", output_text(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let last = stdout.lines().last().unwrap_or("");
    serde_json::from_str(last).unwrap_or_else(|e| panic!("qgis_check.py output {last:?}: {e}"))
}

#[tokio::test(flavor = "multi_thread")]
async fn qgis_opens_buildings_and_surfaces_from_the_database_and_the_generated_project() {
    if !pyqgis_available() {
        return;
    }
    let (db, street) = street_db().await;
    let dir = tempfile::tempdir().expect("tempdir");
    let summary = run_qgis_check(&db, &street, dir.path(), [600, 450]);
    let (roofs, walls, grounds) = fixture::face_counts(&street);
    assert_eq!(summary["layers"]["tetto_building"], street.len());
    assert_eq!(summary["layers"]["tetto_surface"], roofs + walls + grounds);
    assert_eq!(summary["layers"]["tetto_roof_solar"], roofs);
    assert_eq!(
        summary["probes"].as_array().map(Vec::len),
        Some(roofs),
        "{summary}"
    );
    for layer in [
        "tetto_building",
        "tetto_surface",
        "tetto_roof_solar",
        "tetto_footprint",
    ] {
        assert!(
            summary["repaints"][layer].as_u64() >= Some(1),
            "{layer} not repainted on NOTIFY qgis: {summary}"
        );
    }
    let png = PathBuf::from(summary["png"].as_str().unwrap_or_default());
    let bytes = std::fs::read(&png).expect("reading the rendered map");
    assert!(
        bytes.starts_with(b"\x89PNG"),
        "{} is not a PNG",
        png.display()
    );
}

/// Renders an oblique view of the street for the README (tests/clients/qgis_picture.py);
/// with `TETTO_UPDATE_DOCS_IMG=1` the picture is copied to docs/img/buildings.png.
#[tokio::test(flavor = "multi_thread")]
async fn qgis_renders_the_readme_picture_of_the_street() {
    if !pyqgis_available() {
        return;
    }
    let (db, street) = street_db().await;
    let dir = tempfile::tempdir().expect("tempdir");
    run_qgis_check(&db, &street, dir.path(), [900, 600]);
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/clients/qgis_picture.py");
    let out = Command::new(PYTHON)
        .arg(script)
        .arg(dir.path().join("spec.json"))
        .env("QT_QPA_PLATFORM", "offscreen")
        .env("XDG_RUNTIME_DIR", dir.path())
        .env("HOME", dir.path())
        .output()
        .expect("running qgis_picture.py");
    assert!(
        out.status.success(),
        "qgis_picture.py: {}",
        output_text(&out)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let summary: serde_json::Value = serde_json::from_str(stdout.lines().last().unwrap_or(""))
        .unwrap_or_else(|e| panic!("qgis_picture.py output {stdout:?}: {e}"));
    let (roofs, walls, grounds) = fixture::face_counts(&street);
    assert_eq!(summary["features"], roofs + walls + grounds, "{summary}");
    let png = dir.path().join("oblique.png");
    let size = std::fs::metadata(&png).expect("the oblique picture").len();
    assert!(size <= 300 * 1024, "the picture is {size} bytes");
    if std::env::var("TETTO_UPDATE_DOCS_IMG").as_deref() == Ok("1") {
        let dest = concat!(env!("CARGO_MANIFEST_DIR"), "/docs/img/buildings.png");
        std::fs::copy(&png, dest).expect("copying the picture to docs/img");
    }
}
