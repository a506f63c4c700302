//! Bad input to `tetto import`: every case exits non-zero with ONE line on stderr that
//! names the file (and the feature, where there is one) and the reason, never panics,
//! and leaves the database exactly as it was (row counts and contents of
//! tetto.footprint, tetto.footprint_points, tetto.point_file, tetto.job and tetto.dtm).
//! The binary runs in a user's default environment (no `RUST_LOG`), so log lines count.
//!
//! The database starts with the 160 Delft footprints, the points of ahn3_cropped_2.laz,
//! a small DTM and every job done. The cases:
//!
//! - points: a truncated LAZ (the first half of a real one), a LAZ whose point data is
//!   overwritten in the middle (pseudo-random bytes: the `laz` decoder panics inside; a
//!   run of 0xFF bytes: it recurses), a text file named `.laz`, a missing file, a bad
//!   file given after a good one;
//! - footprints: a missing file, a bowtie polygon (default: refused naming the feature;
//!   `--repair`: imported and reported; `--skip-invalid`: left out and reported), a
//!   coordinate that is a string, a cut-off GeoJSON, an unknown `--ref-field` (the
//!   message lists the fields there are), a GeoJSON in EPSG:4326 without a `crs` member
//!   into an EPSG:28992 database (refused naming both codes; with `--reproject`
//!   imported, the vertices transformed as `ST_Transform` does);
//! - tile sets: a tile index that is missing, has no such path field (the message
//!   lists the fields there are), names a missing file or a URL for a tile under the
//!   footprints; a directory without LAS/LAZ files; a bad file in a directory;
//! - no database reachable (`--db postgres://x@127.0.0.1:1/none`), for both commands,
//!   and its password never printed.

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;

use common::{data, output_text, tetto_cmd, TestDb};

const DELFT: &str = "delft-3dfier-ahn3-bgt";

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// Runs tetto against `db` as a user would: no RUST_LOG.
fn run(db: &TestDb, args: &[&str]) -> Output {
    tetto_cmd()
        .env_remove("RUST_LOG")
        .env("DATABASE_URL", &db.url)
        .args(args)
        .output()
        .expect("running tetto")
}

/// A database with footprints, points, DTM tiles and done jobs.
async fn baseline(dir: &Path) -> TestDb {
    let db = TestDb::migrated(28992).await;
    let gpkg = data(&format!("{DELFT}/footprints_bgt_pand.gpkg"));
    let laz = data(&format!("{DELFT}/ahn3/ahn3_cropped_2.laz"));
    let out = db.tetto(&[
        "import",
        "footprints",
        s(&gpkg),
        "--ref-field",
        "identificatiebagpnd",
    ]);
    assert!(out.status.success(), "{}", output_text(&out));
    let out = db.tetto(&["import", "points", "--srid", "28992", s(&laz)]);
    assert!(out.status.success(), "{}", output_text(&out));
    let tif = dir.join("baseline_dtm.tif");
    let raster = tetto::geom::Raster {
        origin_x: 84_900.0,
        origin_y: 447_550.0,
        cell_x: 1.0,
        cell_y: 1.0,
        width: 40,
        height: 30,
        nodata: Some(-9999.0),
        values: (0..1200).map(|i| 0.5 + i as f64 * 0.001).collect(),
    };
    tetto::io::geotiff::write(&tif, &raster, 28992).unwrap();
    let out = db.tetto(&["import", "dtm", s(&tif)]);
    assert!(out.status.success(), "{}", output_text(&out));
    let client = db.connect().await;
    client
        .execute("UPDATE tetto.job SET state = 'done'", &[])
        .await
        .unwrap();
    let f = fingerprint(&db).await;
    assert!(
        f.starts_with("160 | ") && !f.contains("| 0 |"),
        "baseline has rows everywhere: {f}"
    );
    db
}

/// Row counts, then a digest of the contents, of every input table and the queue.
async fn fingerprint(db: &TestDb) -> String {
    let client = db.connect().await;
    client
        .query_one(
            "SELECT concat_ws(' | ',
               (SELECT count(*) FROM tetto.footprint),
               (SELECT count(*) FROM tetto.footprint_points),
               (SELECT count(*) FROM tetto.point_file),
               (SELECT count(*) FROM tetto.job),
               (SELECT count(*) FROM tetto.dtm),
               (SELECT md5(coalesce(string_agg(concat_ws(',', id, ref, st_astext(geom), attrs::text, updated_at), ';' ORDER BY id), '')) FROM tetto.footprint),
               (SELECT md5(coalesce(string_agg(concat_ws(',', footprint_id, file_id, chunk, npoints, md5(data)), ';' ORDER BY footprint_id, file_id, chunk), '')) FROM tetto.footprint_points),
               (SELECT md5(coalesce(string_agg(concat_ws(',', id, path, point_count, points_kept, imported_at), ';' ORDER BY id), '')) FROM tetto.point_file),
               (SELECT md5(coalesce(string_agg(concat_ws(',', footprint_id, state, attempts, updated_at), ';' ORDER BY footprint_id), '')) FROM tetto.job),
               (SELECT md5(coalesce(string_agg(concat_ws(',', rid, filename, md5(st_asbinary(rast))), ';' ORDER BY rid), '')) FROM tetto.dtm))",
            &[],
        )
        .await
        .unwrap()
        .get(0)
}

/// Runs `args`, expects a refusal: non-zero exit, no panic, exactly one line on
/// stderr containing every one of `needles` (case-insensitive), the database as
/// before. Returns the line.
async fn refused(db: &TestDb, args: &[&str], needles: &[&str]) -> String {
    let before = fingerprint(db).await;
    let out = run(db, args);
    let text = output_text(&out);
    assert!(!out.status.success(), "{args:?}: {text}");
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!stderr.contains("panicked"), "{args:?}: {text}");
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "{args:?}: one line on stderr: {text}");
    let line = lines[0].to_string();
    let lower = line.to_lowercase();
    for n in needles {
        assert!(
            lower.contains(&n.to_lowercase()),
            "{args:?}: the message should contain {n:?}: {text}"
        );
    }
    assert_eq!(fingerprint(db).await, before, "{args:?}: database changed");
    line
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const RD: &str = r#""crs":{"type":"name","properties":{"name":"urn:ogc:def:crs:EPSG::28992"}}"#;

fn bowtie(dir: &Path) -> PathBuf {
    write(
        dir,
        "bowtie.geojson",
        &format!(
            r#"{{"type":"FeatureCollection",{RD},"features":[
{{"type":"Feature","properties":{{"ref":"OK1"}},"geometry":{{"type":"Polygon","coordinates":[[[85000,447500],[85010,447500],[85010,447510],[85000,447510],[85000,447500]]]}}}},
{{"type":"Feature","properties":{{"ref":"BOW"}},"geometry":{{"type":"Polygon","coordinates":[[[85020,447500],[85030,447510],[85030,447500],[85020,447510],[85020,447500]]]}}}}
]}}"#
        ),
    )
}

#[tokio::test]
async fn truncated_laz_is_refused() {
    if !common::have_data(DELFT) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let db = baseline(dir.path()).await;
    let src = std::fs::read(data(&format!("{DELFT}/ahn3/ahn3_cropped_2.laz"))).unwrap();
    let half = dir.path().join("half.laz");
    std::fs::write(&half, &src[..src.len() / 2]).unwrap();
    refused(
        &db,
        &["import", "points", "--srid", "28992", s(&half)],
        &["half.laz", "truncated"],
    )
    .await;
}

/// ahn3_cropped_2.laz with 20,000 bytes in the middle of its point data replaced by
/// `byte(i)`; the chunk table at the end stays intact, so the file opens.
fn corrupted_laz(dir: &Path, name: &str, byte: impl Fn(usize) -> u8) -> PathBuf {
    let mut b = std::fs::read(data(&format!("{DELFT}/ahn3/ahn3_cropped_2.laz"))).unwrap();
    let mid = b.len() / 2;
    for (i, v) in b[mid..mid + 20_000].iter_mut().enumerate() {
        *v = byte(i);
    }
    let p = dir.join(name);
    std::fs::write(&p, b).unwrap();
    p
}

#[tokio::test]
async fn corrupt_laz_point_data_is_refused_without_a_panic_message() {
    if !common::have_data(DELFT) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let db = baseline(dir.path()).await;
    // A fixed LCG: the decoder trips its `sym < (1 << 16)` assertion on these bytes.
    let mut x: u64 = 12345;
    let noise: Vec<u8> = (0..20_000)
        .map(|_| {
            x = (x * 1_103_515_245 + 12_345) & 0x7fff_ffff;
            ((x >> 16) & 0xff) as u8
        })
        .collect();
    let laz = corrupted_laz(dir.path(), "noisy.laz", |i| noise[i]);
    refused(
        &db,
        &["import", "points", "--srid", "28992", s(&laz)],
        &["noisy.laz", "corrupt"],
    )
    .await;
}

/// `laz` 0.13 recurses without bound in its GPS-time decoder on this input; tetto's
/// stack guard (see `io::las`) turns that into an error instead of a stack overflow.
#[tokio::test]
async fn laz_with_a_run_of_ff_bytes_is_refused_not_a_crash() {
    if !common::have_data(DELFT) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let db = baseline(dir.path()).await;
    let laz = corrupted_laz(dir.path(), "ff.laz", |_| 0xff);
    refused(
        &db,
        &["import", "points", "--srid", "28992", s(&laz)],
        &["ff.laz", "corrupt"],
    )
    .await;
}

#[tokio::test]
async fn text_file_named_laz_is_refused() {
    if !common::have_data(DELFT) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let db = baseline(dir.path()).await;
    let txt = write(dir.path(), "notes.laz", "these are not points\n");
    refused(
        &db,
        &["import", "points", "--srid", "28992", s(&txt)],
        &["notes.laz", "not a las"],
    )
    .await;
}

#[tokio::test]
async fn a_bad_file_among_good_ones_stores_nothing() {
    if !common::have_data(DELFT) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let db = baseline(dir.path()).await;
    let good = data(&format!("{DELFT}/ahn3/ahn3_cropped_1.laz"));
    let txt = write(dir.path(), "notes.laz", "these are not points\n");
    refused(
        &db,
        &["import", "points", "--srid", "28992", s(&good), s(&txt)],
        &["notes.laz", "not a las"],
    )
    .await;
}

#[tokio::test]
async fn missing_files_are_refused() {
    if !common::have_data(DELFT) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let db = baseline(dir.path()).await;
    let laz = dir.path().join("nowhere.laz");
    refused(
        &db,
        &["import", "points", "--srid", "28992", s(&laz)],
        &["nowhere.laz", "not found"],
    )
    .await;
    let gj = dir.path().join("nowhere.geojson");
    refused(
        &db,
        &["import", "footprints", s(&gj)],
        &["nowhere.geojson", "not found"],
    )
    .await;
    let tif = dir.path().join("nowhere.tif");
    refused(&db, &["import", "dtm", s(&tif)], &["nowhere.tif"]).await;
}

/// A GeoJSON tile index (EPSG:28992) with one tile over the Delft footprints whose
/// path field `field` holds `location`.
fn tile_index(dir: &Path, name: &str, field: &str, location: &str) -> PathBuf {
    write(
        dir,
        name,
        &format!(
            r#"{{"type":"FeatureCollection",{RD},"features":[
{{"type":"Feature","properties":{{"{field}":"{location}","unit":"37en1"}},"geometry":{{"type":"Polygon","coordinates":[[[84800,447400],[85100,447400],[85100,447650],[84800,447650],[84800,447400]]]}}}}
]}}"#
        ),
    )
}

/// `import points --srid 28992` and `rest`.
fn points<'a>(rest: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec!["import", "points", "--srid", "28992"];
    a.extend_from_slice(rest);
    a
}

#[tokio::test]
async fn tile_sets_are_refused_at_the_door_naming_the_file_or_field() {
    if !common::have_data(DELFT) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let db = baseline(dir.path()).await;
    let laz = data(&format!("{DELFT}/ahn3/ahn3_cropped_1.laz"));
    let nowhere = dir.path().join("nowhere.geojson");
    refused(
        &db,
        &points(&["--tile-index", s(&nowhere)]),
        &["tile index", "nowhere.geojson", "not found"],
    )
    .await;
    let unit = tile_index(dir.path(), "by_unit.geojson", "unit_path", s(&laz));
    refused(
        &db,
        &points(&["--tile-index", s(&unit)]),
        &[
            "by_unit.geojson",
            "'location'",
            "unit, unit_path",
            "--tile-path-field",
        ],
    )
    .await;
    let located = tile_index(dir.path(), "located.geojson", "location", s(&laz));
    refused(
        &db,
        &points(&["--tile-index", s(&located), "--tile-path-field", "file"]),
        &["located.geojson", "'file'", "location"],
    )
    .await;
    let absent = tile_index(
        dir.path(),
        "absent.geojson",
        "location",
        "tiles/C_37EN1.LAZ",
    );
    refused(
        &db,
        &points(&["--tile-index", s(&absent)]),
        &[
            "absent.geojson",
            "1 of the 1 tiles",
            "tiles/C_37EN1.LAZ",
            "no file",
        ],
    )
    .await;
    let url = tile_index(
        dir.path(),
        "url.geojson",
        "location",
        "https://example.org/C_37EN1.LAZ",
    );
    refused(
        &db,
        &points(&["--tile-index", s(&url)]),
        &["url.geojson", "feature 0", "is a URL"],
    )
    .await;
    let empty = dir.path().join("empty_tree");
    std::fs::create_dir_all(empty.join("sub")).unwrap();
    write(&empty.join("sub"), "readme.txt", "no tiles here\n");
    refused(
        &db,
        &points(&[s(&empty)]),
        &["empty_tree", "no .las or .laz file"],
    )
    .await;
    // A bad tile under the footprints stops the run before anything is written,
    // even after a good one.
    let bad_dir = dir.path().join("bad_tree");
    std::fs::create_dir_all(&bad_dir).unwrap();
    std::os::unix::fs::symlink(&laz, bad_dir.join("a_good.laz")).unwrap();
    write(&bad_dir, "b_notes.laz", "these are not points\n");
    refused(&db, &points(&[s(&bad_dir)]), &["b_notes.laz", "not a las"]).await;
    // --tile-path-field means nothing without an index: a usage error.
    let out = run(&db, &points(&[s(&laz), "--tile-path-field", "file"]));
    assert_eq!(out.status.code(), Some(2), "{}", output_text(&out));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("--tile-index"),
        "{}",
        output_text(&out)
    );
}

#[tokio::test]
async fn bowtie_polygon_rejects_the_file_naming_the_feature() {
    if !common::have_data(DELFT) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let db = baseline(dir.path()).await;
    let f = bowtie(dir.path());
    refused(
        &db,
        &["import", "footprints", s(&f), "--ref-field", "ref"],
        &["bowtie.geojson", "feature 1", "'BOW'", "self-intersection"],
    )
    .await;
}

#[tokio::test]
async fn bowtie_polygon_with_repair_is_imported_and_reported() {
    if !common::have_data(DELFT) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let db = baseline(dir.path()).await;
    let f = bowtie(dir.path());
    let out = run(
        &db,
        &[
            "import",
            "footprints",
            s(&f),
            "--ref-field",
            "ref",
            "--repair",
        ],
    );
    assert!(out.status.success(), "{}", output_text(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("feature 1 ('BOW') repaired") && stdout.contains("1 repaired"),
        "{}",
        output_text(&out)
    );
    let client = db.connect().await;
    let r = client
        .query_one(
            "SELECT count(*), bool_and(st_isvalid(geom)), sum(st_area(geom))
               FROM tetto.footprint WHERE ref IN ('OK1', 'BOW')",
            &[],
        )
        .await
        .unwrap();
    let (n, valid, area): (i64, bool, f64) = (r.get(0), r.get(1), r.get(2));
    assert_eq!((n, valid), (2, true));
    // The bowtie repairs into its two triangles, 25 m2 each.
    assert!((area - 150.0).abs() < 1e-6, "area {area}");
    assert_eq!(
        client
            .query_one("SELECT count(*) FROM tetto.footprint", &[])
            .await
            .unwrap()
            .get::<_, i64>(0),
        162
    );
}

#[tokio::test]
async fn bowtie_polygon_with_skip_invalid_is_left_out_and_reported() {
    if !common::have_data(DELFT) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let db = baseline(dir.path()).await;
    let f = bowtie(dir.path());
    let out = run(
        &db,
        &[
            "import",
            "footprints",
            s(&f),
            "--ref-field",
            "ref",
            "--skip-invalid",
        ],
    );
    assert!(out.status.success(), "{}", output_text(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("feature 1 ('BOW') skipped") && stdout.contains("1 new"),
        "{}",
        output_text(&out)
    );
    let client = db.connect().await;
    let refs: Vec<String> = client
        .query(
            "SELECT ref FROM tetto.footprint WHERE ref IN ('OK1', 'BOW')",
            &[],
        )
        .await
        .unwrap()
        .iter()
        .map(|r| r.get(0))
        .collect();
    assert_eq!(refs, vec!["OK1".to_string()]);
}

#[tokio::test]
async fn a_coordinate_that_is_a_string_is_refused_naming_the_feature() {
    if !common::have_data(DELFT) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let db = baseline(dir.path()).await;
    let f = write(
        dir.path(),
        "strcoord.geojson",
        &format!(
            r#"{{"type":"FeatureCollection",{RD},"features":[
{{"type":"Feature","properties":{{"ref":"OK1"}},"geometry":{{"type":"Polygon","coordinates":[[[85000,447500],[85010,447500],[85010,447510],[85000,447510],[85000,447500]]]}}}},
{{"type":"Feature","properties":{{"ref":"S2"}},"geometry":{{"type":"Polygon","coordinates":[[[85020,447500],["85030",447500],[85030,447510],[85020,447510],[85020,447500]]]}}}}
]}}"#
        ),
    );
    refused(
        &db,
        &["import", "footprints", s(&f), "--ref-field", "ref"],
        &["strcoord.geojson", "feature 1", "'S2'", "not a number"],
    )
    .await;
}

#[tokio::test]
async fn a_cut_off_geojson_is_refused() {
    if !common::have_data(DELFT) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let db = baseline(dir.path()).await;
    let full =
        std::fs::read_to_string(data(&format!("{DELFT}/footprints_bgt_pand.geojson"))).unwrap();
    let cut = write(dir.path(), "cut.geojson", &full[..full.len() / 2]);
    refused(
        &db,
        &[
            "import",
            "footprints",
            s(&cut),
            "--ref-field",
            "identificatiebagpnd",
        ],
        &["cut.geojson", "json"],
    )
    .await;
}

#[tokio::test]
async fn an_unknown_ref_field_is_refused_listing_the_fields() {
    if !common::have_data(DELFT) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let db = baseline(dir.path()).await;
    let gpkg = data(&format!("{DELFT}/footprints_bgt_pand.gpkg"));
    refused(
        &db,
        &["import", "footprints", s(&gpkg), "--ref-field", "bag_id"],
        &[
            "footprints_bgt_pand.gpkg",
            "bag_id",
            "identificatiebagpnd",
            "gml_id",
        ],
    )
    .await;
}

#[tokio::test]
async fn no_database_reachable_is_one_line_without_the_password() {
    if !common::have_data(DELFT) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let db = baseline(dir.path()).await;
    let f = bowtie(dir.path());
    let laz = data(&format!("{DELFT}/ahn3/ahn3_cropped_2.laz"));
    for url in [
        "postgres://x@127.0.0.1:1/none",
        "postgres://x:s3cr3tpw@127.0.0.1:1/none",
    ] {
        for args in [
            vec![
                "--db",
                url,
                "import",
                "footprints",
                s(&f),
                "--ref-field",
                "ref",
            ],
            vec!["--db", url, "import", "points", "--srid", "28992", s(&laz)],
        ] {
            let line = refused(&db, &args, &["127.0.0.1:1", "connect"]).await;
            assert!(!line.contains("s3cr3tpw"), "password printed: {line}");
        }
    }
}

fn wgs84(dir: &Path) -> PathBuf {
    write(
        dir,
        "wgs84.geojson",
        r#"{"type":"FeatureCollection","features":[
{"type":"Feature","properties":{"ref":"W1"},"geometry":{"type":"Polygon","coordinates":[[[4.3570,52.0110],[4.3572,52.0110],[4.3572,52.0112],[4.3570,52.0112],[4.3570,52.0110]]]}}
]}"#,
    )
}

#[tokio::test]
async fn a_wgs84_geojson_into_rd_new_is_refused_naming_both_codes() {
    if !common::have_data(DELFT) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let db = baseline(dir.path()).await;
    let f = wgs84(dir.path());
    refused(
        &db,
        &["import", "footprints", s(&f), "--ref-field", "ref"],
        &["wgs84.geojson", "4326", "28992", "--reproject"],
    )
    .await;
}

#[tokio::test]
async fn a_wgs84_geojson_with_reproject_is_transformed_like_st_transform() {
    if !common::have_data(DELFT) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let db = baseline(dir.path()).await;
    let f = wgs84(dir.path());
    let out = run(
        &db,
        &[
            "import",
            "footprints",
            s(&f),
            "--ref-field",
            "ref",
            "--reproject",
        ],
    );
    assert!(out.status.success(), "{}", output_text(&out));
    let client = db.connect().await;
    let r = client
        .query_one(
            "WITH v AS (
               SELECT st_pointn(st_exteriorring(st_geometryn(geom, 1)), n) AS got,
                      st_transform(st_setsrid(st_point(lon, lat), 4326), 28992) AS want
                 FROM tetto.footprint,
                      (VALUES (1, 4.3570, 52.0110), (2, 4.3572, 52.0110), (3, 4.3572, 52.0112),
                              (4, 4.3570, 52.0112)) AS c(n, lon, lat)
                WHERE ref = 'W1')
             SELECT count(*), max(st_distance(got, want)), min(st_x(got)), min(st_y(got)),
                    bool_and(st_srid(got) = 28992)
               FROM v",
            &[],
        )
        .await
        .unwrap();
    let (n, dist, x, y, srid_ok): (i64, f64, f64, f64, bool) =
        (r.get(0), r.get(1), r.get(2), r.get(3), r.get(4));
    assert_eq!(n, 4);
    assert!(srid_ok);
    assert!(dist < 0.001, "vertices {dist} m from ST_Transform");
    // Delft, in RD New: lon/lat not swapped.
    assert!(
        (84_000.0..86_000.0).contains(&x) && (447_000.0..448_500.0).contains(&y),
        "({x}, {y})"
    );
}
