//! Reconnecting connections for the worker's tasks, with exponential backoff.
//!
//! A lost connection (server restart, network) is noticed through
//! `Client::is_closed` or a transient error, and reopened on next use; meanwhile the
//! loops keep their work in memory and retry.

use std::sync::Arc;
use std::time::{Duration, Instant};

use tokio::sync::Mutex;
use tokio_postgres::Client;

use super::shutdown::Shutdown;
use crate::db::DbTarget;

/// Doubling delays from 100 ms to 5 s, each scaled by a random 50-100 % so that
/// workers that lost the server together do not come back together.
#[derive(Debug)]
pub(crate) struct Backoff {
    next: Duration,
}

const BACKOFF_START: Duration = Duration::from_millis(100);
const BACKOFF_CAP: Duration = Duration::from_secs(5);

impl Backoff {
    pub(crate) fn new() -> Backoff {
        Backoff {
            next: BACKOFF_START,
        }
    }

    pub(crate) fn reset(&mut self) {
        self.next = BACKOFF_START;
    }

    pub(crate) fn next(&mut self) -> Duration {
        let d = self.next.mul_f64(0.5 + rand::random::<f64>() / 2.0);
        self.next = (self.next * 2).min(BACKOFF_CAP);
        d
    }
}

/// Opens a connection, retrying with backoff until it succeeds or `stop` fires.
pub(crate) async fn connect_backoff(
    target: &DbTarget,
    what: &str,
    stop: &mut Shutdown,
) -> Option<Client> {
    let mut backoff = Backoff::new();
    loop {
        if stop.is_fired() {
            return None;
        }
        match target.connect().await {
            Ok(c) => return Some(c),
            Err(e) => {
                let wait = backoff.next();
                tracing::warn!(connection = what, error = %e, retry_in_ms = wait.as_millis() as u64, "database unreachable");
                tokio::select! {
                    _ = tokio::time::sleep(wait) => {}
                    _ = stop.wait() => return None,
                }
            }
        }
    }
}

/// A shared client, reopened when it has closed. Queries from several tasks on one
/// client pipeline; transactions need their own connection (see the finisher).
pub(crate) struct Conn {
    target: DbTarget,
    what: &'static str,
    client: Mutex<Option<Arc<Client>>>,
}

impl Conn {
    pub(crate) fn new(target: DbTarget, what: &'static str) -> Conn {
        Conn {
            target,
            what,
            client: Mutex::new(None),
        }
    }

    /// The open client, reconnecting first if needed; `None` once `stop` fires.
    pub(crate) async fn get(&self, stop: &mut Shutdown) -> Option<Arc<Client>> {
        let mut slot = self.client.lock().await;
        if let Some(c) = slot.as_ref().filter(|c| !c.is_closed()) {
            return Some(c.clone());
        }
        let c = Arc::new(connect_backoff(&self.target, self.what, stop).await?);
        *slot = Some(c.clone());
        Some(c)
    }

    /// Like [`Conn::get`], giving up at `deadline` (used while shutting down).
    pub(crate) async fn get_until(&self, deadline: Instant) -> Option<Arc<Client>> {
        let (trigger, mut stop) = super::shutdown::channel();
        let left = deadline.saturating_duration_since(Instant::now());
        tokio::select! {
            c = self.get(&mut stop) => c,
            _ = tokio::time::sleep(left) => {
                trigger.fire();
                None
            }
        }
    }
}
