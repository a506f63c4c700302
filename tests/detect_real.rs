//! `tetto detect footprints` and `tetto eval footprints` on the real clouds of
//! `../shared/data` (issue 14's acceptance), through the database:
//!
//! - Delft AHN3 against its BGT footprints, with the file's classes and with tetto's
//!   own classification (`--own-classes`), and the change report against the BGT;
//! - the IGN LiDAR HD village: its 168 m2 BD TOPO footprint without building returns
//!   is in the change report;
//! - IGN Montpellier (no footprints): detect, then work, gives a valid LoD2.2 solid for
//!   every detected building.
//!
//! Each limit is the figure published in the README less a stated margin.

mod common;

use common::{data, figure, output_text, TestDb};

const DELFT: &str = "delft-3dfier-ahn3-bgt";
const VILLAGE: &str = "france-ignlidarhd-lidarprod";
const MONTPELLIER: &str = "france-ignlidarhd-montpellier";

/// Delft by area, the file's classes: published completeness 95.8 %, correctness
/// 90.1 %, quality 86.7 %, outline RMSE median 0.58 m; margins 1 point and 0.05 m.
const DELFT_COMPLETENESS: f64 = 94.8;
const DELFT_CORRECTNESS: f64 = 89.1;
const DELFT_QUALITY: f64 = 85.7;
const DELFT_RMSE_M: f64 = 0.63;
/// Delft with tetto's own classification: published quality 84.4 %, margin 1 point.
const DELFT_OWN_QUALITY: f64 = 83.4;
/// Against the BGT: published 15 footprints over 25 m2 "rebuilt", margin 3.
const DELFT_REBUILT: f64 = 18.0;

fn run(db: &TestDb, args: &[&str]) -> String {
    let out = db.tetto(args);
    let text = output_text(&out);
    assert!(out.status.success(), "{args:?}: {text}");
    text
}

fn path(p: std::path::PathBuf) -> String {
    p.to_str().expect("utf-8 path").to_string()
}

#[tokio::test]
async fn delft_footprints_from_the_points_against_the_bgt() {
    if !common::have_data(DELFT) {
        return;
    }
    let laz1 = path(data(&format!("{DELFT}/ahn3/ahn3_cropped_1.laz")));
    let laz2 = path(data(&format!("{DELFT}/ahn3/ahn3_cropped_2.laz")));
    let bgt = path(data(&format!("{DELFT}/footprints_bgt_pand.gpkg")));
    let detect = ["detect", "footprints", "--srid", "28992", &laz1, &laz2];
    let eval = ["eval", "footprints", "--reference", &bgt];

    let db = TestDb::migrated(28992).await;
    run(&db, &detect);
    let text = run(&db, &eval);
    eprintln!("{text}");
    for (label, limit) in [
        ("completeness", DELFT_COMPLETENESS),
        ("correctness", DELFT_CORRECTNESS),
        ("quality", DELFT_QUALITY),
    ] {
        let v = figure(&text, label);
        assert!(v >= limit, "{label} {v} % < {limit} %: {text}");
    }
    let rmse = figure(&text, "outline RMSE: median");
    assert!(rmse <= DELFT_RMSE_M, "outline RMSE {rmse} m: {text}");
    assert!(
        text.contains("107 of   107 found"),
        "every 25-100 m2 building: {text}"
    );

    let own = TestDb::migrated(28992).await;
    let mut args = detect.to_vec();
    args.push("--own-classes");
    let text = run(&own, &args);
    assert!(text.contains("tetto's own classification found"), "{text}");
    let text = run(&own, &eval);
    let q = figure(&text, "quality");
    assert!(q >= DELFT_OWN_QUALITY, "own classes: quality {q} %: {text}");

    // The BGT as the register: every footprint has building returns; the rebuilt
    // ones are where the BGT's walls and AHN3's roofs disagree by over 1 m RMS.
    let reg = TestDb::migrated(28992).await;
    run(&reg, &["import", "footprints", &bgt, "--index-as-ref"]);
    let mut args = detect.to_vec();
    args.extend(["--mode", "report"]);
    let text = run(&reg, &args);
    let demolished = figure(&text, "new,");
    assert_eq!(demolished, 0.0, "{text}");
    let rebuilt = figure(&text, "demolished (no building return inside),");
    assert!(rebuilt <= DELFT_REBUILT, "{rebuilt} rebuilt: {text}");
}

#[tokio::test]
async fn the_village_footprint_without_building_returns_is_reported() {
    if !common::have_data(VILLAGE) {
        return;
    }
    let laz = path(data(&format!(
        "{VILLAGE}/870000_6618000.subset.postValidation.laz"
    )));
    let bdtopo = path(data(&format!("{VILLAGE}/footprints_bdtopo_2d.geojson")));
    let db = TestDb::migrated(2154).await;
    run(&db, &["import", "footprints", &bdtopo, "--index-as-ref"]);
    run(&db, &["detect", "footprints", &laz]);
    let client = db.connect().await;
    let rows = client
        .query(
            "SELECT round(st_area(c.geom)), c.building_points FROM tetto.footprint_change c WHERE c.kind = 'demolished'",
            &[],
        )
        .await
        .expect("the change report");
    let demolished: Vec<(f64, i32)> = rows.iter().map(|r| (r.get(0), r.get(1))).collect();
    assert_eq!(demolished, vec![(168.0, 0)]);
    let text = run(&db, &["eval", "footprints", "--reference", &bdtopo]);
    eprintln!("{text}");
}

#[tokio::test]
async fn montpellier_detected_then_reconstructed_gives_valid_lod22() {
    if !common::have_data(MONTPELLIER) {
        return;
    }
    let dir = data(MONTPELLIER);
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .expect("the Montpellier tiles")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "laz"))
        .map(path)
        .collect();
    files.sort();
    let db = TestDb::migrated(2154).await;
    for command in [["detect", "footprints"], ["import", "points"]] {
        let mut args: Vec<&str> = command.to_vec();
        args.extend(files.iter().map(String::as_str));
        run(&db, &args);
    }
    let mut args = vec!["import", "dtm", "--from-points"];
    args.extend(files.iter().map(String::as_str));
    run(&db, &args);
    run(&db, &["work", "--until-empty"]);
    let client = db.connect().await;
    let detected: i64 = client
        .query_one(
            "SELECT count(*) FROM tetto.footprint WHERE source = 'lidar'",
            &[],
        )
        .await
        .expect("footprints")
        .get(0);
    assert!(
        detected >= 8,
        "published 10 buildings detected, got {detected}"
    );
    let rows = client
        .query(
            "SELECT f.ref, b.lod, b.valid FROM tetto.footprint f LEFT JOIN tetto.building b ON b.footprint_id = f.id",
            &[],
        )
        .await
        .expect("buildings");
    for r in &rows {
        let (reference, lod, valid): (String, Option<String>, Option<bool>) =
            (r.get(0), r.get(1), r.get(2));
        assert_eq!(
            (lod.as_deref(), valid),
            (Some("2.2"), Some(true)),
            "{reference}"
        );
    }
}
