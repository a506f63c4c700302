//! Prometheus metrics of a worker: counters of jobs and histograms of reconstruction
//! time and points per building, served as text on `--metrics-addr`.
//!
//! Plain atomics: the worker's tasks and threads update them without locks, and the
//! HTTP task only reads them.

use std::fmt::Write as _;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use tokio::io::{AsyncReadExt, AsyncWriteExt};

use super::Shutdown;

/// A histogram with fixed upper bounds (Prometheus `le` buckets).
#[derive(Debug)]
pub struct Histogram {
    bounds: &'static [f64],
    /// One count per bound, plus +Inf.
    counts: Vec<AtomicU64>,
    /// Sum of observations, in millionths of the unit.
    sum_micros: AtomicU64,
}

impl Histogram {
    fn new(bounds: &'static [f64]) -> Histogram {
        Histogram {
            bounds,
            counts: (0..=bounds.len()).map(|_| AtomicU64::new(0)).collect(),
            sum_micros: AtomicU64::new(0),
        }
    }

    /// Records one observation.
    pub fn observe(&self, v: f64) {
        let i = self
            .bounds
            .iter()
            .position(|b| v <= *b)
            .unwrap_or(self.bounds.len());
        self.counts[i].fetch_add(1, Ordering::Relaxed);
        self.sum_micros
            .fetch_add((v.max(0.0) * 1e6) as u64, Ordering::Relaxed);
    }

    fn render(&self, name: &str, help: &str, out: &mut String) {
        let _ = writeln!(out, "# HELP {name} {help}\n# TYPE {name} histogram");
        let mut cumulative = 0;
        for (i, c) in self.counts.iter().enumerate() {
            cumulative += c.load(Ordering::Relaxed);
            let le = self
                .bounds
                .get(i)
                .map_or("+Inf".to_string(), |b| b.to_string());
            let _ = writeln!(out, "{name}_bucket{{le=\"{le}\"}} {cumulative}");
        }
        let sum = self.sum_micros.load(Ordering::Relaxed) as f64 / 1e6;
        let _ = writeln!(out, "{name}_sum {sum}\n{name}_count {cumulative}");
    }
}

/// What a worker has done since it started.
#[derive(Debug)]
pub struct Metrics {
    pub claimed: AtomicU64,
    pub stored: AtomicU64,
    pub failed: AtomicU64,
    pub lost: AtomicU64,
    pub released: AtomicU64,
    pub rescued: AtomicU64,
    pub recon_seconds: Histogram,
    pub points: Histogram,
}

impl Default for Metrics {
    fn default() -> Metrics {
        Metrics {
            claimed: AtomicU64::new(0),
            stored: AtomicU64::new(0),
            failed: AtomicU64::new(0),
            lost: AtomicU64::new(0),
            released: AtomicU64::new(0),
            rescued: AtomicU64::new(0),
            recon_seconds: Histogram::new(&[
                0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 5.0, 30.0,
            ]),
            points: Histogram::new(&[100.0, 300.0, 1e3, 3e3, 1e4, 3e4, 1e5, 1e6]),
        }
    }
}

impl Metrics {
    /// The Prometheus text exposition of every metric.
    pub fn render(&self) -> String {
        let mut out = String::new();
        let counters = [
            ("tetto_jobs_claimed_total", "jobs claimed", &self.claimed),
            ("tetto_jobs_done_total", "buildings stored", &self.stored),
            (
                "tetto_jobs_failed_total",
                "jobs failed or sent back for a retry",
                &self.failed,
            ),
            (
                "tetto_jobs_lost_total",
                "results refused because the lease had moved on",
                &self.lost,
            ),
            (
                "tetto_jobs_released_total",
                "jobs given back at shutdown",
                &self.released,
            ),
            (
                "tetto_jobs_rescued_total",
                "expired leases made claimable again",
                &self.rescued,
            ),
        ];
        for (name, help, v) in counters {
            let _ = writeln!(
                out,
                "# HELP {name} {help}\n# TYPE {name} counter\n{name} {}",
                v.load(Ordering::Relaxed)
            );
        }
        self.recon_seconds.render(
            "tetto_reconstruction_seconds",
            "time to reconstruct one building",
            &mut out,
        );
        self.points.render(
            "tetto_building_points",
            "points stored per building",
            &mut out,
        );
        out
    }
}

/// Serves `GET /metrics` (any path, in fact) on `addr` until shutdown.
pub async fn serve(
    addr: SocketAddr,
    metrics: Arc<Metrics>,
    mut shutdown: Shutdown,
) -> std::io::Result<()> {
    let listener = tokio::net::TcpListener::bind(addr).await?;
    tracing::info!(%addr, "serving metrics");
    loop {
        let (mut stream, _) = tokio::select! {
            r = listener.accept() => r?,
            _ = shutdown.wait() => return Ok(()),
        };
        let metrics = metrics.clone();
        tokio::spawn(async move {
            // The request itself does not matter; read what is there and answer.
            let mut buf = [0u8; 1024];
            let _ = tokio::time::timeout(std::time::Duration::from_secs(2), stream.read(&mut buf))
                .await;
            let body = metrics.render();
            let response = format!(
                "HTTP/1.1 200 OK\r\ncontent-type: text/plain; version=0.0.4\r\ncontent-length: {}\r\nconnection: close\r\n\r\n{body}",
                body.len()
            );
            let _ = stream.write_all(response.as_bytes()).await;
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histograms_are_cumulative_and_counters_render() {
        let m = Metrics::default();
        m.claimed.fetch_add(3, Ordering::Relaxed);
        m.recon_seconds.observe(0.004);
        m.recon_seconds.observe(0.5);
        let text = m.render();
        assert!(text.contains("tetto_jobs_claimed_total 3"), "{text}");
        assert!(
            text.contains("tetto_reconstruction_seconds_bucket{le=\"0.005\"} 1"),
            "{text}"
        );
        assert!(
            text.contains("tetto_reconstruction_seconds_bucket{le=\"+Inf\"} 2"),
            "{text}"
        );
        assert!(
            text.contains("tetto_reconstruction_seconds_count 2"),
            "{text}"
        );
    }
}
