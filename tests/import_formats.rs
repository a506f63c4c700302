//! Point and DTM formats: IGN LiDAR HD (LAS 1.4, CRS EPSG:2154 in a WKT record), the
//! `format-edge-cases` files (coordinates in feet, zero points, two CRS records that
//! disagree) and a GeoTIFF DTM written with `tetto::io::geotiff::write` that must read
//! back cell for cell through `ST_Value`.
//!
//! The two-CRS rule (src/io/las.rs): when a file has both a WKT and GeoTIFF keys, WKT
//! wins for the code and the units, even when the WKT has no EPSG code; the importer
//! then needs an explicit `--srid`. The Nebraska sample's WKT has no code and says US
//! feet, its GeoTIFF keys say EPSG:32104 (metres): so it is refused without `--srid` even
//! in an EPSG:32104 database, and with `--srid` its units are still US feet.

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;

use common::{data, output_text, TestDb};

const IGN: &str = "france-ignlidarhd-lidarprod/870000_6618000.subset.postValidation.laz";
const FEET: &str = "format-edge-cases/pdal_autzen_trim.laz";
const ZERO: &str = "format-edge-cases/bag3d_ahn3_unit_25gn1_1_zero_points.laz";
const TWO_CRS: &str = "format-edge-cases/laspy_nebraska_wkt_and_geotiff_vlrs.las";

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).to_string()
}

fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).replace([',', '_'], "")
}

async fn count(client: &tokio_postgres::Client, sql: &str) -> i64 {
    client.query_one(sql, &[]).await.unwrap().get(0)
}

async fn stored_points(db: &TestDb) -> (i64, i64) {
    let client = db.connect().await;
    (
        count(
            &client,
            "SELECT coalesce(sum(npoints), 0)::bigint FROM tetto.footprint_points",
        )
        .await,
        count(
            &client,
            "SELECT count(*) FROM tetto.point_file WHERE point_count > 0",
        )
        .await,
    )
}

/// A refused import: non-zero exit, no panic, nothing stored.
async fn assert_refused(db: &TestDb, out: &Output) {
    assert!(!out.status.success(), "{}", output_text(out));
    assert!(!stderr(out).contains("panicked"), "{}", output_text(out));
    assert_eq!(stored_points(db).await, (0, 0), "nothing stored");
}

/// The IGN BD TOPO footprints around the tile, with an `id` per feature (the file has
/// none, and the CLI cannot take the feature index as the ref).
fn ign_footprints(dir: &Path) -> PathBuf {
    let src = data("france-ignlidarhd-lidarprod/footprints_bdtopo_2d.geojson");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(src).unwrap()).unwrap();
    for (i, f) in v["features"].as_array_mut().unwrap().iter_mut().enumerate() {
        f["id"] = serde_json::json!(format!("bdtopo-{i}"));
    }
    let path = dir.join("bdtopo.geojson");
    std::fs::write(&path, serde_json::to_vec(&v).unwrap()).unwrap();
    path
}

#[tokio::test]
async fn ign_lidar_hd_las14_imports_with_the_crs_read_from_the_file() {
    if !common::have_data(IGN) {
        return;
    }
    let db = TestDb::migrated(2154).await;
    let dir = tempfile::tempdir().unwrap();
    let fp = ign_footprints(dir.path());
    let out = db.tetto(&["import", "footprints", s(&fp)]);
    assert!(out.status.success(), "{}", output_text(&out));

    let laz = data(IGN);
    let out = db.tetto(&["import", "points", s(&laz)]);
    assert!(out.status.success(), "{}", output_text(&out));
    assert!(
        stdout(&out).contains("70840 points read"),
        "{}",
        output_text(&out)
    );
    let client = db.connect().await;
    let (srid, total): (i32, i64) = {
        let r = client
            .query_one(
                "SELECT st_srid(extent), point_count FROM tetto.point_file",
                &[],
            )
            .await
            .unwrap();
        (r.get(0), r.get(1))
    };
    assert_eq!((srid, total), (2154, 70_840));
    // Five BD TOPO buildings inside the tile have building points (about 10 a m2);
    // a sixth has none.
    let mut class6 = std::collections::BTreeMap::<i64, usize>::new();
    for r in client
        .query(
            "SELECT footprint_id, ox, oy, oz, npoints, data FROM tetto.footprint_points",
            &[],
        )
        .await
        .unwrap()
    {
        let n: i32 = r.get(4);
        let bytes: Vec<u8> = r.get(5);
        let mut pts = Vec::new();
        tetto::db::points::unpack_into(
            [r.get(1), r.get(2), r.get(3)],
            n as usize,
            &bytes,
            &mut pts,
        )
        .unwrap();
        *class6.entry(r.get(0)).or_default() += pts.iter().filter(|p| p.class == 6).count();
    }
    let with_buildings = class6.values().filter(|&&n| n > 100).count();
    assert_eq!(
        with_buildings, 5,
        "class-6 points per footprint: {class6:?}"
    );
}

#[tokio::test]
async fn ign_lidar_hd_into_an_rd_new_database_is_refused_naming_both_codes() {
    if !common::have_data(IGN) {
        return;
    }
    let db = TestDb::migrated(28992).await;
    let out = db.tetto(&["import", "points", s(&data(IGN))]);
    assert_refused(&db, &out).await;
    let e = stderr(&out);
    assert!(
        e.contains("2154") && e.contains("28992"),
        "{}",
        output_text(&out)
    );
}

/// Imports one rectangular footprint `[xmin, ymin, xmax, ymax]` in the database's CRS,
/// so that a file wrongly accepted would store points.
fn cover_footprint(db: &TestDb, dir: &Path, srid: i32, b: [f64; 4]) {
    let fc = serde_json::json!({
        "type": "FeatureCollection",
        "crs": {"type": "name", "properties": {"name": format!("urn:ogc:def:crs:EPSG::{srid}")}},
        "features": [{
            "type": "Feature", "id": "cover", "properties": {},
            "geometry": {"type": "Polygon", "coordinates": [[
                [b[0], b[1]], [b[2], b[1]], [b[2], b[3]], [b[0], b[3]], [b[0], b[1]]
            ]]}
        }]
    });
    let path = dir.join("cover.geojson");
    std::fs::write(&path, serde_json::to_vec(&fc).unwrap()).unwrap();
    let out = db.tetto(&["import", "footprints", s(&path)]);
    assert!(out.status.success(), "{}", output_text(&out));
}

fn mentions_feet(msg: &str) -> bool {
    let m = msg.to_ascii_lowercase();
    m.contains("feet") || m.contains("foot")
}

fn says_what_to_do(msg: &str) -> bool {
    let m = msg.to_ascii_lowercase();
    ["reproject", "convert", "pdal", "las2las", "metre", "meter"]
        .iter()
        .any(|w| m.contains(w))
}

#[tokio::test]
async fn coordinates_in_feet_are_refused_naming_the_unit_and_what_to_do() {
    if !common::have_data(FEET) {
        return;
    }
    let db = TestDb::migrated(28992).await;
    let dir = tempfile::tempdir().unwrap();
    cover_footprint(
        &db,
        dir.path(),
        28992,
        [636_000.0, 848_900.0, 637_200.0, 849_500.0],
    );
    let feet = data(FEET);
    // Without --srid: its WKT has no EPSG code, but the reason to refuse is the unit.
    let out = db.tetto(&["import", "points", s(&feet)]);
    assert_refused(&db, &out).await;
    let e = stderr(&out);
    assert!(
        mentions_feet(&e) && says_what_to_do(&e),
        "{}",
        output_text(&out)
    );
    // With --srid the coordinates are still feet: no silent import as metres.
    let out = db.tetto(&["import", "points", "--srid", "28992", s(&feet)]);
    assert_refused(&db, &out).await;
    let e = stderr(&out);
    assert!(
        mentions_feet(&e) && says_what_to_do(&e),
        "{}",
        output_text(&out)
    );
}

#[tokio::test]
async fn a_file_with_zero_points_imports_nothing_and_says_so() {
    if !common::have_data(ZERO) {
        return;
    }
    let db = TestDb::migrated(28992).await;
    let out = db.tetto(&["import", "points", "--srid", "28992", s(&data(ZERO))]);
    assert!(out.status.success(), "{}", output_text(&out));
    assert!(
        stdout(&out).to_lowercase().contains("no points"),
        "{}",
        output_text(&out)
    );
    assert!(!stderr(&out).contains("panicked"), "{}", output_text(&out));
    assert_eq!(stored_points(&db).await, (0, 0));
    let client = db.connect().await;
    assert_eq!(
        count(&client, "SELECT count(*) FROM tetto.footprint_points").await,
        0
    );
}

#[tokio::test]
async fn two_crs_records_wkt_wins_so_its_us_feet_are_refused() {
    if !common::have_data(TWO_CRS) {
        return;
    }
    // WKT wins (src/io/las.rs); it says US survey feet, which no --srid can fix. Also in
    // a database in the GeoTIFF keys' CRS: the keys must not be used.
    for srid in [32104, 28992] {
        let db = TestDb::migrated(srid).await;
        let dir = tempfile::tempdir().unwrap();
        cover_footprint(
            &db,
            dir.path(),
            srid,
            [2_445_100.0, 604_200.0, 2_445_300.0, 604_400.0],
        );
        let out = db.tetto(&["import", "points", s(&data(TWO_CRS))]);
        assert_refused(&db, &out).await;
        assert!(
            stderr(&out).contains("US survey feet"),
            "db {srid}: {}",
            output_text(&out)
        );
    }
}

#[tokio::test]
async fn two_crs_records_refusal_does_not_claim_the_file_has_no_crs() {
    if !common::have_data(TWO_CRS) {
        return;
    }
    let db = TestDb::migrated(32104).await;
    let out = db.tetto(&["import", "points", s(&data(TWO_CRS))]);
    assert_refused(&db, &out).await;
    let e = stderr(&out);
    assert!(e.contains("reproject"), "{}", output_text(&out));
    assert!(
        !e.contains("no CRS record"),
        "the file has two CRS records (its WKT has no EPSG code); the message must not deny it: {}",
        output_text(&out)
    );
}

#[tokio::test]
async fn two_crs_records_wkt_units_us_feet_still_apply_with_srid() {
    if !common::have_data(TWO_CRS) {
        return;
    }
    let db = TestDb::migrated(32104).await;
    let dir = tempfile::tempdir().unwrap();
    cover_footprint(
        &db,
        dir.path(),
        32104,
        [2_445_100.0, 604_200.0, 2_445_300.0, 604_400.0],
    );
    let out = db.tetto(&["import", "points", "--srid", "32104", s(&data(TWO_CRS))]);
    assert_refused(&db, &out).await;
    let e = stderr(&out);
    assert!(mentions_feet(&e), "{}", output_text(&out));
}

/// A 600 x 300 DTM of 0.5 m cells in EPSG:28992: a smooth surface with a sparse
/// pattern of nodata cells.
fn dtm() -> tetto::geom::Raster {
    let (w, h) = (600usize, 300usize);
    let mut values = Vec::with_capacity(w * h);
    for r in 0..h {
        for c in 0..w {
            let v = if (c * 7 + r * 13) % 101 == 0 {
                -9999.0
            } else {
                1.5 + 0.01 * c as f64 - 0.02 * r as f64 + (c as f64 * 0.05).sin()
            };
            values.push(v);
        }
    }
    tetto::geom::Raster {
        origin_x: 85_000.0,
        origin_y: 447_700.0,
        cell_x: 0.5,
        cell_y: 0.5,
        width: w,
        height: h,
        nodata: Some(-9999.0),
        values,
    }
}

#[tokio::test]
async fn geotiff_dtm_round_trips_through_st_value_and_reimport_replaces() {
    let db = TestDb::migrated(28992).await;
    let dir = tempfile::tempdir().unwrap();
    let tif = dir.path().join("dtm.tif");
    let raster = dtm();
    tetto::io::geotiff::write(&tif, &raster, 28992).unwrap();

    let out = db.tetto(&["import", "dtm", s(&tif)]);
    assert!(out.status.success(), "{}", output_text(&out));
    let client = db.connect().await;
    // 600 x 300 in 256 x 256 tiles: 3 columns, 2 rows, edge tiles smaller.
    assert_eq!(count(&client, "SELECT count(*) FROM tetto.dtm").await, 6);
    let r = client
        .query_one(
            "SELECT max(st_width(rast)), max(st_height(rast)),
                    sum(st_width(rast) * st_height(rast))::bigint FROM tetto.dtm",
            &[],
        )
        .await
        .unwrap();
    let (mw, mh, cells): (i32, i32, i64) = (r.get(0), r.get(1), r.get(2));
    assert_eq!((mw, mh, cells), (256, 256, 600 * 300));
    let registered: i32 = client
        .query_one(
            "SELECT srid FROM raster_columns WHERE r_table_schema = 'tetto'
               AND r_table_name = 'dtm' AND r_raster_column = 'rast'",
            &[],
        )
        .await
        .unwrap()
        .get(0);
    assert_eq!(registered, 28992);

    // Cell centres: the rows and columns on both sides of every tile edge, a sparse grid,
    // and every fourth nodata cell (each ST_Value reads a whole tile: keep it to a few
    // thousand).
    let (mut xs, mut ys, mut want) = (Vec::new(), Vec::new(), Vec::new());
    let mut nodata_seen = 0;
    for row in 0..raster.height {
        for col in 0..raster.width {
            let v = raster.values[row * raster.width + col];
            let is_nodata = v == -9999.0;
            if is_nodata {
                nodata_seen += 1;
            }
            let edge =
                [0, 255, 256, 299].contains(&row) || [0, 255, 256, 511, 512, 599].contains(&col);
            let grid = row % 17 == 0 && col % 17 == 0;
            if !(edge || grid || (is_nodata && nodata_seen % 4 == 0)) {
                continue;
            }
            xs.push(raster.origin_x + (col as f64 + 0.5) * raster.cell_x);
            ys.push(raster.origin_y - (row as f64 + 0.5) * raster.cell_y);
            want.push(if v == -9999.0 {
                None
            } else {
                Some(v as f32 as f64)
            });
        }
    }
    let nodata = want.iter().filter(|w| w.is_none()).count();
    assert!(nodata > 400, "{nodata} nodata cells sampled");
    let rows = client
        .query(
            "SELECT p.i, (SELECT st_value(d.rast, p.g) FROM tetto.dtm d
                            WHERE st_intersects(st_convexhull(d.rast), p.g) LIMIT 1),
                    (SELECT count(*) FROM tetto.dtm d
                            WHERE st_intersects(st_convexhull(d.rast), p.g))
               FROM (SELECT i, st_setsrid(st_point(x, y), 28992) AS g
                       FROM unnest($1::float8[], $2::float8[]) WITH ORDINALITY AS t(x, y, i)) p
              ORDER BY p.i",
            &[&xs, &ys],
        )
        .await
        .unwrap();
    assert_eq!(rows.len(), want.len());
    let mut bad = Vec::new();
    for (r, w) in rows.iter().zip(&want) {
        let i: i64 = r.get(0);
        let got: Option<f64> = r.get(1);
        let tiles: i64 = r.get(2);
        let ok = tiles == 1
            && match (got, w) {
                (None, None) => true,
                (Some(g), Some(w)) => (g - w).abs() <= 1e-5 * w.abs().max(1.0),
                _ => false,
            };
        if !ok {
            bad.push((i, xs[i as usize - 1], ys[i as usize - 1], got, *w, tiles));
        }
    }
    assert!(
        bad.is_empty(),
        "{} of {} cells differ (i, x, y, got, want, tiles): {:?}",
        bad.len(),
        want.len(),
        &bad[..bad.len().min(5)]
    );

    // Re-importing the same file replaces its tiles.
    let out = db.tetto(&["import", "dtm", s(&tif)]);
    assert!(out.status.success(), "{}", output_text(&out));
    assert_eq!(count(&client, "SELECT count(*) FROM tetto.dtm").await, 6);
}
