//! PostgreSQL restarted in the middle of a run (on a private cluster, never the shared
//! server): the workers reconnect and every building is stored exactly once.

mod common;
#[path = "common/hooks.rs"]
mod hooks;
#[path = "common/queue.rs"]
mod q;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{tetto_cmd, with_dbname};
use tetto::db::DbTarget;

const PG_CTL: &str = "/usr/lib/postgresql/15/bin/pg_ctl";

/// A private cluster, stopped when dropped.
struct Cluster {
    _dir: tempfile::TempDir,
    data: PathBuf,
    url: String,
}

impl Cluster {
    fn start() -> Cluster {
        let dir = tempfile::tempdir().unwrap();
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let out = Command::new("bash")
            .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/pg.sh"))
            .env("TETTO_PG_PRIVATE", "1")
            .env("TETTO_PG_DIR", dir.path())
            .env("TETTO_PG_PORT", port.to_string())
            .env_remove("DATABASE_URL")
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "pg.sh: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let url = String::from_utf8_lossy(&out.stdout).trim().to_string();
        Cluster {
            data: dir.path().join("data"),
            _dir: dir,
            url,
        }
    }

    fn pg_ctl(data: &Path, args: &[&str]) -> bool {
        Command::new("runuser")
            .args(["-u", "postgres", "--", PG_CTL, "-D"])
            .arg(data)
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .map(|s| s.success())
            .unwrap_or(false)
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        Cluster::pg_ctl(&self.data, &["stop", "-m", "immediate", "-w"]);
    }
}

#[tokio::test(flavor = "multi_thread")]
async fn workers_reconnect_after_a_server_restart_and_the_run_completes() {
    let cluster = Cluster::start();
    let admin = DbTarget::parse(&cluster.url).unwrap();
    admin
        .connect()
        .await
        .unwrap()
        .batch_execute("CREATE DATABASE restart_test")
        .await
        .unwrap();
    let url = with_dbname(&cluster.url, "restart_test");
    let target = DbTarget::parse(&url).unwrap();
    {
        let mut c = target.connect().await.unwrap();
        tetto::db::migrate::migrate(&mut c, Some(28992))
            .await
            .unwrap();
        q::seed(&c, 600, "{}", true).await;
    }
    let spawn = || {
        tetto_cmd()
            .env("DATABASE_URL", &url)
            .env(hooks::ENV, hooks::spec("sleep-ms=15"))
            .args(["work", "--until-empty", "--threads", "4", "--batch", "10"])
            .args([
                "--lease-secs",
                "3",
                "--heartbeat-secs",
                "0.5",
                "--poll-secs",
                "0.5",
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let workers = [spawn(), spawn()];
    let c = target.connect().await.unwrap();
    q::wait_until(Duration::from_secs(60), "some buildings", || async {
        q::counts(&c).await.2 >= 100
    })
    .await;
    let done_before = q::counts(&c).await.2;
    assert!(
        done_before < 600,
        "the run finished before the restart; make it longer"
    );
    assert!(
        Cluster::pg_ctl(&cluster.data, &["restart", "-m", "fast", "-w"]),
        "restart failed"
    );
    let t = Instant::now();
    for w in workers {
        let out = w.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(t.elapsed() < Duration::from_secs(120));
    }
    let c = target.connect().await.unwrap();
    assert_eq!(q::counts(&c).await, (0, 0, 600, 0));
    assert_eq!(q::finishes_and_buildings(&c).await, (600, 600));
}
