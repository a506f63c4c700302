//! SQL injection through every CLI option whose value reaches SQL (directly, as an
//! identifier, or parsed into a bind parameter). A small worked town is the baseline;
//! after each attempt every tetto table, the roles and the schema must be exactly as
//! before (md5 of every row in key order), and the attempt either fails with a clear
//! message or does only what the option means.
//!
//! The options: `db grant-worker ROLE`, `db grant-reader ROLE` (identifiers, checked and
//! quoted), `import footprints --ref-field` and `--layer` (names matched against the
//! file's, never spliced), `import dtm --srid`, `export --where` (an expression by
//! design: one statement, in a READ ONLY transaction), `export --bbox` and
//! `--bbox-srid`, `reprocess --ids`, `--bbox` and `--params` (bind parameters),
//! `status --errors`, `qgis-project --title` (never SQL; must stay well-formed XML).

mod common;

use std::process::Command;

use common::{data, import_town, output_text, TestDb};

async fn snapshot(db: &TestDb) -> Vec<String> {
    let c = db.connect().await;
    let mut out = Vec::new();
    for (table, key) in [
        ("tetto.footprint", "id"),
        ("tetto.footprint_points", "footprint_id, file_id, chunk"),
        ("tetto.point_file", "id"),
        ("tetto.job", "footprint_id"),
        ("tetto.building", "footprint_id"),
        ("tetto.surface", "id"),
        ("tetto.dtm", "rid"),
        ("tetto.settings", "srid"),
    ] {
        let sql = format!(
            "SELECT count(*)::text || ' ' || coalesce(md5(string_agg(t::text, '|' ORDER BY {key})), '') FROM {table} t"
        );
        let v: String = c
            .query_one(&sql, &[])
            .await
            .unwrap_or_else(|e| panic!("{table} is gone or unreadable: {e}"))
            .get(0);
        out.push(format!("{table}: {v}"));
    }
    for sql in [
        "SELECT string_agg(rolname, ',' ORDER BY rolname) FROM pg_roles",
        "SELECT string_agg(table_name, ',' ORDER BY table_name) FROM information_schema.tables WHERE table_schema = 'tetto'",
        "SELECT string_agg(proname, ',' ORDER BY proname) FROM pg_proc WHERE pronamespace = 'tetto'::regnamespace",
    ] {
        let v: Option<String> = c.query_one(sql, &[]).await.expect("catalog").get(0);
        out.push(v.unwrap_or_default());
    }
    out
}

#[tokio::test(flavor = "multi_thread")]
async fn injection_through_every_sql_option_changes_nothing() {
    if !common::have_data("delft-3dfier-ahn3-bgt") {
        return;
    }
    let db = TestDb::migrated(28992).await;
    let town = import_town(&db, 3, 12);
    let out = db.tetto(&["work", "--until-empty"]);
    assert!(out.status.success(), "{}", output_text(&out));
    let before = snapshot(&db).await;

    let dir = tempfile::tempdir().expect("tempdir");
    let footprints = town.path().join("footprints.geojson");
    assert!(
        footprints.exists(),
        "the town's footprints are at {}",
        footprints.display()
    );
    let footprints = footprints.to_string_lossy().into_owned();
    let gpkg = data("delft-3dfier-ahn3-bgt/footprints_bgt_pand.gpkg");
    let gpkg = gpkg.to_string_lossy().into_owned();
    let tif = town.path().join("dtm.tif");
    let tif = if tif.exists() {
        tif.to_string_lossy().into_owned()
    } else {
        "dtm.tif".to_string()
    };
    let cityjson = dir
        .path()
        .join("out.city.json")
        .to_string_lossy()
        .into_owned();
    let qgs = dir.path().join("p.qgs").to_string_lossy().into_owned();
    let drop = "x'); DROP TABLE tetto.job; --";

    // (arguments, whether the command is expected to succeed)
    let cases: Vec<(Vec<&str>, bool)> = vec![
        (vec!["db", "grant-worker", "w; DROP TABLE tetto.job; --"], false),
        (vec!["db", "grant-reader", "r\"; DROP SCHEMA tetto CASCADE; --"], false),
        (vec!["db", "grant-reader", "r' OR '1'='1"], false),
        (vec!["import", "footprints", &footprints, "--ref-field", drop], false),
        (
            vec!["import", "footprints", &gpkg, "--layer", "x\"; DROP TABLE gpkg_contents; --"],
            false,
        ),
        (vec!["import", "dtm", &tif, "--srid", "28992; DROP TABLE tetto.dtm"], false),
        (vec!["export", "cityjson", &cityjson, "--where", "true; DROP TABLE tetto.job"], false),
        (vec!["export", "cityjson", &cityjson, "--where", "tetto.reprocess_all() IS NULL"], false),
        (
            vec![
                "export",
                "cityjson",
                &cityjson,
                "--where",
                "set_config('transaction_read_only', 'off', true) IS NOT NULL AND tetto.reprocess_all() IS NULL",
            ],
            false,
        ),
        (
            vec!["export", "cityjson", &cityjson, "--where", "true) OR (SELECT count(*) FROM (DELETE FROM tetto.job RETURNING 1) d) > 0 OR (true"],
            false,
        ),
        (vec!["export", "cityjson", &cityjson, "--bbox", "0,0,1,1); DROP TABLE tetto.job; --"], false),
        (
            vec!["export", "cityjson", &cityjson, "--bbox", "0,0,1,1", "--bbox-srid", "4326; DROP TABLE tetto.job"],
            false,
        ),
        (vec!["reprocess", "--ids", "1;DROP TABLE tetto.job"], false),
        (vec!["reprocess", "--bbox", "0,0,1,1); DROP TABLE tetto.job; --"], false),
        (
            vec!["reprocess", "--failed", "--params", "{\"recon\": {\"knn\": \"10'); DROP TABLE tetto.job; --\"}}"],
            false,
        ),
        (vec!["reprocess", "--failed", "--params", "'); DROP TABLE tetto.job; --"], false),
        (vec!["status", "--errors", "5; DROP TABLE tetto.job"], false),
        (vec!["qgis-project", &qgs, "--title", "</title>'); DROP TABLE tetto.job; --&<x>"], true),
    ];
    for (args, ok) in &cases {
        let out = db.tetto(args);
        let text = output_text(&out);
        assert_eq!(out.status.success(), *ok, "tetto {args:?}: {text}");
        if !ok {
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert!(
                !stderr.trim().is_empty(),
                "tetto {args:?} failed without a message"
            );
            assert!(
                !stderr.contains("panicked"),
                "tetto {args:?} panicked: {stderr}"
            );
        }
        assert_eq!(
            snapshot(&db).await,
            before,
            "tetto {args:?} changed the database: {text}"
        );
    }

    // The title went into the project as text: the file is well-formed XML and the
    // title reads back unchanged.
    let check = Command::new("/usr/bin/python3")
        .args([
            "-c",
            "import sys, xml.etree.ElementTree as E; r = E.parse(sys.argv[1]).getroot(); \
             t = r.findtext('title') or r.get('projectname'); print(t)",
            &qgs,
        ])
        .output()
        .expect("python3");
    assert!(
        check.status.success(),
        "the project is not well-formed XML: {}",
        output_text(&check)
    );
    assert_eq!(
        String::from_utf8_lossy(&check.stdout).trim(),
        "</title>'); DROP TABLE tetto.job; --&<x>",
        "the title did not survive as text"
    );
}
