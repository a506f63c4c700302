//! Test harness: a fresh PostGIS database per test, the shared data directory, and the
//! `tetto` binary.
//!
//! The server comes from `TETTO_TEST_ADMIN_URL`, else `scripts/pg.sh` (which uses
//! `DATABASE_URL`, the local server, or a private cluster, installing PostGIS when it
//! can). A test that needs PostGIS or `../shared/data` fails when they are missing: it
//! never skips.
#![allow(dead_code)]

pub mod recon_bytes;

use std::path::PathBuf;
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

use tetto::db::DbTarget;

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

/// `../shared/data` (or `TETTO_DATA`); panics when it is missing.
pub fn data_dir() -> PathBuf {
    let dir = std::env::var("TETTO_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|_| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data")));
    assert!(
        dir.is_dir(),
        "the shared test data is missing: expected {} (set TETTO_DATA)",
        dir.display()
    );
    dir
}

/// A path inside the shared data directory, which must exist.
pub fn data(rel: &str) -> PathBuf {
    let p = data_dir().join(rel);
    assert!(p.exists(), "missing shared test data {}", p.display());
    p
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
