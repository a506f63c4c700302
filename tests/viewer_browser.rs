//! `tetto view` on the Delft run, in Debian's headless chromium driven by
//! playwright-core (`tests/clients/viewer_check.cjs`): the page loads the tiles with no
//! error in the console, the canvas is drawn, the pixels follow the chosen colouring,
//! a click on a known building shows its ref, and after its footprint is edited in SQL
//! and a worker pass, a reload shows the new shape.

mod common;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use serde_json::Value;

use common::{output_text, tetto_cmd, TestDb, DELFT};

/// A `tetto view` process, killed when dropped.
struct Viewer {
    child: Child,
    url: String,
}

impl Viewer {
    fn start(db: &TestDb) -> Viewer {
        let mut child = tetto_cmd()
            .env("DATABASE_URL", &db.url)
            .args(["view", "--port", "0"])
            .stdout(Stdio::piped())
            .spawn()
            .expect("starting tetto view");
        let mut line = String::new();
        BufReader::new(child.stdout.take().expect("its stdout"))
            .read_line(&mut line)
            .expect("reading its address");
        let url = line
            .split_whitespace()
            .find(|w| w.starts_with("http://"))
            .unwrap_or_else(|| panic!("no address in {line:?}"))
            .to_string();
        Viewer { child, url }
    }
}

impl Drop for Viewer {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn clients() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/clients")
}

/// What a browser needs here: node, chromium, playwright-core and the vendored CesiumJS.
fn browser_tools() -> Option<PathBuf> {
    let node = tetto::testing::require_tool("node")?;
    tetto::testing::require_tool("chromium")?;
    tetto::testing::require(
        clients()
            .join("node_modules/playwright-core/package.json")
            .exists()
            .then_some(()),
        "playwright-core (tests/clients/node_modules)",
        "scripts/deps.sh --test installs it (npm ci in tests/clients)",
    )?;
    tetto::testing::require(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("viewer/node_modules/cesium/Build/Cesium/Cesium.js")
            .exists()
            .then_some(()),
        "CesiumJS (viewer/node_modules)",
        "scripts/deps.sh installs it (npm ci in viewer)",
    )?;
    Some(node)
}

fn check(node: &Path, url: &str, reference: &str, mode: &str) -> Value {
    let out = Command::new(node)
        .arg(clients().join("viewer_check.cjs"))
        .args([url, reference, mode])
        .output()
        .expect("running the browser");
    assert!(out.status.success(), "{}", output_text(&out));
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

fn share(v: &Value, colouring: &str, what: &str) -> f64 {
    v[colouring][what]
        .as_f64()
        .unwrap_or_else(|| panic!("no {colouring}.{what} in {v}"))
}

#[tokio::test]
async fn the_viewer_shows_delft_in_its_colours_and_follows_an_edit() {
    if !common::have_data(DELFT) {
        return;
    }
    let Some(node) = browser_tools() else {
        return;
    };
    let db = TestDb::migrated(28992).await;
    common::work_delft(&db);
    // A mid-sized LoD2.2 building with the fewest close neighbours.
    let client = db.connect().await;
    let reference: String = client
        .query_one(
            "SELECT b.ref FROM tetto.building b JOIN tetto.footprint f ON f.id = b.footprint_id
             WHERE b.lod = '2.2' AND st_area(f.geom) BETWEEN 60 AND 250
             ORDER BY (SELECT count(*) FROM tetto.footprint g
                       WHERE g.id <> f.id AND st_dwithin(g.geom, f.geom, 3)), st_area(f.geom) DESC, b.ref
             LIMIT 1",
            &[],
        )
        .await
        .unwrap()
        .get(0);

    let viewer = Viewer::start(&db);
    let full = check(&node, &viewer.url, &reference, "full");
    assert_eq!(full["ready"], true, "{full}");
    assert_eq!(
        full["errors"],
        serde_json::json!([]),
        "console errors: {full}"
    );
    // Drawn, in the surface-kind colours: terracotta roofs, no LoD blue.
    assert!(share(&full, "kind", "drawn") > 0.03, "{full}");
    assert!(share(&full, "kind", "roof_red") > 0.15, "{full}");
    assert!(share(&full, "kind", "lod22_blue") < 0.02, "{full}");
    // Coloured by LoD: every Delft building is LoD2.2, so blue.
    assert!(share(&full, "lod", "lod22_blue") > 0.8, "{full}");
    assert!(share(&full, "lod", "roof_red") < 0.02, "{full}");
    assert_eq!(full["clicked_ref"], reference.as_str(), "{full}");

    // The footprint shrunk to 0.6 about its centroid (0.36 of its area), the building
    // rebuilt: a reload (the worker's NOTIFY dropped the cache) shows it that much
    // smaller from above.
    let before = check(&node, &viewer.url, &reference, "shape")["roof_pixels"]
        .as_f64()
        .unwrap();
    assert!(before > 1000.0, "{before} roof pixels of {reference}");
    client
        .execute(
            "UPDATE tetto.footprint SET geom = st_scale(geom, 'POINT(0.6 0.6)'::geometry, st_centroid(geom))
             WHERE ref = $1",
            &[&reference],
        )
        .await
        .unwrap();
    let out = db.tetto(&["work", "--until-empty"]);
    assert!(out.status.success(), "{}", output_text(&out));
    // The notification reaches the viewer's LISTEN connection within milliseconds.
    std::thread::sleep(std::time::Duration::from_secs(1));
    let after = check(&node, &viewer.url, &reference, "shape")["roof_pixels"]
        .as_f64()
        .unwrap();
    assert!(
        after > 0.2 * before && after < 0.55 * before,
        "roof pixels {before} before, {after} after the edit"
    );
}
