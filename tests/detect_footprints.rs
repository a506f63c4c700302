//! `tetto detect footprints` through the database (issue 14): a generated town's
//! points become footprints, are queued and reconstructed; the change report finds
//! what the register lacks and what it holds in vain; bad input is refused in one
//! line with nothing written.
//!
//! The towns are tetto's own generator (real-stock shares, exact footprints), which is
//! not the world: the figures against real registers are in the README (Delft, IGN).

mod common;

use common::{figure, output_text, TestDb};
use geo::{Area, BooleanOps, MultiPolygon};
use tetto::geom::class;
use tetto::synth::{self, Town, TownParams};

const SRID: i32 = 28992;
/// Quality by area of the detection on the 40-building town, seed 5, at 8 pts/m2:
/// measured 98.1 %, limit with a margin of 2 points.
const QUALITY_LIMIT: f64 = 96.0;

/// Shares of the lacking houses' area that the added footprints cover, and of the
/// added footprints inside the lacking houses: measured 0.98 and 0.99.
const NEW_COVERED: f64 = 0.95;
const NEW_INSIDE: f64 = 0.95;

/// False "rebuilt" footprints on the exact register of that town: measured 1, limit
/// with a margin of 1.
const REBUILT_LIMIT: f64 = 2.0;

fn town(seed: u64, buildings: usize) -> Town {
    synth::generate_town(&TownParams {
        seed,
        buildings,
        ..TownParams::default()
    })
}

async fn count(client: &tokio_postgres::Client, sql: &str) -> i64 {
    client.query_one(sql, &[]).await.expect(sql).get(0)
}

#[tokio::test]
async fn detected_footprints_are_queued_reconstructed_and_scored() {
    let db = TestDb::migrated(SRID).await;
    let dir = tempfile::tempdir().expect("tempdir");
    let town = town(5, 40);
    let files = synth::write_town(&town, dir.path()).expect("writing the town");
    let points = files.points.to_str().expect("utf-8 path");
    let reference = files.footprints.to_str().expect("utf-8 path");

    let out = db.tetto(&["detect", "footprints", points]);
    let text = output_text(&out);
    assert!(out.status.success(), "{text}");
    let client = db.connect().await;
    let detected = count(&client, "SELECT count(*) FROM tetto.footprint_detected").await;
    let lidar = count(
        &client,
        "SELECT count(*) FROM tetto.footprint WHERE source = 'lidar' AND confidence BETWEEN 0 AND 1",
    )
    .await;
    let queued = count(
        &client,
        "SELECT count(*) FROM tetto.job WHERE state = 'pending'",
    )
    .await;
    // Terraced houses of about one height are one region: fewer detections than
    // buildings; eval below says how well they cover them.
    assert!(detected >= town.buildings.len() as i64 / 2, "{text}");
    assert_eq!(lidar, detected, "an empty register: every detection is new");
    assert_eq!(queued, lidar, "every detected footprint is queued");
    assert_eq!(
        count(
            &client,
            "SELECT count(*) FROM tetto.footprint_change WHERE kind = 'new'"
        )
        .await,
        detected
    );

    let csv = dir.path().join("eval.csv");
    let csv_arg = csv.to_str().expect("utf-8 path");
    let out = db.tetto(&[
        "eval",
        "footprints",
        "--reference",
        reference,
        "--ref-field",
        "ref",
        "--csv",
        csv_arg,
    ]);
    let text = output_text(&out);
    assert!(out.status.success(), "{text}");
    let quality = figure(&text, "quality");
    eprintln!("{text}");
    assert!(quality >= QUALITY_LIMIT, "quality {quality} %: {text}");
    let lines = std::fs::read_to_string(&csv).expect("the CSV");
    assert_eq!(
        lines
            .lines()
            .filter(|l| l.starts_with("reference,"))
            .count(),
        town.buildings.len(),
        "one CSV line per reference building"
    );

    // The same points again: nothing changes, nothing is queued again.
    client
        .batch_execute("UPDATE tetto.job SET state = 'done'")
        .await
        .expect("marking jobs done");
    let out = db.tetto(&["detect", "footprints", points]);
    let text = output_text(&out);
    assert!(out.status.success(), "{text}");
    assert!(
        text.contains(&format!("0 new, 0 updated, {lidar} unchanged, 0 deleted")),
        "{text}"
    );
    assert_eq!(
        count(
            &client,
            "SELECT count(*) FROM tetto.job WHERE state <> 'done'"
        )
        .await,
        0,
        "a rerun queued buildings again"
    );
    assert_eq!(
        count(&client, "SELECT count(*) FROM tetto.footprint_detected").await,
        detected,
        "a rerun replaces the outlines of the area, it does not add to them"
    );

    // Then reconstructed like any footprint.
    client
        .batch_execute("UPDATE tetto.job SET state = 'pending'")
        .await
        .expect("queueing again");
    for args in [
        vec!["import", "points", points],
        vec!["work", "--until-empty"],
    ] {
        let out = db.tetto(&args);
        assert!(out.status.success(), "{}", output_text(&out));
    }
    let rows = client
        .query("SELECT ref, lod, valid FROM tetto.building", &[])
        .await
        .expect("buildings");
    assert_eq!(
        rows.len() as i64,
        lidar,
        "every detected footprint modelled"
    );
    for r in &rows {
        let (reference, lod, valid): (String, String, bool) = (r.get(0), r.get(1), r.get(2));
        assert_eq!((lod.as_str(), valid), ("2.2", true), "{reference}");
    }
}

/// The register of `town` as a GeoJSON file, without the buildings `drop` and with a
/// footprint `extra` that is not in the town.
fn register_file(
    town_footprints: &std::path::Path,
    drop: &[&str],
    extra: &geo::Polygon<f64>,
    out: &std::path::Path,
) {
    let text = std::fs::read_to_string(town_footprints).expect("the town's footprints");
    let mut fc: serde_json::Value = serde_json::from_str(&text).expect("GeoJSON");
    let features = fc["features"].as_array_mut().expect("features");
    features.retain(|f| !drop.contains(&f["properties"]["ref"].as_str().unwrap_or("")));
    let ring: Vec<[f64; 2]> = extra.exterior().0.iter().map(|c| [c.x, c.y]).collect();
    features.push(serde_json::json!({
        "type": "Feature",
        "properties": {"ref": "never-built"},
        "geometry": {"type": "Polygon", "coordinates": [ring]},
    }));
    std::fs::write(out, fc.to_string()).expect("writing the register");
}

/// A 12 x 14 m lot at least 3 m from every building of `town`, inside the town.
fn empty_lot(town: &Town) -> geo::Polygon<f64> {
    use geo::{BoundingRect, Distance, Euclidean, Rect};
    let all = MultiPolygon(
        town.buildings
            .iter()
            .flat_map(|b| b.footprint.0.clone())
            .collect(),
    );
    let b = all.bounding_rect().expect("a town with buildings");
    let mut y = b.min().y + 10.0;
    while y + 14.0 < b.max().y - 10.0 {
        let mut x = b.min().x + 10.0;
        while x + 12.0 < b.max().x - 10.0 {
            let lot = Rect::new((x, y), (x + 12.0, y + 14.0)).to_polygon();
            if Euclidean.distance(&lot, &all) >= 3.0 {
                return lot;
            }
            x += 2.0;
        }
        y += 2.0;
    }
    panic!("no empty lot in the town");
}

#[tokio::test]
async fn add_missing_adds_what_the_register_lacks_and_reports_what_it_holds_in_vain() {
    let db = TestDb::migrated(SRID).await;
    let dir = tempfile::tempdir().expect("tempdir");
    let town = town(6, 30);
    let files = synth::write_town(&town, dir.path()).expect("writing the town");
    let points = files.points.to_str().expect("utf-8 path");
    let missing: Vec<&str> = town.buildings[..3]
        .iter()
        .map(|b| b.reference.as_str())
        .collect();
    let missing_geoms: Vec<MultiPolygon<f64>> = town.buildings[..3]
        .iter()
        .map(|b| b.footprint.clone())
        .collect();
    let lot = empty_lot(&town);
    let register = dir.path().join("register.geojson");
    register_file(&files.footprints, &missing, &lot, &register);
    let out = db.tetto(&[
        "import",
        "footprints",
        register.to_str().expect("utf-8 path"),
        "--ref-field",
        "ref",
    ]);
    assert!(out.status.success(), "{}", output_text(&out));
    let client = db.connect().await;
    let registered = count(&client, "SELECT count(*) FROM tetto.footprint").await;
    assert_eq!(registered, town.buildings.len() as i64 - 3 + 1);

    // Report: the changes printed, nothing written.
    let out = db.tetto(&["detect", "footprints", points, "--mode", "report"]);
    let text = output_text(&out);
    assert!(out.status.success(), "{text}");
    assert!(text.contains("demolished never-built"), "{text}");
    assert!(
        text.contains("report only, nothing written: --mode add-missing would add 2 footprints"),
        "{text}"
    );
    // On an exact register the one false "rebuilt" is synth-000013 (1.16 m).
    let rebuilt = figure(&text, "demolished (no building return inside),");
    assert!(rebuilt <= REBUILT_LIMIT, "{text}");
    for table in ["footprint_detected", "footprint_change", "detect_extent"] {
        assert_eq!(
            count(&client, &format!("SELECT count(*) FROM tetto.{table}")).await,
            0,
            "report mode wrote tetto.{table}"
        );
    }
    assert_eq!(
        count(&client, "SELECT count(*) FROM tetto.footprint").await,
        registered
    );

    // Add-missing: the three lacking buildings come in, nothing else.
    let out = db.tetto(&["detect", "footprints", points]);
    let text = output_text(&out);
    assert!(out.status.success(), "{text}");
    let rows = client
        .query(
            "SELECT ref, st_asbinary(geom) FROM tetto.footprint WHERE source = 'lidar'",
            &[],
        )
        .await
        .expect("detected footprints");
    assert!(!rows.is_empty(), "nothing added: {text}");
    // Two of the lacking houses are a terrace of one height: the points show them as
    // one building. What counts is that the new footprints cover the lacking houses
    // and nothing else.
    let mut added = Vec::new();
    for r in &rows {
        let (g, _) = tetto::geom::wkb::read_multipolygon(r.get(1)).expect("WKB");
        added.extend(g.0);
    }
    let added = MultiPolygon(added);
    let lacking = MultiPolygon(missing_geoms.iter().flat_map(|m| m.0.clone()).collect());
    let both = added.intersection(&lacking).unsigned_area();
    let (a, l) = (added.unsigned_area(), lacking.unsigned_area());
    eprintln!("added {a:.1} m2, lacking {l:.1} m2, in common {both:.1} m2");
    assert!(
        both >= NEW_COVERED * l,
        "the lacking houses covered {:.2}: {text}",
        both / l
    );
    assert!(
        both >= NEW_INSIDE * a,
        "new footprints {:.2} inside the lacking houses: {text}",
        both / a
    );
    let kinds = client
        .query(
            "SELECT c.kind, f.ref FROM tetto.footprint_change c LEFT JOIN tetto.footprint f ON f.id = c.footprint_id ORDER BY 1, 2",
            &[],
        )
        .await
        .expect("changes");
    let demolished: Vec<String> = kinds
        .iter()
        .filter(|r| r.get::<_, String>(0) == "demolished")
        .map(|r| r.get(1))
        .collect();
    assert_eq!(demolished, vec!["never-built".to_string()]);
    let new = kinds
        .iter()
        .filter(|r| r.get::<_, String>(0) == "new")
        .count();
    assert_eq!(new, rows.len(), "each added footprint is a new building");
    assert_eq!(
        count(
            &client,
            "SELECT count(*) FROM tetto.footprint WHERE source = 'file'"
        )
        .await,
        registered,
        "add-missing leaves the register alone"
    );
}

#[tokio::test]
async fn bad_input_is_refused_in_one_line_and_writes_nothing() {
    let db = TestDb::migrated(SRID).await;
    let dir = tempfile::tempdir().expect("tempdir");
    let mut town = town(7, 12);
    let files = synth::write_town(&town, dir.path().join("town").as_path()).expect("town");
    let points = files.points.to_str().expect("utf-8 path");
    town.points.retain(|p| p.class != class::BUILDING);
    let bare = synth::write_town(&town, dir.path().join("bare").as_path()).expect("bare town");
    let client = db.connect().await;
    let nothing_written = || async {
        for table in [
            "footprint",
            "footprint_detected",
            "footprint_change",
            "detect_extent",
        ] {
            assert_eq!(
                count(&client, &format!("SELECT count(*) FROM tetto.{table}")).await,
                0,
                "a refused run wrote tetto.{table}"
            );
        }
    };
    let refused = |args: &[&str], says: &[&str]| {
        let out = db.tetto(args);
        let text = output_text(&out);
        assert!(!out.status.success(), "{args:?} was accepted: {text}");
        let errors: Vec<&str> = text.lines().filter(|l| l.contains("rror")).collect();
        assert_eq!(errors.len(), 1, "one line: {text}");
        for s in says {
            assert!(text.contains(s), "{args:?}: no '{s}' in: {text}");
        }
    };

    refused(
        &[
            "detect",
            "footprints",
            bare.points.to_str().expect("utf-8 path"),
        ],
        &["points.laz", "class 6", "nothing written"],
    );
    nothing_written().await;
    refused(
        &["detect", "footprints", points, "--bbox", "0,0,100,100"],
        &["points.laz", "--bbox"],
    );
    nothing_written().await;
    refused(
        &["detect", "footprints", points, "--mode", "add-misisng"],
        &["add-missing"],
    );
    refused(
        &["detect", "footprints", points, "--min-area", "0"],
        &["--min-area"],
    );
    nothing_written().await;

    let other = TestDb::migrated(2154).await;
    let out = other.tetto(&["detect", "footprints", points]);
    let text = output_text(&out);
    assert!(!out.status.success(), "{text}");
    assert!(
        text.contains("EPSG:28992") && text.contains("EPSG:2154"),
        "{text}"
    );
    let client = other.connect().await;
    assert_eq!(
        count(&client, "SELECT count(*) FROM tetto.footprint").await,
        0
    );
}

/// `tetto detect footprints ... | head`: the reader goes away before the report is
/// printed; tetto stops quietly, as a Unix tool does, not with an "internal error".
#[tokio::test]
async fn a_closed_stdout_ends_the_report_quietly() {
    let db = TestDb::migrated(SRID).await;
    let dir = tempfile::tempdir().expect("tempdir");
    let files = synth::write_town(&town(8, 6), dir.path()).expect("writing the town");
    let mut child = common::tetto_cmd()
        .env("DATABASE_URL", &db.url)
        .env("RUST_BACKTRACE", "1")
        .args(["detect", "footprints", "--mode", "report"])
        .arg(&files.points)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("running tetto");
    drop(child.stdout.take());
    let out = child.wait_with_output().expect("waiting for tetto");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        !stderr.contains("panicked") && !stderr.contains("internal error"),
        "{stderr}"
    );
}
