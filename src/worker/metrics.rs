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
    /// The largest observation, in millionths of the unit.
    max_micros: AtomicU64,
}

impl Histogram {
    fn new(bounds: &'static [f64]) -> Histogram {
        Histogram {
            bounds,
            counts: (0..=bounds.len()).map(|_| AtomicU64::new(0)).collect(),
            sum_micros: AtomicU64::new(0),
            max_micros: AtomicU64::new(0),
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
        let micros = (v.max(0.0) * 1e6) as u64;
        self.sum_micros.fetch_add(micros, Ordering::Relaxed);
        self.max_micros.fetch_max(micros, Ordering::Relaxed);
    }

    /// Observations so far.
    pub fn count(&self) -> u64 {
        self.counts.iter().map(|c| c.load(Ordering::Relaxed)).sum()
    }

    /// The bound of the first bucket holding at least the share `q` of the
    /// observations (an upper bound of the `q` quantile); the largest observation when
    /// that is in the +Inf bucket or smaller; `None` before any observation.
    pub fn quantile_bound(&self, q: f64) -> Option<f64> {
        let n = self.count();
        if n == 0 {
            return None;
        }
        let max = self.max();
        let want = (q.clamp(0.0, 1.0) * n as f64).ceil().max(1.0) as u64;
        let mut cumulative = 0;
        for (i, c) in self.counts.iter().enumerate() {
            cumulative += c.load(Ordering::Relaxed);
            if cumulative >= want {
                return Some(self.bounds.get(i).map_or(max, |b| b.min(max)));
            }
        }
        Some(max)
    }

    /// The largest observation (0 before any).
    pub fn max(&self) -> f64 {
        self.max_micros.load(Ordering::Relaxed) as f64 / 1e6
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
    /// Round trip of a claim that returned jobs.
    pub claim_seconds: Histogram,
    /// Round trip of one finish: the models and completions of a group, one transaction.
    pub store_seconds: Histogram,
}

/// Bounds for database round trips, s: fine where a healthy queue answers.
const ROUND_TRIP_BOUNDS: &[f64] = &[
    0.0005, 0.001, 0.002, 0.003, 0.005, 0.0075, 0.01, 0.02, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 10.0,
];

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
            claim_seconds: Histogram::new(ROUND_TRIP_BOUNDS),
            store_seconds: Histogram::new(ROUND_TRIP_BOUNDS),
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
        self.claim_seconds.render(
            "tetto_claim_seconds",
            "round trip of a claim that returned jobs",
            &mut out,
        );
        self.store_seconds.render(
            "tetto_store_seconds",
            "round trip of storing a group of results (one transaction)",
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
        assert!(text.contains("tetto_claim_seconds_count 0"), "{text}");
    }

    #[test]
    fn a_quantile_bound_is_the_bucket_bound_that_covers_the_share_capped_by_the_max() {
        let h = Histogram::new(&[0.001, 0.01, 0.1]);
        assert_eq!(h.quantile_bound(0.5), None);
        for v in [0.0005; 98] {
            h.observe(v);
        }
        h.observe(0.05);
        h.observe(0.07);
        assert_eq!(h.count(), 100);
        assert_eq!(h.quantile_bound(0.5), Some(0.001));
        assert_eq!(h.quantile_bound(0.98), Some(0.001));
        // The 99th observation is in (0.01, 0.1]; nothing was over 0.07.
        assert_eq!(h.quantile_bound(0.99), Some(0.07));
        assert_eq!(h.max(), 0.07);
        h.observe(3.0);
        assert_eq!(h.quantile_bound(1.0), Some(3.0));
    }
}
