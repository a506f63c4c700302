//! QGIS (PyQGIS 3.22, headless) opens the results straight from PostGIS and through the
//! project `tetto qgis-project` writes: geometry types, counts, attributes, CRS,
//! renderers, 3D renderers, a rendered map that shows each roof in its slope class
//! colour, and a repaint of every layer on `NOTIFY qgis`.
//!
//! Needs /usr/bin/python3 with the `qgis` module (Debian `python3-qgis`, installed by
//! `scripts/deps.sh --test`): without it the tests fail, or with `TETTO_ALLOW_SKIP=1`
//! skip and are listed at the end of `make test` (`tetto::testing`).

mod common;
#[path = "qgis_fixture.rs"]
mod fixture;
#[path = "common/qgis.rs"]
mod qgis;

use std::path::{Path, PathBuf};

use common::{host_of, output_text, require_pyqgis, TestDb};

const SRID: i32 = 28992;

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

/// What qgis_check.py must find: features per layer, and probe points with the colour
/// the map must show there.
struct Expected {
    buildings: usize,
    surfaces: usize,
    roofs: usize,
    probes: Vec<serde_json::Value>,
}

impl Expected {
    fn of_street(street: &[fixture::Building]) -> Expected {
        let (roofs, walls, grounds) = fixture::face_counts(street);
        Expected {
            buildings: street.len(),
            surfaces: roofs + walls + grounds,
            roofs,
            probes: roof_probes(street),
        }
    }
}

/// Writes the project with `tetto qgis-project` (given a password, to check it stays
/// out of the file) and runs tests/clients/qgis_check.py on it.
fn run_qgis_check(
    db: &TestDb,
    expected: &Expected,
    out_dir: &Path,
    size: [u32; 2],
) -> serde_json::Value {
    let project = out_dir.join("tetto.qgs");
    let url_with_password = common::with_password(&db.url, "Sekr1t");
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

    let spec = serde_json::json!({
        "host": host_of(db),
        "port": db.target.config().get_ports().first().copied().unwrap_or(5432),
        "dbname": db.name,
        "user": db.target.config().get_user().unwrap_or("postgres"),
        "project": project,
        "authid": format!("EPSG:{SRID}"),
        "expected": {
            "buildings": expected.buildings,
            "surfaces": expected.surfaces,
            "roofs": expected.roofs,
        },
        "out_dir": out_dir,
        "size": size,
        "probes": expected.probes,
    });
    let spec_path = out_dir.join("spec.json");
    std::fs::write(&spec_path, spec.to_string()).expect("writing the spec");
    qgis::run_client("qgis_check.py", &spec_path, out_dir)
}

/// What every qgis_check.py run must report: the features of each layer of the
/// project, a probe result per probe, a repaint of every layer on `NOTIFY qgis`, and a
/// PNG of the map.
fn assert_checked(summary: &serde_json::Value, expected: &Expected) {
    assert_eq!(
        summary["layers"]["tetto_building"], expected.buildings,
        "{summary}"
    );
    assert_eq!(
        summary["layers"]["tetto_surface"], expected.surfaces,
        "{summary}"
    );
    assert_eq!(
        summary["layers"]["tetto_roof_solar"], expected.roofs,
        "{summary}"
    );
    assert_eq!(
        summary["probes"].as_array().map(Vec::len),
        Some(expected.probes.len()),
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

#[tokio::test(flavor = "multi_thread")]
async fn qgis_opens_buildings_and_surfaces_from_the_database_and_the_generated_project() {
    if !require_pyqgis() {
        return;
    }
    let (db, street) = street_db().await;
    let dir = tempfile::tempdir().expect("tempdir");
    let expected = Expected::of_street(&street);
    let summary = run_qgis_check(&db, &expected, dir.path(), [600, 450]);
    assert_eq!(
        expected.probes.len(),
        expected.roofs,
        "a probe on every roof"
    );
    assert_checked(&summary, &expected);
}

/// Roofs at least this far (m) from their edges get a colour probe: a few pixels at
/// the size the town is rendered.
const PROBE_CLEARANCE: f64 = 2.0;

/// The counts of what `tetto work` wrote, and a probe at the centre of the largest
/// circle inside each building's widest roof face (when it is at least
/// [`PROBE_CLEARANCE`] from the edges), with the colour of the face's slope class.
async fn expected_from_database(db: &TestDb) -> Expected {
    let c = db.connect().await;
    let count = |table: &'static str| {
        let c = &c;
        async move {
            let n: i64 = c
                .query_one(&format!("SELECT count(*) FROM {table}"), &[])
                .await
                .unwrap_or_else(|e| panic!("counting {table}: {e}"))
                .get(0);
            usize::try_from(n).expect("a count is not negative")
        }
    };
    let (buildings, surfaces, roofs) = (
        count("tetto.building").await,
        count("tetto.surface").await,
        count("tetto.roof_solar").await,
    );
    let rows = c
        .query(
            "SELECT DISTINCT ON (s.footprint_id) b.ref, s.slope, ST_X(m.center), ST_Y(m.center), m.radius
             FROM tetto.surface s JOIN tetto.building b USING (footprint_id),
                  LATERAL ST_MaximumInscribedCircle(ST_Force2D(s.geom)) m
             WHERE s.kind = 'RoofSurface' AND s.slope IS NOT NULL
             ORDER BY s.footprint_id, m.radius DESC",
            &[],
        )
        .await
        .expect("the widest roof face of each building");
    let probes = rows
        .iter()
        .filter(|r| r.get::<_, f64>(4) >= PROBE_CLEARANCE)
        .map(|r| {
            let (reference, slope): (String, f64) = (r.get(0), r.get(1));
            serde_json::json!({
                "what": format!("{reference} roof, slope {slope:.1}"),
                "x": r.get::<_, f64>(2),
                "y": r.get::<_, f64>(3),
                "rgb": slope_colour(slope),
            })
        })
        .collect();
    Expected {
        buildings,
        surfaces,
        roofs,
        probes,
    }
}

#[tokio::test(flavor = "multi_thread")]
async fn qgis_opens_renders_and_repaints_what_tetto_work_wrote() {
    if !require_pyqgis() {
        return;
    }
    let (db, _town) = common::worked_demo_town().await;
    // The project's layers use estimated metadata, so QGIS counts features from the
    // planner's statistics: -1 until the tables are analysed, which autovacuum does
    // soon after a run on a real server, and this test must not wait for.
    db.connect()
        .await
        .batch_execute("ANALYZE")
        .await
        .expect("analyze");
    let expected = expected_from_database(&db).await;
    assert_eq!(expected.buildings, 120, "every footprint");
    assert!(
        expected.probes.len() >= expected.buildings / 2,
        "{} of {} buildings have a roof face wide enough to probe",
        expected.probes.len(),
        expected.buildings
    );
    let dir = tempfile::tempdir().expect("tempdir");
    let summary = run_qgis_check(&db, &expected, dir.path(), [900, 675]);
    assert_checked(&summary, &expected);
    // Roofs cover every footprint in plan, so at least the footprints' share of the
    // map is painted.
    let footprint_area: f64 = db
        .connect()
        .await
        .query_one("SELECT sum(ST_Area(geom)) FROM tetto.footprint", &[])
        .await
        .expect("footprint area")
        .get(0);
    let visible_area = summary["visible_area"].as_f64().unwrap_or(f64::NAN);
    let painted = summary["painted_share"].as_f64().unwrap_or(0.0);
    eprintln!(
        "worker output in QGIS: {} roofs probed, {painted} of the map painted, footprints {:.3}",
        expected.probes.len(),
        footprint_area / visible_area
    );
    assert!(
        painted >= 0.9 * footprint_area / visible_area,
        "{painted} of the map painted, the footprints cover {footprint_area:.0} of {visible_area:.0} m2"
    );
}

/// Renders an oblique view of the street for the README (tests/clients/qgis_picture.py);
/// with `TETTO_UPDATE_DOCS_IMG=1` the picture is copied to docs/img/buildings.png.
#[tokio::test(flavor = "multi_thread")]
async fn qgis_renders_the_readme_picture_of_the_street() {
    if !require_pyqgis() {
        return;
    }
    let (db, street) = street_db().await;
    let dir = tempfile::tempdir().expect("tempdir");
    run_qgis_check(&db, &Expected::of_street(&street), dir.path(), [900, 600]);
    let summary = qgis::run_client("qgis_picture.py", &dir.path().join("spec.json"), dir.path());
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
