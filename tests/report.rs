//! `tetto report` on the Delft run (with the footprint detection scored against the
//! BGT) and on the demo town: one HTML file under 5 MB, every figure present and drawn
//! from the run's rows.

mod common;

use common::{data, output_text, worked_demo_town, TestDb, DELFT};

/// The inline SVG of the figure `id`, which must be there.
fn figure<'a>(page: &'a str, id: &str) -> &'a str {
    let open = format!("<figure id=\"{id}\">");
    let at = page.find(&open).unwrap_or_else(|| panic!("no figure {id}")) + open.len();
    let end = page[at..].find("</figure>").expect("a closed figure") + at;
    let body = &page[at..end];
    assert!(
        body.starts_with("<svg") && body.contains("</svg>"),
        "figure {id} holds no SVG"
    );
    body
}

/// Delft worked, then detected: the outlines the reference section scores (new ones
/// are added and queued, not worked: the report is of the 160 worked buildings).
fn work_and_detect_delft(db: &TestDb) {
    let [laz1, laz2] = common::work_delft(db);
    let out = db.tetto(&["detect", "footprints", "--srid", "28992", &laz1, &laz2]);
    assert!(out.status.success(), "{}", output_text(&out));
}

#[tokio::test]
async fn delft_report_is_one_small_file_with_every_figure() {
    if !common::have_data(DELFT) {
        return;
    }
    let db = TestDb::migrated(28992).await;
    work_and_detect_delft(&db);
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("delft.html");
    let reference = data(&format!("{DELFT}/footprints_bgt_pand.gpkg"));
    let out = db.tetto(&[
        "report",
        out_path.to_str().unwrap(),
        "--reference",
        reference.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", output_text(&out));
    let size = std::fs::metadata(&out_path).unwrap().len();
    assert!(size < 5_000_000, "{size} bytes");
    let page = std::fs::read_to_string(&out_path).unwrap();
    assert!(page.starts_with("<!DOCTYPE html>") && page.trim_end().ends_with("</html>"));
    // Self-contained: nothing fetched.
    assert!(!page.contains("src=\"http") && !page.contains("href=\"http"));
    for id in tetto::io::report::FIGURE_IDS {
        figure(&page, id);
    }
    // The map draws every footprint; the scatter a dot per building with an RMSE.
    assert!(figure(&page, "rmse-map").matches("<polygon").count() >= 160);
    assert!(figure(&page, "rmse-density").matches("<circle").count() >= 150);
    for i in 1..=tetto::io::report::WORST {
        let pic = figure(&page, &format!("worst-{i}"));
        assert!(pic.contains("<polygon"), "worst-{i} draws no roof");
        assert!(
            pic.matches("<circle").count() >= 10,
            "worst-{i} draws no points"
        );
    }
    assert!(page.contains("<th>buildings</th><td>160</td>"));
    // The detection scores against the BGT.
    let reference = page
        .split("<section id=\"reference\">")
        .nth(1)
        .expect("a reference section");
    for label in ["completeness", "correctness", "quality"] {
        assert!(reference.contains(label), "no {label} in {reference}");
    }
}

#[tokio::test]
async fn report_arguments_are_checked_at_the_door() {
    let (db, _town) = worked_demo_town().await;
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("town.html");
    let out_s = out_path.to_str().unwrap();
    let out = db.tetto(&["report", out_s, "--where", "b.nope"]);
    assert!(!out.status.success());
    assert!(output_text(&out).contains("nope"), "{}", output_text(&out));
    let out = db.tetto(&["report", out_s, "--ref-field", "id"]);
    assert!(!out.status.success(), "--ref-field without --reference");
    let out = db.tetto(&["report", out_s, "--where", "false"]);
    assert!(!out.status.success());
    assert!(output_text(&out).contains("no buildings match"));
    assert!(!out_path.exists());
    // And the demo town's report, without a reference.
    let out = db.tetto(&["report", out_s]);
    assert!(out.status.success(), "{}", output_text(&out));
    let page = std::fs::read_to_string(&out_path).unwrap();
    assert!(page.contains("<th>buildings</th><td>120</td>"));
    assert!(!page.contains("id=\"reference\""));
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        1,
        "no temp file left"
    );
}
