//! The README picture of issue 14's acceptance: IGN Montpellier, six classified LiDAR HD
//! tiles without footprints, through `db migrate`, `detect footprints`, `import points`,
//! `import dtm --from-points` and `work --until-empty`; every detected building is a
//! valid LoD2.2 solid, and QGIS renders them in an oblique view
//! (tests/clients/qgis_picture.py) from the project `tetto qgis-project` writes. With
//! `TETTO_UPDATE_DOCS_IMG=1` the picture is copied to docs/img/montpellier_detected.png.
//!
//! Needs `../shared/data/france-ignlidarhd-montpellier` and PyQGIS (`common::have_data`,
//! `common::require_pyqgis`).

mod common;
#[path = "common/qgis.rs"]
mod qgis;

use common::{data, host_of, output_text, require_pyqgis, TestDb};

const MONTPELLIER: &str = "france-ignlidarhd-montpellier";
const SRID: i32 = 2154;
/// The README publishes 10 detected buildings; margin 2.
const MIN_DETECTED: i64 = 8;

/// Runs `tetto args` on `db`, which must succeed; returns its stdout.
fn run(db: &TestDb, args: &[&str]) -> String {
    let out = db.tetto(args);
    assert!(out.status.success(), "{args:?}: {}", output_text(&out));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The Montpellier tiles, sorted.
fn tiles() -> Vec<String> {
    let mut files: Vec<String> = std::fs::read_dir(data(MONTPELLIER))
        .expect("the Montpellier tiles")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "laz"))
        .map(|p| p.to_str().expect("utf-8 path").to_string())
        .collect();
    files.sort();
    files
}

/// `command` followed by every tile.
fn with_tiles<'a>(command: &[&'a str], files: &'a [String]) -> Vec<&'a str> {
    let mut args = command.to_vec();
    args.extend(files.iter().map(String::as_str));
    args
}

#[tokio::test(flavor = "multi_thread")]
async fn montpellier_detected_buildings_render_for_the_readme() {
    if !common::have_data(MONTPELLIER) || !require_pyqgis() {
        return;
    }
    let files = tiles();
    let db = TestDb::new().await;
    run(&db, &["db", "migrate", "--srid", &SRID.to_string()]);
    eprintln!(
        "{}",
        run(&db, &with_tiles(&["detect", "footprints"], &files))
    );
    run(&db, &with_tiles(&["import", "points"], &files));
    run(
        &db,
        &with_tiles(&["import", "dtm", "--from-points"], &files),
    );
    run(&db, &["work", "--until-empty"]);

    let client = db.connect().await;
    // The layers of the project use estimated metadata: analysed, as autovacuum would.
    client.batch_execute("ANALYZE").await.expect("analyze");
    let rows = client
        .query(
            "SELECT f.ref, f.source, b.lod, b.valid FROM tetto.footprint f
             LEFT JOIN tetto.building b ON b.footprint_id = f.id ORDER BY f.ref",
            &[],
        )
        .await
        .expect("the footprints and their buildings");
    let detected = i64::try_from(rows.len()).expect("a small count");
    assert!(
        detected >= MIN_DETECTED,
        "published 10 buildings detected, got {detected}"
    );
    for r in &rows {
        let (reference, source, lod, valid): (String, String, Option<String>, Option<bool>) =
            (r.get(0), r.get(1), r.get(2), r.get(3));
        assert_eq!(source, "lidar", "{reference}: only detected footprints");
        assert_eq!(
            (lod.as_deref(), valid),
            (Some("2.2"), Some(true)),
            "{reference}"
        );
    }
    let faces: i64 = client
        .query_one("SELECT count(*) FROM tetto.surface", &[])
        .await
        .expect("counting the faces")
        .get(0);

    let dir = tempfile::tempdir().expect("tempdir");
    let project = dir.path().join("tetto.qgs");
    run(
        &db,
        &["qgis-project", project.to_str().expect("utf-8 path")],
    );
    let spec = serde_json::json!({
        "host": host_of(&db),
        "port": db.target.config().get_ports().first().copied().unwrap_or(5432),
        "dbname": db.name,
        "user": db.target.config().get_user().unwrap_or("postgres"),
        "project": project,
        "authid": format!("EPSG:{SRID}"),
        "out_dir": dir.path(),
        "size": [900, 600],
    });
    let spec_path = dir.path().join("spec.json");
    std::fs::write(&spec_path, spec.to_string()).expect("writing the spec");
    let summary = qgis::run_client("qgis_picture.py", &spec_path, dir.path());
    eprintln!("{detected} buildings, {faces} faces: {summary}");
    assert_eq!(summary["features"], faces, "{summary}");
    let png = dir.path().join("oblique.png");
    let size = std::fs::metadata(&png).expect("the oblique picture").len();
    assert!(size <= 300 * 1024, "the picture is {size} bytes");
    if std::env::var("TETTO_UPDATE_DOCS_IMG").as_deref() == Ok("1") {
        let dest = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/docs/img/montpellier_detected.png"
        );
        std::fs::copy(&png, dest).expect("copying the picture to docs/img");
    }
}
