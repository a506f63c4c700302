//! `import points --points-mode reference` on the Delft data (`delft-3dfier-ahn3-bgt`):
//! the points stay in the LAZ files, the database keeps only where each footprint's
//! are, and `tetto work` reads them from the files. The models are byte for byte those
//! of a stored import; a file changed or gone since the import fails its buildings with
//! a line naming the file, and writes no model. The run report reads them too.

mod common;

use std::path::Path;

use common::{data, output_text, TestDb, DELFT};

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// Imports Delft's footprints and the given LAZ files with `mode`, builds the DTM from
/// them in the same pass, and works every job. The jobs get a solver time limit no
/// building reaches: under a loaded machine the default 2 s cut a large roof's program
/// short at a different point in each run (seen in CI), and the comparison is of the
/// points, not of the clock.
fn import_and_work(db: &TestDb, laz: &[&str], mode: &str) {
    common::import_delft_footprints(db);
    let mut points = vec![
        "import",
        "points",
        "--srid",
        "28992",
        "--dtm",
        "--points-mode",
        mode,
    ];
    points.extend_from_slice(laz);
    for args in [
        points,
        vec![
            "reprocess",
            "--all",
            "--params",
            r#"{"recon":{"ilp_time_limit_s":600}}"#,
        ],
        vec!["work", "--until-empty"],
    ] {
        let out = db.tetto(&args);
        assert!(out.status.success(), "{}", output_text(&out));
    }
}

/// Every building and surface row as text, without what differs between two runs of
/// the same model (timings, lease, row times) and with geometries as EWKB.
async fn models(db: &TestDb) -> (Vec<String>, Vec<String>) {
    let client = db.connect().await;
    let buildings = common::column(
        &client,
        "SELECT concat_ws(' ', b.ref, encode(ST_AsEWKB(b.geom), 'hex'),
                encode(ST_AsEWKB(b.geom_lod12), 'hex'), encode(ST_AsEWKB(b.geom_lod13), 'hex'),
                encode(ST_AsEWKB(b.geom_lod22), 'hex'),
                (to_jsonb(b) - ARRAY['geom', 'geom_lod12', 'geom_lod13', 'geom_lod22',
                                     'elapsed_ms', 'lease_token', 'updated_at'])::text)
         FROM tetto.building b ORDER BY b.ref",
    )
    .await;
    let surfaces = common::column(
        &client,
        "SELECT concat_ws(' ', b.ref, s.lod, s.face, s.kind, encode(ST_AsEWKB(s.geom), 'hex'),
                s.area, s.slope, s.azimuth)
         FROM tetto.surface s JOIN tetto.building b USING (footprint_id)
         ORDER BY b.ref, s.lod, s.face",
    )
    .await;
    (buildings, surfaces)
}

/// The last error of every job whose footprint has referenced points.
const REFERENCED_JOB_ERRORS: &str = "SELECT j.last_error FROM tetto.job j
    WHERE j.footprint_id IN (SELECT footprint_id FROM tetto.footprint_point_ref)";

async fn count(db: &TestDb, sql: &str) -> i64 {
    db.connect().await.query_one(sql, &[]).await.unwrap().get(0)
}

#[tokio::test]
async fn delft_models_from_points_left_in_the_files_are_those_of_stored_points() {
    if !common::have_data(DELFT) {
        return;
    }
    let laz = [
        data(&format!("{DELFT}/ahn3/ahn3_cropped_1.laz")),
        data(&format!("{DELFT}/ahn3/ahn3_cropped_2.laz")),
    ];
    let laz = [s(&laz[0]), s(&laz[1])];
    let stored = TestDb::migrated(28992).await;
    let referenced = TestDb::migrated(28992).await;
    import_and_work(&stored, &laz, "stored");
    import_and_work(&referenced, &laz, "reference");

    assert_eq!(
        count(&referenced, "SELECT count(*) FROM tetto.footprint_points").await,
        0,
        "no point is stored"
    );
    let kept = "SELECT sum(points_kept)::bigint FROM tetto.point_file";
    assert_eq!(count(&referenced, kept).await, count(&stored, kept).await);
    assert_eq!(
        count(
            &referenced,
            "SELECT count(*) FROM tetto.job WHERE state <> 'done'"
        )
        .await,
        0
    );

    let (a, b) = (models(&stored).await, models(&referenced).await);
    assert_eq!(a.0.len(), 160, "a building for every footprint");
    assert!(a.1.len() > 1000, "{} surfaces", a.1.len());
    for (x, y) in a.0.iter().zip(&b.0) {
        assert_eq!(x, y, "building rows differ");
    }
    assert_eq!(a.0.len(), b.0.len());
    assert_eq!(a.1, b.1, "surface rows differ");

    // The run report pictures the worst buildings with their points, read from the files.
    let dir = tempfile::tempdir().unwrap();
    let page = dir.path().join("report.html");
    let out = referenced.tetto(&["report", s(&page)]);
    assert!(out.status.success(), "{}", output_text(&out));
    let page = std::fs::read_to_string(&page).unwrap();
    for i in 1..=tetto::io::report::WORST {
        let open = format!("<figure id=\"worst-{i}\">");
        let at = page
            .find(&open)
            .unwrap_or_else(|| panic!("no figure worst-{i}"));
        let end = page[at..].find("</figure>").expect("a closed figure") + at;
        let circles = page[at..end].matches("<circle").count();
        assert!(circles >= 10, "worst-{i} draws {circles} points");
    }

    // Imported again as stored points, a file's references go, and its points come in.
    let out = referenced.tetto(&["import", "points", "--srid", "28992", laz[0]]);
    assert!(out.status.success(), "{}", output_text(&out));
    let refs_of_first = "SELECT count(*) FROM tetto.footprint_point_ref r
        JOIN tetto.point_file f ON f.id = r.file_id WHERE f.points_mode = 'stored'";
    assert_eq!(count(&referenced, refs_of_first).await, 0);
    assert!(count(&referenced, "SELECT count(*) FROM tetto.footprint_points").await > 0);
}

#[tokio::test]
async fn a_referenced_file_changed_or_gone_fails_its_buildings_naming_the_file() {
    if !common::have_data(DELFT) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("ahn3_cropped_1.laz");
    std::fs::copy(data(&format!("{DELFT}/ahn3/ahn3_cropped_1.laz")), &copy).unwrap();
    let db = TestDb::migrated(28992).await;
    common::import_delft_footprints(&db);
    let out = db.tetto(&[
        "import",
        "points",
        "--srid",
        "28992",
        "--points-mode",
        "reference",
        s(&copy),
    ]);
    assert!(out.status.success(), "{}", output_text(&out));
    let with_points = count(
        &db,
        "SELECT count(DISTINCT footprint_id) FROM tetto.footprint_point_ref",
    )
    .await;
    assert!(
        with_points > 50,
        "{with_points} footprints have referenced points"
    );

    // Changed: a byte more. Permanent: the file is not what was imported.
    let mut bytes = std::fs::read(&copy).unwrap();
    bytes.push(0);
    std::fs::write(&copy, &bytes).unwrap();
    let out = db.tetto(&["work", "--until-empty"]);
    assert!(out.status.success(), "{}", output_text(&out));
    let client = db.connect().await;
    let failed: Vec<Option<String>> = common::column(&client, REFERENCED_JOB_ERRORS).await;
    assert_eq!(failed.len() as i64, with_points);
    let copy_name = copy.canonicalize().unwrap().display().to_string();
    for e in failed {
        let e = e.expect("a failed job says why");
        assert!(
            e.contains(&copy_name) && e.contains("changed since it was imported"),
            "{e}"
        );
    }
    assert_eq!(
        count(
            &db,
            "SELECT count(*) FROM tetto.building WHERE footprint_id IN (SELECT footprint_id FROM tetto.footprint_point_ref)"
        )
        .await,
        0,
        "no model from a changed file"
    );

    // Gone: may come back (a share not mounted), so retried, then failed, saying so.
    std::fs::remove_file(&copy).unwrap();
    let out = db.tetto(&["reprocess", "--all"]);
    assert!(out.status.success(), "{}", output_text(&out));
    let out = db.tetto(&["work", "--until-empty", "--max-attempts", "1"]);
    assert!(out.status.success(), "{}", output_text(&out));
    let errors: Vec<Option<String>> = common::column(&client, REFERENCED_JOB_ERRORS).await;
    assert_eq!(errors.len() as i64, with_points);
    for e in errors {
        let e = e.unwrap_or_default();
        assert!(
            e.contains(&copy_name) && e.contains("every worker must see the file"),
            "{e}"
        );
    }

    // Mounted elsewhere on this worker: told where, it reads the file there.
    let elsewhere = tempfile::tempdir().unwrap();
    std::fs::copy(
        data(&format!("{DELFT}/ahn3/ahn3_cropped_1.laz")),
        elsewhere.path().join("ahn3_cropped_1.laz"),
    )
    .unwrap();
    let imported_dir = Path::new(&copy_name)
        .parent()
        .unwrap()
        .display()
        .to_string();
    let root = format!("{imported_dir}={}", elsewhere.path().display());
    let typo = format!("{imported_dir}={}/no-such-dir", elsewhere.path().display());
    let out = db.tetto(&["work", "--until-empty", "--points-root", &typo]);
    assert!(!out.status.success(), "a TO that is not there is refused");
    assert!(
        output_text(&out).contains("no-such-dir"),
        "{}",
        output_text(&out)
    );
    // The copy has another mtime than the imported file: imported again, then moved.
    let moved = elsewhere.path().join("ahn3_cropped_1.laz");
    std::fs::copy(&moved, &copy).unwrap();
    let out = db.tetto(&[
        "import",
        "points",
        "--srid",
        "28992",
        "--points-mode",
        "reference",
        s(&copy),
    ]);
    assert!(out.status.success(), "{}", output_text(&out));
    std::fs::rename(&copy, &moved).unwrap();
    let out = db.tetto(&["work", "--until-empty", "--points-root", &root]);
    assert!(out.status.success(), "{}", output_text(&out));
    let states: Vec<(String, Option<String>)> = client
        .query(
            "SELECT j.state::text, j.last_error FROM tetto.job j
             WHERE j.footprint_id IN (SELECT footprint_id FROM tetto.footprint_point_ref)
               AND NOT EXISTS (SELECT 1 FROM tetto.building b WHERE b.footprint_id = j.footprint_id)",
            &[],
        )
        .await
        .unwrap()
        .iter()
        .map(|r| (r.get(0), r.get(1)))
        .collect();
    // Footprints at the tile's edge with a point or two of it fail for that alone.
    assert!(states.len() <= 2, "footprints without a model: {states:?}");
    for (state, e) in &states {
        let e = e.as_deref().unwrap_or_default();
        assert!(
            state == "failed" && e.contains("no usable roof points"),
            "{state}: {e}"
        );
    }
}
