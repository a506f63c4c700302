//! `tetto demo` against a test database, then every export of its results checked by
//! the tools that read them (cjval) and against the database.

mod common;

use std::path::PathBuf;
use std::process::Command;

use common::{output_text, TestDb};

/// cjval from PATH or ~/.cargo/bin; `scripts/deps.sh` installs it.
fn cjval() -> PathBuf {
    let home = std::env::var("HOME").unwrap_or_default();
    let cargo_bin = PathBuf::from(home).join(".cargo/bin/cjval");
    if cargo_bin.exists() {
        return cargo_bin;
    }
    let found = Command::new("sh")
        .args(["-c", "command -v cjval"])
        .output()
        .unwrap();
    assert!(
        found.status.success(),
        "cjval is missing: scripts/deps.sh installs it (cargo install cjval --features build-binary)"
    );
    PathBuf::from(String::from_utf8_lossy(&found.stdout).trim())
}

/// cjval's output (stdout and stderr) on `args`, reading `stdin` when given. cjval
/// exits 0 whatever it finds: the verdict is in the text.
fn cjval_output(args: &[&str], stdin: Option<&std::path::Path>) -> String {
    let mut cmd = Command::new(cjval());
    cmd.arg("-s").args(args);
    if let Some(p) = stdin {
        cmd.stdin(std::fs::File::open(p).unwrap());
    } else {
        cmd.stdin(std::process::Stdio::null());
    }
    let out = cmd.output().unwrap();
    String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr)
}

/// A CityJSON file: cjval 0.10's one-line summary must be exactly its verdict for a
/// valid file without warnings (the others are "❌ File is invalid" and
/// "🟡 File is valid but has warnings").
fn assert_cjval_file_valid(path: &std::path::Path) {
    let text = cjval_output(&[path.to_str().unwrap()], None);
    assert_eq!(
        text.trim(),
        "✅ File is valid",
        "cjval on {}",
        path.display()
    );
}

/// A CityJSONSeq stream of `lines` lines: cjval's summary must count every line valid,
/// none with warnings and none invalid (each summary line compared word for word).
fn assert_cjval_seq_valid(path: &std::path::Path, lines: usize) {
    let text = cjval_output(&[], Some(path));
    let summary: Vec<Vec<&str>> = text
        .lines()
        .skip_while(|l| !l.contains("SUMMARY"))
        .map(|l| l.split_whitespace().collect())
        .collect();
    let (total, all, none) = (
        lines.to_string(),
        format!("{lines}/{lines}"),
        format!("0/{lines}"),
    );
    for want in [
        vec!["Total", "lines:", total.as_str()],
        vec!["✅", "valid:", all.as_str()],
        vec!["🟡", "warnings:", none.as_str()],
        vec!["❌", "invalid:", none.as_str()],
    ] {
        assert!(
            summary.contains(&want),
            "cjval on {}: no summary line {want:?}:\n{text}",
            path.display()
        );
    }
}

#[tokio::test]
async fn demo_builds_a_valid_town_and_every_export_agrees_with_the_database() {
    let db = TestDb::new().await;
    let dir = tempfile::tempdir().unwrap();
    let out = db.tetto(&[
        "demo",
        "--dir",
        dir.path().to_str().unwrap(),
        "--buildings",
        "16",
        "--seed",
        "7",
    ]);
    assert!(out.status.success(), "{}", output_text(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("summary") && stdout.contains("where to look"),
        "{stdout}"
    );
    assert!(dir.path().join("tetto.qgs").exists());

    let client = db.connect().await;
    let row = client
        .query_one(
            "SELECT count(*), count(*) FILTER (WHERE valid), count(*) FILTER (WHERE lod = '2.2'), \
             (SELECT count(*) FROM tetto.job WHERE state <> 'done') FROM tetto.building",
            &[],
        )
        .await
        .unwrap();
    let (n, valid, lod22, not_done): (i64, i64, i64, i64) =
        (row.get(0), row.get(1), row.get(2), row.get(3));
    assert_eq!(n, 16, "every footprint has a building");
    assert_eq!(valid, n, "every solid valid");
    assert_eq!(not_done, 0);
    assert!(
        lod22 >= 14,
        "LoD2.2 for nearly all of a clean synthetic town: {lod22}"
    );
    assert!(stdout.contains("valid solids      16 (100%)"), "{stdout}");

    // CityJSON 2.0
    let cj = dir.path().join("town.city.json");
    let out = db.tetto(&["export", "cityjson", cj.to_str().unwrap()]);
    assert!(out.status.success(), "{}", output_text(&out));
    assert_cjval_file_valid(&cj);
    let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&cj).unwrap()).unwrap();
    assert_eq!(doc["version"], "2.0");
    let objects = doc["CityObjects"].as_object().unwrap();
    assert_eq!(objects.len() as i64, n);
    let mut roofs_in_json = 0i64;
    for o in objects.values() {
        assert_eq!(o["type"], "Building");
        for g in o["geometry"].as_array().unwrap() {
            if g["lod"] == "2.2" {
                let surfaces = g["semantics"]["surfaces"].as_array().unwrap();
                let values = g["semantics"]["values"][0].as_array().unwrap();
                roofs_in_json += values
                    .iter()
                    .filter(|v| {
                        v.as_u64()
                            .is_some_and(|i| surfaces[i as usize]["type"] == "RoofSurface")
                    })
                    .count() as i64;
            }
        }
    }
    let roofs_in_db: i64 = client
        .query_one(
            "SELECT count(*) FROM tetto.surface s JOIN tetto.building b USING (footprint_id) \
             WHERE s.kind = 'RoofSurface' AND s.lod = '2.2' AND b.lod = '2.2'",
            &[],
        )
        .await
        .unwrap()
        .get(0);
    let lod22_only: i64 = client
        .query_one(
            "SELECT count(*) FROM tetto.building WHERE lod <> '2.2' AND geom_lod22 IS NOT NULL",
            &[],
        )
        .await
        .unwrap()
        .get(0);
    if lod22_only == 0 {
        assert_eq!(
            roofs_in_json, roofs_in_db,
            "roof surfaces of LoD2.2 in CityJSON and in tetto.surface"
        );
    }

    // CityJSONSeq
    let seq = dir.path().join("town.city.jsonl");
    let out = db.tetto(&[
        "export",
        "cityjsonseq",
        seq.to_str().unwrap(),
        "--where",
        "b.lod = '2.2'",
    ]);
    assert!(out.status.success(), "{}", output_text(&out));
    let lines = std::fs::read_to_string(&seq).unwrap();
    assert_eq!(
        lines.lines().count() as i64,
        1 + lod22,
        "header + one feature per LoD2.2 building"
    );
    assert_cjval_seq_valid(&seq, lines.lines().count());

    // OBJ: one f line per stored face when no face has a hole
    let obj = dir.path().join("town.obj");
    let out = db.tetto(&["export", "obj", obj.to_str().unwrap(), "--lod", "2.2"]);
    assert!(out.status.success(), "{}", output_text(&out));
    let text = std::fs::read_to_string(&obj).unwrap();
    let f_lines = text.lines().filter(|l| l.starts_with("f ")).count() as i64;
    let o_lines = text.lines().filter(|l| l.starts_with("o ")).count() as i64;
    let (faces, with_holes): (i64, i64) = {
        let r = client
            .query_one(
                "SELECT coalesce(sum(st_numgeometries(geom_lod22)), 0)::bigint, \
                 count(*) FILTER (WHERE EXISTS (SELECT 1 FROM st_dump(geom_lod22) d WHERE st_nrings(d.geom) > 1)) \
                 FROM tetto.building WHERE geom_lod22 IS NOT NULL",
                &[],
            )
            .await
            .unwrap();
        (r.get(0), r.get(1))
    };
    let with_lod22: i64 = client
        .query_one(
            "SELECT count(*) FROM tetto.building WHERE geom_lod22 IS NOT NULL",
            &[],
        )
        .await
        .unwrap()
        .get(0);
    assert_eq!(o_lines, with_lod22);
    if with_holes == 0 {
        assert_eq!(f_lines, faces, "one f line per face");
    } else {
        assert!(f_lines > faces);
    }
}

#[tokio::test]
async fn exports_refuse_an_unknown_bbox_crs_and_an_empty_selection() {
    let db = TestDb::migrated(28992).await;
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("x.city.json");
    let out = db.tetto(&["export", "cityjson", out_path.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no buildings match"), "{err}");
    assert!(!out_path.exists(), "no file left behind");
    let out = db.tetto(&[
        "export",
        "obj",
        out_path.to_str().unwrap(),
        "--bbox",
        "0,0,1,1",
        "--bbox-srid",
        "999999",
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("999999") && err.lines().count() == 1, "{err}");
    let out = db.tetto(&[
        "export",
        "obj",
        out_path.to_str().unwrap(),
        "--bbox",
        "1,0,0,1",
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("xmin < xmax"));
    // --where is SQL by design, but read-only: a write inside it is refused.
    let out = db.tetto(&[
        "export",
        "cityjson",
        out_path.to_str().unwrap(),
        "--where",
        "(SELECT count(*) FROM tetto.footprint) >= 0; DROP TABLE tetto.job",
    ]);
    assert!(!out.status.success());
    let client = db.connect().await;
    let job_table: bool = client
        .query_one("SELECT to_regclass('tetto.job') IS NOT NULL", &[])
        .await
        .unwrap()
        .get(0);
    assert!(job_table);
}
