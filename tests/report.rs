//! `tetto report` on the Delft run (with the footprint detection scored against the
//! BGT) and on the demo town: one HTML file under 5 MB, every figure present and drawn
//! from the run's rows.

mod common;

use common::{data, output_text, worked_demo_town, TestDb};

const DELFT: &str = "delft-3dfier-ahn3-bgt";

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

async fn work_delft(db: &TestDb) {
    let path = |rel: &str| {
        data(&format!("{DELFT}/{rel}"))
            .to_str()
            .unwrap()
            .to_string()
    };
    let (fp, laz1, laz2) = (
        path("footprints_bgt_pand.gpkg"),
        path("ahn3/ahn3_cropped_1.laz"),
        path("ahn3/ahn3_cropped_2.laz"),
    );
    for args in [
        vec![
            "import",
            "footprints",
            &fp,
            "--ref-field",
            "identificatiebagpnd",
        ],
        vec!["import", "points", "--srid", "28992", &laz1, &laz2],
        vec!["work", "--until-empty"],
        // The outlines the reference section scores (new ones are added and queued,
        // not worked: the report is of the 160 worked buildings).
        vec!["detect", "footprints", "--srid", "28992", &laz1, &laz2],
    ] {
        let out = db.tetto(&args);
        assert!(out.status.success(), "{}", output_text(&out));
    }
}

#[tokio::test]
async fn delft_report_is_one_small_file_with_every_figure() {
    if !common::have_data(DELFT) {
        return;
    }
    let db = TestDb::migrated(28992).await;
    work_delft(&db).await;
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
