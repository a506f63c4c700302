//! `tetto work --metrics-addr`: the Prometheus endpoint answers with the counters while a
//! run is going.

mod common;
#[path = "common/hooks.rs"]
mod hooks;

use std::io::{Read, Write};
use std::time::{Duration, Instant};

use common::{tetto_cmd, TestDb};

fn scrape(addr: &str) -> Option<String> {
    let mut s = std::net::TcpStream::connect(addr).ok()?;
    s.set_read_timeout(Some(Duration::from_secs(2))).ok()?;
    s.write_all(b"GET /metrics HTTP/1.1\r\nHost: x\r\n\r\n")
        .ok()?;
    let mut body = String::new();
    s.read_to_string(&mut body).ok()?;
    Some(body)
}

fn metric(text: &str, name: &str) -> Option<f64> {
    text.lines()
        .find(|l| l.starts_with(&format!("{name} ")))
        .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
}

#[tokio::test]
async fn metrics_answer_while_the_worker_runs() {
    let db = TestDb::migrated(28992).await;
    let _town = common::import_town(&db, 3, 8);
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let addr = format!("127.0.0.1:{port}");
    // Slow buildings (test hook) keep the run going while we scrape.
    let mut worker = tetto_cmd()
        .env("DATABASE_URL", &db.url)
        .env(hooks::ENV, hooks::spec("sleep-ms=400"))
        .args([
            "work",
            "--threads",
            "1",
            "--batch",
            "1",
            "--until-empty",
            "--metrics-addr",
            &addr,
        ])
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(30);
    let mut seen_running = None;
    while Instant::now() < deadline {
        if let Some(text) = scrape(&addr) {
            let claimed = metric(&text, "tetto_jobs_claimed_total").unwrap_or(0.0);
            let done = metric(&text, "tetto_jobs_done_total").unwrap_or(0.0);
            if claimed >= 1.0 && done < 8.0 {
                seen_running = Some(text);
                break;
            }
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let text =
        seen_running.expect("the metrics endpoint answered with claimed jobs during the run");
    for name in [
        "tetto_jobs_done_total",
        "tetto_jobs_failed_total",
        "tetto_jobs_rescued_total",
        "tetto_reconstruction_seconds_count",
        "tetto_building_points_count",
    ] {
        assert!(metric(&text, name).is_some(), "{name} missing:\n{text}");
    }
    let status = worker.wait().unwrap();
    assert!(status.success());
}
