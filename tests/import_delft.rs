//! `tetto import footprints|points` on the Delft data (`delft-3dfier-ahn3-bgt`): 160 BGT
//! footprints with their BAG ids, re-imports that change nothing or exactly one
//! footprint, the LAZ without a CRS refused until `--srid 28992`, and the class-6 points
//! stored per footprint checked against an independent `ST_Contains` count over the
//! points read here with the `las` crate.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use common::{data, output_text, TestDb};

const DELFT: &str = "delft-3dfier-ahn3-bgt";
const REF_FIELD: &str = "identificatiebagpnd";

fn gpkg() -> PathBuf {
    data(&format!("{DELFT}/footprints_bgt_pand.gpkg"))
}

fn geojson() -> PathBuf {
    data(&format!("{DELFT}/footprints_bgt_pand.geojson"))
}

fn laz_files() -> Vec<PathBuf> {
    vec![
        data(&format!("{DELFT}/ahn3/ahn3_cropped_1.laz")),
        data(&format!("{DELFT}/ahn3/ahn3_cropped_2.laz")),
    ]
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// The refs of the GeoJSON version of the footprints, read independently of tetto.
fn geojson_refs() -> Vec<String> {
    let text = std::fs::read_to_string(geojson()).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let mut refs: Vec<String> = v["features"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["properties"][REF_FIELD].as_str().unwrap().to_string())
        .collect();
    refs.sort();
    refs
}

async fn count(client: &tokio_postgres::Client, sql: &str) -> i64 {
    client.query_one(sql, &[]).await.unwrap().get(0)
}

/// ref -> updated_at (as text, microseconds) of every footprint.
async fn updated_at(client: &tokio_postgres::Client) -> BTreeMap<String, String> {
    client
        .query(
            "SELECT ref, updated_at::text FROM tetto.footprint ORDER BY ref",
            &[],
        )
        .await
        .unwrap()
        .iter()
        .map(|r| (r.get(0), r.get(1)))
        .collect()
}

/// ref -> job state of every footprint.
async fn job_states(client: &tokio_postgres::Client) -> BTreeMap<String, String> {
    client
        .query(
            "SELECT f.ref, j.state::text FROM tetto.footprint f JOIN tetto.job j ON j.footprint_id = f.id ORDER BY 1",
            &[],
        )
        .await
        .unwrap()
        .iter()
        .map(|r| (r.get(0), r.get(1)))
        .collect()
}

fn import_gpkg(db: &TestDb) -> String {
    let out = db.tetto(&["import", "footprints", s(&gpkg()), "--ref-field", REF_FIELD]);
    assert!(out.status.success(), "{}", output_text(&out));
    String::from_utf8_lossy(&out.stdout).to_string()
}

#[tokio::test]
async fn delft_footprints_land_with_their_bag_ids_and_a_reimport_changes_nothing() {
    if !common::have_data(DELFT) {
        return;
    }
    let db = TestDb::migrated(28992).await;
    let client = db.connect().await;
    let stdout = import_gpkg(&db);
    assert!(
        stdout.contains("160 new, 0 updated, 0 unchanged"),
        "first import: {stdout}"
    );

    let refs: Vec<String> = client
        .query("SELECT ref FROM tetto.footprint ORDER BY ref", &[])
        .await
        .unwrap()
        .iter()
        .map(|r| r.get(0))
        .collect();
    assert_eq!(refs.len(), 160);
    assert_eq!(
        refs,
        geojson_refs(),
        "refs are the identificatiebagpnd values"
    );
    assert_eq!(
        count(
            &client,
            "SELECT count(*) FROM tetto.job WHERE state = 'pending'"
        )
        .await,
        160
    );
    assert_eq!(count(&client, "SELECT count(*) FROM tetto.job").await, 160);
    assert_eq!(
        count(
            &client,
            "SELECT count(*) FROM tetto.footprint WHERE NOT st_isvalid(geom) OR st_srid(geom) <> 28992"
        )
        .await,
        0
    );

    let before = updated_at(&client).await;
    // The jobs are done now: an unchanged re-import must not queue them again.
    client
        .execute("UPDATE tetto.job SET state = 'done'", &[])
        .await
        .unwrap();
    let stdout = import_gpkg(&db);
    assert!(
        stdout.contains("0 new, 0 updated, 160 unchanged"),
        "re-import: {stdout}"
    );
    assert_eq!(updated_at(&client).await, before, "updated_at left alone");
    assert_eq!(
        count(
            &client,
            "SELECT count(*) FROM tetto.job WHERE state = 'done'"
        )
        .await,
        160,
        "an unchanged re-import queues nothing"
    );
}

#[tokio::test]
async fn delft_one_changed_geometry_updates_and_queues_exactly_that_footprint() {
    if !common::have_data(DELFT) {
        return;
    }
    let db = TestDb::migrated(28992).await;
    let client = db.connect().await;
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(geojson()).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let original = dir.path().join("footprints.geojson");
    std::fs::write(&original, serde_json::to_vec(&v).unwrap()).unwrap();

    let out = db.tetto(&[
        "import",
        "footprints",
        s(&original),
        "--ref-field",
        REF_FIELD,
    ]);
    assert!(out.status.success(), "{}", output_text(&out));
    client
        .execute("UPDATE tetto.job SET state = 'done'", &[])
        .await
        .unwrap();
    let before = updated_at(&client).await;

    // Shift feature 7 by 0.25 m east: still valid, a different geometry.
    let feature = &mut v["features"][7];
    let changed_ref = feature["properties"][REF_FIELD]
        .as_str()
        .unwrap()
        .to_string();
    for ring in feature["geometry"]["coordinates"].as_array_mut().unwrap() {
        for c in ring.as_array_mut().unwrap() {
            let x = c[0].as_f64().unwrap();
            c[0] = serde_json::json!(x + 0.25);
        }
    }
    let changed = dir.path().join("footprints_changed.geojson");
    std::fs::write(&changed, serde_json::to_vec(&v).unwrap()).unwrap();
    let old_x: f64 = client
        .query_one(
            "SELECT st_xmin(geom) FROM tetto.footprint WHERE ref = $1",
            &[&changed_ref],
        )
        .await
        .unwrap()
        .get(0);

    let out = db.tetto(&[
        "import",
        "footprints",
        s(&changed),
        "--ref-field",
        REF_FIELD,
    ]);
    assert!(out.status.success(), "{}", output_text(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("0 new, 1 updated, 159 unchanged"),
        "{stdout}"
    );

    let after = updated_at(&client).await;
    let moved: Vec<&String> = after
        .iter()
        .filter(|(r, t)| before.get(*r) != Some(t))
        .map(|(r, _)| r)
        .collect();
    assert_eq!(moved, vec![&changed_ref], "only its updated_at moves");
    let new_x: f64 = client
        .query_one(
            "SELECT st_xmin(geom) FROM tetto.footprint WHERE ref = $1",
            &[&changed_ref],
        )
        .await
        .unwrap()
        .get(0);
    assert!((new_x - old_x - 0.25).abs() < 1e-6, "{old_x} -> {new_x}");

    let states = job_states(&client).await;
    let pending: Vec<&String> = states
        .iter()
        .filter(|(_, st)| st.as_str() == "pending")
        .map(|(r, _)| r)
        .collect();
    assert_eq!(pending, vec![&changed_ref], "only its job is pending again");
    assert_eq!(states.len(), 160);
}

#[tokio::test]
async fn delft_laz_without_a_crs_is_refused_without_srid_and_nothing_is_stored() {
    if !common::have_data(DELFT) {
        return;
    }
    let db = TestDb::migrated(28992).await;
    import_gpkg(&db);
    let files = laz_files();
    let mut args = vec!["import", "points"];
    args.extend(files.iter().map(|p| s(p)));
    let out = db.tetto(&args);
    assert!(!out.status.success(), "{}", output_text(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("--srid"), "{}", output_text(&out));
    assert!(!stderr.contains("panicked"), "{}", output_text(&out));
    let client = db.connect().await;
    assert_eq!(
        count(&client, "SELECT count(*) FROM tetto.footprint_points").await,
        0
    );
    assert_eq!(
        count(&client, "SELECT count(*) FROM tetto.point_file").await,
        0
    );
}

/// Creates `table(x, y)` holding the points given, x and y rounded to the millimetre
/// (both sides of the comparison round the same way, so a point on a footprint's
/// boundary is judged identically).
async fn load_points(client: &tokio_postgres::Client, table: &str, xs: &[f64], ys: &[f64]) {
    client
        .batch_execute(&format!(
            "CREATE TEMP TABLE {table} (fid bigint, x float8, y float8)"
        ))
        .await
        .unwrap();
    for (cx, cy) in xs.chunks(100_000).zip(ys.chunks(100_000)) {
        let cx: Vec<f64> = cx.iter().map(|v| mm(*v)).collect();
        let cy: Vec<f64> = cy.iter().map(|v| mm(*v)).collect();
        client
            .execute(
                &format!(
                    "INSERT INTO {table} (x, y) SELECT * FROM unnest($1::float8[], $2::float8[])"
                ),
                &[&cx, &cy],
            )
            .await
            .unwrap();
    }
}

fn mm(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

#[tokio::test]
async fn delft_class6_points_stored_per_footprint_match_an_independent_st_contains_count() {
    if !common::have_data(DELFT) {
        return;
    }
    let db = TestDb::migrated(28992).await;
    import_gpkg(&db);
    let files = laz_files();
    let mut args = vec!["import", "points", "--srid", "28992"];
    args.extend(files.iter().map(|p| s(p)));
    let out = db.tetto(&args);
    assert!(out.status.success(), "{}", output_text(&out));
    let stdout = String::from_utf8_lossy(&out.stdout).replace([',', '_'], "");
    assert!(
        stdout.contains("848942 points read"),
        "{}",
        output_text(&out)
    );

    let client = db.connect().await;

    // Independent: every class-6 point of both files, read with the las crate.
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    for f in &files {
        let mut reader = las::Reader::from_path(f).unwrap();
        let pd = reader.read_all().unwrap();
        for ((x, y), c) in pd.x().zip(pd.y()).zip(pd.classification()) {
            if c == 6 {
                xs.push(x);
                ys.push(y);
            }
        }
    }
    assert_eq!(xs.len(), 280_065, "class-6 points in the two files");
    load_points(&client, "all_building_points", &xs, &ys).await;
    client
        .batch_execute(
            "ALTER TABLE all_building_points ADD COLUMN g geometry(Point, 28992);
             UPDATE all_building_points SET g = st_setsrid(st_point(x, y), 28992);
             CREATE INDEX ON all_building_points USING gist (g);
             ANALYZE all_building_points;",
        )
        .await
        .unwrap();
    let expected: BTreeMap<i64, i64> = client
        .query(
            "SELECT f.id, count(*) FROM tetto.footprint f JOIN all_building_points p
               ON st_contains(f.geom, p.g) GROUP BY f.id ORDER BY f.id",
            &[],
        )
        .await
        .unwrap()
        .iter()
        .map(|r| (r.get(0), r.get(1)))
        .collect();

    // Stored: decode tetto.footprint_points, keep class 6, count those strictly inside.
    let stored_rows = client
        .query(
            "SELECT footprint_id, ox, oy, oz, npoints, data FROM tetto.footprint_points",
            &[],
        )
        .await
        .unwrap();
    let (mut fids, mut sx, mut sy) = (Vec::new(), Vec::new(), Vec::new());
    for r in &stored_rows {
        let fid: i64 = r.get(0);
        let origin = [r.get(1), r.get(2), r.get(3)];
        let n: i32 = r.get(4);
        let bytes: Vec<u8> = r.get(5);
        let mut pts = Vec::new();
        tetto::db::points::unpack_into(origin, n as usize, &bytes, &mut pts).unwrap();
        for p in pts.iter().filter(|p| p.class == 6) {
            fids.push(fid);
            sx.push(mm(p.x));
            sy.push(mm(p.y));
        }
    }
    client
        .batch_execute("CREATE TEMP TABLE stored_points (fid bigint, x float8, y float8)")
        .await
        .unwrap();
    client
        .execute(
            "INSERT INTO stored_points SELECT * FROM unnest($1::int8[], $2::float8[], $3::float8[])",
            &[&fids, &sx, &sy],
        )
        .await
        .unwrap();
    let got: BTreeMap<i64, i64> = client
        .query(
            "SELECT p.fid, count(*) FROM stored_points p JOIN tetto.footprint f ON f.id = p.fid
              WHERE st_contains(f.geom, st_setsrid(st_point(p.x, p.y), 28992))
              GROUP BY p.fid ORDER BY p.fid",
            &[],
        )
        .await
        .unwrap()
        .iter()
        .map(|r| (r.get(0), r.get(1)))
        .collect();
    assert!(
        expected.len() > 140,
        "most footprints have building points: {}",
        expected.len()
    );
    let total: i64 = expected.values().sum();
    assert!(total > 70_000, "{total} class-6 points inside footprints");
    let diffs: Vec<(i64, Option<&i64>, Option<&i64>)> = expected
        .keys()
        .chain(got.keys())
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .filter(|id| expected.get(id) != got.get(id))
        .map(|id| (*id, expected.get(id), got.get(id)))
        .take(10)
        .collect();
    assert!(
        diffs.is_empty(),
        "footprint id, independent count, stored count: {diffs:?}"
    );

    // Re-importing one file replaces its points and queues its footprints again.
    let rows_before = count(&client, "SELECT count(*) FROM tetto.footprint_points").await;
    let points_before = count(
        &client,
        "SELECT sum(npoints)::bigint FROM tetto.footprint_points",
    )
    .await;
    client
        .execute("UPDATE tetto.job SET state = 'done'", &[])
        .await
        .unwrap();
    let out = db.tetto(&["import", "points", "--srid", "28992", s(&files[1])]);
    assert!(out.status.success(), "{}", output_text(&out));
    assert_eq!(
        count(&client, "SELECT count(*) FROM tetto.footprint_points").await,
        rows_before,
        "replace, not append"
    );
    assert_eq!(
        count(
            &client,
            "SELECT sum(npoints)::bigint FROM tetto.footprint_points"
        )
        .await,
        points_before
    );
    assert_eq!(
        count(&client, "SELECT count(*) FROM tetto.point_file").await,
        2
    );
    let with_points_of_file2 = count(
        &client,
        "SELECT count(DISTINCT footprint_id) FROM tetto.footprint_points fp
           JOIN tetto.point_file pf ON pf.id = fp.file_id WHERE pf.path LIKE '%ahn3_cropped_2.laz'",
    )
    .await;
    assert!(with_points_of_file2 > 0);
    assert_eq!(
        count(
            &client,
            "SELECT count(*) FROM tetto.job j WHERE state = 'pending' AND j.footprint_id IN (
               SELECT footprint_id FROM tetto.footprint_points fp
                 JOIN tetto.point_file pf ON pf.id = fp.file_id WHERE pf.path LIKE '%ahn3_cropped_2.laz')"
        )
        .await,
        with_points_of_file2,
        "the footprints with points of the re-imported file are queued again"
    );
    assert_eq!(
        count(
            &client,
            "SELECT count(*) FROM tetto.job WHERE state = 'pending'"
        )
        .await,
        with_points_of_file2,
        "and no others"
    );
}

/// The DTM tiles (file name and raster, hex) and every footprint's stored points (per
/// ref, the chunks' digests by file path and chunk) of a database.
async fn dtm_and_points(client: &tokio_postgres::Client) -> (Vec<String>, Vec<String>) {
    let dtm = common::column(
        client,
        "SELECT filename || ' ' || md5(rast::text) FROM tetto.dtm
         ORDER BY filename, ST_UpperLeftX(rast), ST_UpperLeftY(rast)",
    )
    .await;
    let points = common::column(
        client,
        "SELECT f.ref || ' ' || string_agg(md5(p.data), ',' ORDER BY pf.path, p.chunk)
         FROM tetto.footprint_points p
         JOIN tetto.footprint f ON f.id = p.footprint_id
         JOIN tetto.point_file pf ON pf.id = p.file_id
         GROUP BY f.ref ORDER BY f.ref",
    )
    .await;
    (dtm, points)
}

#[tokio::test]
async fn delft_points_with_dtm_store_what_the_two_imports_store() {
    if !common::have_data(DELFT) {
        return;
    }
    let files = laz_files();
    let named: Vec<&str> = files.iter().map(|p| s(p)).collect();

    // One pass: the points and the DTM of their ground.
    let once = TestDb::migrated(28992).await;
    import_gpkg(&once);
    let mut args = vec!["import", "points", "--srid", "28992", "--dtm"];
    args.extend(&named);
    let out = once.tetto(&args);
    assert!(out.status.success(), "{}", output_text(&out));
    let stdout = String::from_utf8_lossy(&out.stdout).replace([',', '_'], "");
    assert!(
        stdout.contains("848942 points read"),
        "{}",
        output_text(&out)
    );
    assert!(
        stdout.contains("ground points (class 2)") && stdout.contains("stored in tetto.dtm"),
        "{}",
        output_text(&out)
    );

    // Two passes: `import dtm --from-points`, then `import points`.
    let twice = TestDb::migrated(28992).await;
    import_gpkg(&twice);
    let mut args = vec!["import", "dtm", "--from-points", "--srid", "28992"];
    args.extend(&named);
    let out = twice.tetto(&args);
    assert!(out.status.success(), "{}", output_text(&out));
    let mut args = vec!["import", "points", "--srid", "28992"];
    args.extend(&named);
    let out = twice.tetto(&args);
    assert!(out.status.success(), "{}", output_text(&out));

    let (dtm_once, points_once) = dtm_and_points(&once.connect().await).await;
    let (dtm_twice, points_twice) = dtm_and_points(&twice.connect().await).await;
    assert!(!dtm_once.is_empty() && !points_once.is_empty());
    assert_eq!(dtm_once, dtm_twice, "the same DTM tiles, byte for byte");
    assert_eq!(points_once, points_twice, "the same points per footprint");
}

#[test]
fn a_dtm_cell_that_is_no_size_is_refused_before_anything_is_read() {
    for bad in ["0", "-1", "nan", "1e9"] {
        let out = common::tetto_cmd()
            .args([
                "import",
                "points",
                "--dtm",
                &format!("--dtm-cell={bad}"),
                "no-such.laz",
            ])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success() && err.contains("--dtm-cell"),
            "{bad}: {err}"
        );
    }
    let out = common::tetto_cmd()
        .args(["import", "points", "--dtm-cell", "1", "no-such.laz"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("--dtm"), "{err}");
}
