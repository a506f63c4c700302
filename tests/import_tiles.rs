//! `tetto import points` over tile sets: a tile index and a directory tree holding the
//! Delft (`delft-3dfier-ahn3-bgt`) and Amsterdam-West (`amsterdam-ahn-bag-bgt`) AHN
//! tiles, plus small LAS files written here away from every footprint.
//!
//! What must hold: only the tiles that touch a footprint are read, and an index tile
//! away from them is never opened (the index lists a file that is not LAS and one that
//! does not exist there: opening either would fail the import); a rerun skips every
//! file it imported, changing no row; a footprint import that makes new tiles touch
//! makes exactly those tiles read on the next run; a file whose modification time
//! changes is read again; `--force` reads everything again and leaves the same rows
//! (no duplicates).

mod common;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use common::{data, output_text, TestDb};
use tetto::import::{PointConfig, PointImport};

const DELFT: &str = "delft-3dfier-ahn3-bgt";
const AMS: &str = "amsterdam-ahn-bag-bgt";
const DELFT_POINTS: u64 = 640_510 + 208_432;
const AMS_POINTS: u64 = 43_536 + 45_345;

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

fn delft_tiles() -> [PathBuf; 2] {
    [
        data(&format!("{DELFT}/ahn3/ahn3_cropped_1.laz")),
        data(&format!("{DELFT}/ahn3/ahn3_cropped_2.laz")),
    ]
}

fn ams_tiles() -> [PathBuf; 2] {
    [
        data(&format!("{AMS}/ahn/ahn_2386_9702.laz")),
        data(&format!("{AMS}/ahn/ahn_2397_9705.laz")),
    ]
}

/// The 2D bounds in a LAS header, read with the las crate (not with tetto).
fn header_box(p: &Path) -> [f64; 4] {
    let b = las::Reader::from_path(p).unwrap().header().bounds();
    [b.min.x, b.min.y, b.max.x, b.max.y]
}

/// A LAS 1.2 file (point format 0, no CRS record, like the AHN tiles here) holding
/// `n` building points on a diagonal from `(x, y)`.
fn write_las(path: &Path, x: f64, y: f64, n: usize) {
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d).unwrap();
    }
    let mut b = las::Builder::from((1, 2));
    b.point_format = las::point::Format::new(0).unwrap();
    let t = |offset: f64| las::Transform {
        scale: 0.001,
        offset,
    };
    b.transforms = las::Vector {
        x: t(x.floor()),
        y: t(y.floor()),
        z: t(0.0),
    };
    let mut w = las::Writer::from_path(path, b.into_header().unwrap()).unwrap();
    for i in 0..n {
        let d = i as f64 * 0.01;
        w.write_point(las::Point {
            x: x + d,
            y: y + d,
            z: 10.0,
            classification: las::point::Classification::Building,
            ..Default::default()
        })
        .unwrap();
    }
    w.close().unwrap();
}

fn link(target: &Path, link: &Path) {
    std::fs::create_dir_all(link.parent().unwrap()).unwrap();
    std::os::unix::fs::symlink(target, link).unwrap();
}

/// A GeoJSON tile index (EPSG:28992) of `(location, box)` tiles, path field `location`.
fn write_index(path: &Path, tiles: &[(&str, [f64; 4])]) {
    let features: Vec<serde_json::Value> = tiles
        .iter()
        .map(|(loc, [x0, y0, x1, y1])| {
            serde_json::json!({
                "type": "Feature",
                "properties": {"location": loc, "unit": "x"},
                "geometry": {"type": "Polygon", "coordinates": [[[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]]]}
            })
        })
        .collect();
    let doc = serde_json::json!({
        "type": "FeatureCollection",
        "crs": {"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::28992"}},
        "features": features,
    });
    std::fs::write(path, serde_json::to_vec(&doc).unwrap()).unwrap();
}

async fn count(db: &TestDb, sql: &str) -> i64 {
    db.connect().await.query_one(sql, &[]).await.unwrap().get(0)
}

/// Rows and contents of the point tables and the queue.
async fn fingerprint(db: &TestDb) -> String {
    db.connect()
        .await
        .query_one(
            "SELECT concat_ws(' | ',
               (SELECT count(*) FROM tetto.footprint_points),
               (SELECT sum(npoints) FROM tetto.footprint_points),
               (SELECT count(*) FROM tetto.point_file),
               (SELECT md5(coalesce(string_agg(concat_ws(',', footprint_id, file_id, chunk, npoints, md5(data)), ';' ORDER BY footprint_id, file_id, chunk), '')) FROM tetto.footprint_points),
               (SELECT md5(coalesce(string_agg(concat_ws(',', id, path, size_bytes, point_count, points_kept, mtime, buffer_m, imported_at), ';' ORDER BY id), '')) FROM tetto.point_file),
               (SELECT md5(coalesce(string_agg(concat_ws(',', footprint_id, state, updated_at), ';' ORDER BY footprint_id), '')) FROM tetto.job))",
            &[],
        )
        .await
        .unwrap()
        .get(0)
}

/// `tetto import points --srid 28992 ARGS...`, which must succeed; its stdout.
fn import_points(db: &TestDb, args: &[&str]) -> String {
    let mut all = vec!["import", "points", "--srid", "28992"];
    all.extend_from_slice(args);
    let out = db.tetto(&all);
    assert!(out.status.success(), "{all:?}: {}", output_text(&out));
    String::from_utf8_lossy(&out.stdout).to_string()
}

fn import_footprints(db: &TestDb, args: &[&str]) {
    let mut all = vec!["import", "footprints"];
    all.extend_from_slice(args);
    let out = db.tetto(&all);
    assert!(out.status.success(), "{all:?}: {}", output_text(&out));
}

fn canonical(p: &Path) -> String {
    std::fs::canonicalize(p).unwrap().display().to_string()
}

async fn point_file_paths(db: &TestDb) -> Vec<String> {
    db.connect()
        .await
        .query("SELECT path FROM tetto.point_file ORDER BY path", &[])
        .await
        .unwrap()
        .iter()
        .map(|r| r.get(0))
        .collect()
}

fn sorted(mut v: Vec<String>) -> Vec<String> {
    v.sort();
    v
}

/// Amsterdam-West's BAG footprints, numbered in file order (they carry no id).
fn import_amsterdam_footprints(db: &TestDb) {
    import_footprints(
        db,
        &[
            s(&data(&format!("{AMS}/footprints_bag.geojson"))),
            "--index-as-ref",
        ],
    );
}

#[tokio::test]
async fn tile_index_opens_only_the_tiles_under_footprints_and_a_rerun_skips_them_all() {
    if !common::have_data(DELFT) || !common::have_data(AMS) {
        return;
    }
    let db = TestDb::migrated(28992).await;
    import_footprints(
        &db,
        &[
            s(&data(&format!("{DELFT}/footprints_bgt_pand.gpkg"))),
            "--ref-field",
            "identificatiebagpnd",
        ],
    );
    let dir = tempfile::tempdir().unwrap();
    let [d1, d2] = delft_tiles();
    let [a1, a2] = ams_tiles();
    // One Delft tile by a relative path (through a link), resolved against the index.
    link(&d1, &dir.path().join("tiles/delft_1.laz"));
    // Two decoys far from everything: opening either would fail the import.
    std::fs::write(dir.path().join("decoy.laz"), b"not a point cloud").unwrap();
    let index = dir.path().join("index.geojson");
    write_index(
        &index,
        &[
            ("tiles/delft_1.laz", header_box(&d1)),
            (s(&d2), header_box(&d2)),
            (s(&a1), header_box(&a1)),
            (s(&a2), header_box(&a2)),
            ("decoy.laz", [150_000.0, 400_000.0, 151_000.0, 401_250.0]),
            ("absent.laz", [151_000.0, 400_000.0, 152_000.0, 401_250.0]),
        ],
    );
    let cfg = PointConfig {
        tile_index: Some(index.clone()),
        srid: Some(28992),
        ..PointConfig::new(vec![])
    };
    let first: PointImport = tetto::import::points(&db.target, &cfg, Arc::new(()))
        .await
        .unwrap();
    assert_eq!(first.listed, 6);
    assert_eq!(first.opened, 2, "only the Delft tiles touch footprints");
    assert_eq!(first.files.len(), 2);
    assert_eq!(
        first.files.iter().map(|f| f.read).sum::<u64>(),
        DELFT_POINTS
    );
    let mut outside = first.skipped_outside.clone();
    outside.sort();
    assert_eq!(
        outside,
        sorted(vec![
            s(&a1).into(),
            s(&a2).into(),
            s(&dir.path().join("decoy.laz")).into(),
            s(&dir.path().join("absent.laz")).into(),
        ])
        .into_iter()
        .map(PathBuf::from)
        .collect::<Vec<_>>()
    );
    assert!(first.skipped_done.is_empty());
    assert_eq!(
        point_file_paths(&db).await,
        sorted(vec![canonical(&d1), canonical(&d2)]),
        "stored under their canonical paths"
    );
    let stored_first = count(&db, "SELECT count(*) FROM tetto.footprint_points").await;
    assert!(stored_first > 160, "{stored_first} chunks");

    // A rerun opens nothing and changes nothing, jobs included.
    db.connect()
        .await
        .execute("UPDATE tetto.job SET state = 'done'", &[])
        .await
        .unwrap();
    let before = fingerprint(&db).await;
    let index_arg = ["--tile-index", s(&index)];
    let out = import_points(&db, &index_arg);
    assert!(out.contains("0 of 6 files opened"), "{out}");
    assert!(out.contains("2 files already imported, skipped"), "{out}");
    assert!(out.contains("4 files away from every footprint"), "{out}");
    assert!(out.contains("0 files: 0 points read"), "{out}");
    assert!(!out.contains("added or changed"), "{out}");
    assert_eq!(fingerprint(&db).await, before, "a rerun changes no row");

    // Amsterdam's footprints make its two tiles touch: the next run reads exactly those.
    import_amsterdam_footprints(&db);
    let out = import_points(&db, &index_arg);
    assert!(out.contains("2 of 6 files opened"), "{out}");
    assert!(out.contains("2 files already imported, skipped"), "{out}");
    assert!(out.contains("2 files away from every footprint"), "{out}");
    assert!(
        out.contains(&format!("2 files: {AMS_POINTS} points read")),
        "{out}"
    );
    assert_eq!(
        point_file_paths(&db).await,
        sorted(vec![
            canonical(&d1),
            canonical(&d2),
            canonical(&a1),
            canonical(&a2)
        ])
    );
    assert_eq!(
        count(&db, "SELECT count(*) FROM tetto.job WHERE state = 'done'").await,
        160,
        "Delft's jobs stay done: its tiles were not read again"
    );

    // --force reads all four again and leaves the same rows.
    db.connect()
        .await
        .execute("UPDATE tetto.job SET state = 'done'", &[])
        .await
        .unwrap();
    let before = count(&db, "SELECT count(*) FROM tetto.footprint_points").await;
    let points_before = count(
        &db,
        "SELECT sum(npoints)::bigint FROM tetto.footprint_points",
    )
    .await;
    let ids_before = count(&db, "SELECT sum(id)::bigint FROM tetto.point_file").await;
    let out = import_points(&db, &["--tile-index", s(&index), "--force"]);
    assert!(out.contains("4 of 6 files opened"), "{out}");
    assert!(
        out.contains(&format!(
            "4 files: {} points read",
            DELFT_POINTS + AMS_POINTS
        )),
        "{out}"
    );
    assert!(!out.contains("already imported"), "{out}");
    assert_eq!(
        count(&db, "SELECT count(*) FROM tetto.footprint_points").await,
        before,
        "no duplicates"
    );
    assert_eq!(
        count(
            &db,
            "SELECT sum(npoints)::bigint FROM tetto.footprint_points"
        )
        .await,
        points_before
    );
    assert_eq!(
        count(&db, "SELECT sum(id)::bigint FROM tetto.point_file").await,
        ids_before,
        "the same point_file rows, replaced"
    );
    assert_eq!(
        count(
            &db,
            "SELECT count(*) FROM tetto.job WHERE state = 'pending'"
        )
        .await,
        count(
            &db,
            "SELECT count(DISTINCT footprint_id) FROM tetto.footprint_points"
        )
        .await,
        "--force queues every footprint with points again"
    );
}

#[tokio::test]
async fn directory_tiles_away_from_footprints_are_not_read_and_a_touched_file_is_read_again() {
    if !common::have_data(AMS) {
        return;
    }
    let db = TestDb::migrated(28992).await;
    import_amsterdam_footprints(&db);
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("tiles");
    let [a1, a2] = ams_tiles();
    link(&a1, &root.join("ams/AHN_2386_9702.LAZ"));
    link(&a2, &root.join("ams/sub/ahn_2397_9705.laz"));
    // 20 km from the footprints, in the middle of the tree and below it.
    write_las(&root.join("far/a.las"), 140_000.0, 480_000.0, 500);
    write_las(&root.join("far/deep/B.LAS"), 141_000.0, 480_000.0, 700);
    // Over the first BAG footprint (x 119300.2-119303.9, y 485131.2-485134.6).
    let near = root.join("near/c.las");
    write_las(&near, 119_301.0, 485_132.0, 300);
    std::fs::write(root.join("far/notes.txt"), b"not a tile").unwrap();

    let out = import_points(&db, &[s(&root)]);
    // Every file's header is read; the far ones' points are not.
    assert!(out.contains("5 of 5 files opened"), "{out}");
    assert!(out.contains("2 files away from every footprint"), "{out}");
    assert!(
        out.contains(&format!("3 files: {} points read", AMS_POINTS + 300)),
        "{out}"
    );
    assert!(!out.contains("a.las:") && !out.contains("B.LAS:"), "{out}");
    assert_eq!(
        point_file_paths(&db).await,
        sorted(vec![canonical(&a1), canonical(&a2), canonical(&near)])
    );

    db.connect()
        .await
        .execute("UPDATE tetto.job SET state = 'done'", &[])
        .await
        .unwrap();
    let before = fingerprint(&db).await;
    let out = import_points(&db, &[s(&root)]);
    assert!(out.contains("2 of 5 files opened"), "{out}");
    assert!(out.contains("3 files already imported, skipped"), "{out}");
    assert!(out.contains("0 files: 0 points read"), "{out}");
    assert_eq!(fingerprint(&db).await, before, "a rerun changes no row");

    // The same bytes with a new modification time: that file is read again.
    let t = std::time::SystemTime::now() - std::time::Duration::from_secs(3600);
    std::fs::File::options()
        .write(true)
        .open(&near)
        .unwrap()
        .set_modified(t)
        .unwrap();
    let rows = count(&db, "SELECT count(*) FROM tetto.footprint_points").await;
    let out = import_points(&db, &[s(&root)]);
    assert!(out.contains("3 of 5 files opened"), "{out}");
    assert!(out.contains("2 files already imported, skipped"), "{out}");
    assert!(out.contains("1 files: 300 points read"), "{out}");
    assert_eq!(
        count(&db, "SELECT count(*) FROM tetto.footprint_points").await,
        rows,
        "its points replaced"
    );

    // A footprint changed inside a skipped tile is reported, not silently left out.
    db.connect()
        .await
        .execute(
            "UPDATE tetto.footprint SET geom = st_translate(geom, 0.1, 0)
              WHERE id = (SELECT min(footprint_id) FROM tetto.footprint_points fp
                            JOIN tetto.point_file pf ON pf.id = fp.file_id
                           WHERE pf.path = $1)",
            &[&canonical(&a2)],
        )
        .await
        .unwrap();
    let out = import_points(&db, &[s(&root)]);
    assert!(
        out.contains("1 footprints were added or changed inside skipped files"),
        "{out}"
    );

    // --force: the three touching files again, the same rows.
    let rows = count(&db, "SELECT count(*) FROM tetto.footprint_points").await;
    let out = import_points(&db, &[s(&root), "--force"]);
    assert!(out.contains("5 of 5 files opened"), "{out}");
    assert!(
        out.contains(&format!("3 files: {} points read", AMS_POINTS + 300)),
        "{out}"
    );
    assert_eq!(
        count(&db, "SELECT count(*) FROM tetto.footprint_points").await,
        rows
    );
    assert_eq!(count(&db, "SELECT count(*) FROM tetto.point_file").await, 3);
}

#[tokio::test]
async fn named_files_are_read_as_before_even_when_imported_or_away() {
    if !common::have_data(AMS) {
        return;
    }
    let db = TestDb::migrated(28992).await;
    import_amsterdam_footprints(&db);
    let dir = tempfile::tempdir().unwrap();
    let far = dir.path().join("far.las");
    write_las(&far, 140_000.0, 480_000.0, 500);
    let [a1, _] = ams_tiles();
    for _ in 0..2 {
        let out = import_points(&db, &[s(&a1), s(&far)]);
        assert!(out.contains("2 files: 44036 points read"), "{out}");
        assert!(
            !out.contains("opened") && !out.contains("skipped") && !out.contains("away"),
            "{out}"
        );
    }
    assert_eq!(count(&db, "SELECT count(*) FROM tetto.point_file").await, 2);
}
