//! Test harness: a fresh PostGIS database per test, the shared data directory, and the
//! `tetto` binary.
//!
//! The server comes from `TETTO_TEST_ADMIN_URL`, else `scripts/pg.sh` (which uses
//! `DATABASE_URL`, the local server, or a private cluster, installing PostGIS when it
//! can); without one the tests fail. A test that needs `../shared/data` or a client
//! tool asks `have_data`, `require_pyqgis` or `tetto::testing` first: missing, the test
//! fails, or skips and is recorded with `TETTO_ALLOW_SKIP=1` (src/testing.rs).
#![allow(dead_code)]

pub mod recon_bytes;

use std::path::PathBuf;
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

use tetto::db::DbTarget;
use tokio_postgres::config::Host;

/// The superuser URL of the test server, found once per test binary.
pub fn admin_url() -> String {
    static URL: OnceLock<String> = OnceLock::new();
    URL.get_or_init(|| {
        if let Ok(url) = std::env::var("TETTO_TEST_ADMIN_URL") {
            return url;
        }
        let script = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/pg.sh");
        let out = Command::new("bash")
            .arg(script)
            .output()
            .expect("running scripts/pg.sh");
        assert!(
            out.status.success(),
            "no PostGIS server for the tests (scripts/pg.sh failed): {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).trim().to_string()
    })
    .clone()
}

/// A database created for one test and dropped when the value goes out of scope.
pub struct TestDb {
    pub name: String,
    pub target: DbTarget,
    pub url: String,
}

impl TestDb {
    /// Creates an empty database with the PostGIS extensions installed.
    pub async fn new() -> TestDb {
        static N: AtomicUsize = AtomicUsize::new(0);
        let admin = DbTarget::parse(&admin_url()).expect("admin url");
        let name = format!(
            "tetto_test_{}_{}",
            std::process::id(),
            N.fetch_add(1, Ordering::SeqCst)
        );
        let client = admin
            .connect()
            .await
            .expect("connecting to the test server");
        // Two statements: DROP/CREATE DATABASE refuse to run in one implicit transaction.
        for sql in [
            format!("DROP DATABASE IF EXISTS {name}"),
            format!("CREATE DATABASE {name}"),
        ] {
            client
                .batch_execute(&sql)
                .await
                .expect("creating the test database");
        }
        let target = admin.with_dbname(&name);
        let url = with_dbname(&admin_url(), &name);
        TestDb { name, target, url }
    }

    /// Creates a database and migrates it for `srid`.
    pub async fn migrated(srid: i32) -> TestDb {
        let db = TestDb::new().await;
        let mut client = db.connect().await;
        tetto::db::migrate::migrate(&mut client, Some(srid))
            .await
            .expect("migrating the test database");
        db
    }

    pub async fn connect(&self) -> tokio_postgres::Client {
        self.target
            .connect()
            .await
            .expect("connecting to the test database")
    }

    /// Runs the `tetto` binary against this database.
    pub fn tetto(&self, args: &[&str]) -> Output {
        tetto_cmd()
            .env("DATABASE_URL", &self.url)
            .args(args)
            .output()
            .expect("running tetto")
    }
}

impl Drop for TestDb {
    fn drop(&mut self) {
        let name = self.name.clone();
        // Drop runs inside a test's runtime: use a thread with its own runtime.
        let _ = std::thread::spawn(move || {
            let rt = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
                .ok()?;
            rt.block_on(async move {
                let admin = DbTarget::parse(&admin_url()).ok()?;
                let client = admin.connect().await.ok()?;
                client
                    .batch_execute(&format!("DROP DATABASE IF EXISTS {name} WITH (FORCE)"))
                    .await
                    .ok()
            })
        })
        .join();
    }
}

/// Replaces the database name in a `postgres://` URL.
pub fn with_dbname(url: &str, dbname: &str) -> String {
    tetto::db::connect::url_with_dbname(url, dbname)
}

/// `url` (a `postgres://user@host/db` URL without a password) with `password` given for
/// its user, for the tests that check a password stays out of what tetto writes. Asserts
/// that the password is really in the result, so that such a test cannot pass on a URL
/// that never had one.
pub fn with_password(url: &str, password: &str) -> String {
    let (scheme, rest) = url
        .split_once("://")
        .unwrap_or_else(|| panic!("{url} is not a URL"));
    let (user, host) = rest
        .split_once('@')
        .unwrap_or_else(|| panic!("{url} names no user"));
    assert!(!user.contains(':'), "{url} has a password already");
    let with = format!("{scheme}://{user}:{password}@{host}");
    let (before, after) = (
        DbTarget::parse(url).expect("parsing the test URL"),
        DbTarget::parse(&with).expect("parsing the test URL with a password"),
    );
    assert_eq!(after.config().get_password(), Some(password.as_bytes()));
    assert_eq!(after.config().get_user(), before.config().get_user());
    assert_eq!(after.config().get_dbname(), before.config().get_dbname());
    with
}

/// Writes a generated town to a tempdir and imports its footprints and points (no
/// DTM: the ground comes from the points) into `db`.
pub fn import_town(db: &TestDb, seed: u64, buildings: usize) -> tempfile::TempDir {
    use tetto::synth::{self, TownParams};
    let dir = tempfile::tempdir().expect("tempdir");
    let town = synth::generate_town(&TownParams {
        seed,
        buildings,
        ..TownParams::default()
    });
    let files = synth::write_town(&town, dir.path()).expect("writing the town");
    for args in [
        vec![
            "import",
            "footprints",
            files.footprints.to_str().unwrap(),
            "--ref-field",
            "ref",
        ],
        vec!["import", "points", files.points.to_str().unwrap()],
    ] {
        let out = db.tetto(&args);
        assert!(out.status.success(), "{}", output_text(&out));
    }
    dir
}

/// The town of `tetto demo` (its seed and size) imported into a fresh database and
/// reconstructed by `tetto work`: the tables as a user's GIS finds them.
pub async fn worked_demo_town() -> (TestDb, tempfile::TempDir) {
    let db = TestDb::migrated(28992).await;
    let town = import_town(&db, 1, 120);
    let out = db.tetto(&["work", "--until-empty"]);
    assert!(out.status.success(), "{}", output_text(&out));
    (db, town)
}

/// The Delft test area in `../shared/data`.
pub const DELFT: &str = "delft-3dfier-ahn3-bgt";

/// Delft's BGT footprints (refs from `identificatiebagpnd`) imported into `db`. The
/// caller asked [`have_data`] for [`DELFT`] first.
pub fn import_delft_footprints(db: &TestDb) {
    let fp = data(&format!("{DELFT}/footprints_bgt_pand.gpkg"));
    let fp = fp.to_str().expect("utf-8 path");
    let out = db.tetto(&[
        "import",
        "footprints",
        fp,
        "--ref-field",
        "identificatiebagpnd",
    ]);
    assert!(out.status.success(), "{}", output_text(&out));
}

/// The first column of every row `sql` returns.
pub async fn column<T>(client: &tokio_postgres::Client, sql: &str) -> Vec<T>
where
    T: for<'a> tokio_postgres::types::FromSql<'a>,
{
    client
        .query(sql, &[])
        .await
        .unwrap_or_else(|e| panic!("{sql}: {e}"))
        .iter()
        .map(|r| r.get(0))
        .collect()
}

/// Delft's BGT footprints (refs from `identificatiebagpnd`) and both AHN3 tiles
/// imported into `db` and reconstructed by `tetto work`; returns the two LAZ paths. The
/// caller asked [`have_data`] for [`DELFT`] first.
pub fn work_delft(db: &TestDb) -> [String; 2] {
    let path = |rel: &str| data(&format!("{DELFT}/{rel}")).display().to_string();
    let laz = [
        path("ahn3/ahn3_cropped_1.laz"),
        path("ahn3/ahn3_cropped_2.laz"),
    ];
    import_delft_footprints(db);
    for args in [
        vec!["import", "points", "--srid", "28992", &laz[0], &laz[1]],
        vec!["work", "--until-empty"],
    ] {
        let out = db.tetto(&args);
        assert!(out.status.success(), "{}", output_text(&out));
    }
    laz
}

/// The host of a test database as GDAL and QGIS connection strings want it.
pub fn host_of(db: &TestDb) -> String {
    match db.target.config().get_hosts().first() {
        Some(Host::Tcp(h)) => h.clone(),
        #[cfg(unix)]
        Some(Host::Unix(p)) => p.display().to_string(),
        None => "localhost".to_string(),
    }
}

/// A `tetto` command with a clean environment for the database variables.
pub fn tetto_cmd() -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_tetto"));
    for v in [
        "DATABASE_URL",
        "PGHOST",
        "PGPORT",
        "PGUSER",
        "PGPASSWORD",
        "PGDATABASE",
    ] {
        cmd.env_remove(v);
    }
    cmd.env("RUST_LOG", "warn");
    cmd
}

/// Whether the shared data `rel` (a file or a directory of `../shared/data` or
/// `TETTO_DATA`) is there; missing, it fails the test unless skips are allowed
/// (`tetto::testing`), when the caller returns. A test asks first, then reads the files
/// with [`data`].
pub fn have_data(rel: &str) -> bool {
    tetto::testing::require_data(rel).is_some()
}

/// A path inside the shared data directory, which must exist (the test asked
/// [`have_data`] for its directory first).
pub fn data(rel: &str) -> PathBuf {
    let p = tetto::testing::data_dir().join(rel);
    assert!(p.exists(), "missing shared test data {}", p.display());
    p
}

/// The system Python (where Debian's python3-qgis installs) used for the PyQGIS scripts.
pub const PYTHON: &str = "/usr/bin/python3";

/// Whether PyQGIS runs headless; missing, it fails the test unless skips are allowed
/// (`tetto::testing`), when the caller returns.
pub fn require_pyqgis() -> bool {
    let runs = Command::new(PYTHON)
        .args(["-c", "import qgis.core"])
        .env("QT_QPA_PLATFORM", "offscreen")
        .output()
        .is_ok_and(|o| o.status.success());
    tetto::testing::require(
        runs.then_some(()),
        &format!("PyQGIS ({PYTHON} cannot import qgis.core)"),
        "scripts/deps.sh --test installs it (Debian qgis and python3-qgis)",
    )
    .is_some()
}

/// The number printed after `label` in a command's output `text`, e.g. 97.1 for
/// "quality" in "... quality 97.1 % ..."; panics, naming both, when there is none.
pub fn figure(text: &str, label: &str) -> f64 {
    let at = text
        .find(label)
        .unwrap_or_else(|| panic!("no '{label}' in: {text}"));
    text[at + label.len()..]
        .split_whitespace()
        .next()
        .and_then(|v| v.trim_end_matches([',', '%']).parse().ok())
        .unwrap_or_else(|| panic!("no number after '{label}' in: {text}"))
}

/// stdout + stderr of a finished command, for assertion messages.
pub fn output_text(out: &Output) -> String {
    format!(
        "status {:?}\nstdout:\n{}\nstderr:\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}
