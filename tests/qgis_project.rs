//! `tetto qgis-project` against real databases, without QGIS: what it refuses, and that
//! the file names the database it connected to, never the password, the same bytes each
//! time. (tests/qgis_client.rs opens the project in QGIS.)

mod common;

use common::{output_text, tetto_cmd, TestDb};

#[tokio::test(flavor = "multi_thread")]
async fn qgis_project_on_an_unmigrated_database_says_to_migrate() {
    let db = TestDb::new().await;
    let dir = tempfile::tempdir().expect("tempdir");
    let out_path = dir.path().join("p.qgs");
    let out = db.tetto(&["qgis-project", out_path.to_str().unwrap_or_default()]);
    assert!(!out.status.success(), "{}", output_text(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("tetto db migrate"), "{}", output_text(&out));
    assert!(!out_path.exists(), "no project is written on failure");
}

#[tokio::test(flavor = "multi_thread")]
async fn qgis_project_names_the_database_without_the_password_and_is_deterministic() {
    let db = TestDb::migrated(28992).await;
    let dir = tempfile::tempdir().expect("tempdir");
    let url = common::with_password(&db.url, "Sekr1t");
    let mut written = Vec::new();
    for name in ["a.qgs", "b.qgs"] {
        let path = dir.path().join(name);
        let out = tetto_cmd()
            .args(["--db", &url, "qgis-project"])
            .arg(&path)
            .output()
            .expect("running tetto");
        assert!(out.status.success(), "{}", output_text(&out));
        written.push(std::fs::read_to_string(&path).expect("reading the project"));
    }
    assert_eq!(written[0], written[1], "same database, same bytes");
    let xml = &written[0];
    assert!(
        !xml.contains("Sekr1t") && !xml.contains("password="),
        "the password leaked into the project"
    );
    assert!(
        xml.contains(&format!("dbname=&apos;{}&apos;", db.name)),
        "the project does not name database {}",
        db.name
    );
    assert!(xml.contains("user=&apos;postgres&apos;"));
    assert!(xml.contains("<authid>EPSG:28992</authid>"));
    // Nothing reconstructed yet: no extent to open on, but all five layers.
    assert!(
        !xml.contains("<mapcanvas"),
        "an empty database has no extent"
    );
    assert_eq!(xml.matches("<maplayer ").count(), 5);
}
