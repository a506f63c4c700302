//! A tiny shutdown flag: set once (SIGTERM/SIGINT, or a test), awaited by every loop.
//!
//! A `watch` channel rather than a `broadcast`: late subscribers see the current value,
//! so a task started after the signal still stops at once.

use tokio::sync::watch;

/// The sending half: [`Trigger::fire`] asks every [`Shutdown`] to stop.
#[derive(Debug, Clone)]
pub struct Trigger(std::sync::Arc<watch::Sender<bool>>);

/// The receiving half, cheap to clone.
#[derive(Debug, Clone)]
pub struct Shutdown(watch::Receiver<bool>);

/// A new trigger and its first receiver.
pub fn channel() -> (Trigger, Shutdown) {
    let (tx, rx) = watch::channel(false);
    (Trigger(std::sync::Arc::new(tx)), Shutdown(rx))
}

impl Trigger {
    /// Asks everyone to stop; idempotent.
    pub fn fire(&self) {
        self.0.send_replace(true);
    }

    /// Another receiver.
    pub fn subscribe(&self) -> Shutdown {
        Shutdown(self.0.subscribe())
    }
}

impl Shutdown {
    /// A receiver that never fires.
    pub fn never() -> Shutdown {
        let (tx, rx) = watch::channel(false);
        // Keep the sender alive for the program's life so `wait` pends forever.
        std::mem::forget(tx);
        Shutdown(rx)
    }

    /// Whether stopping was asked for.
    pub fn is_fired(&self) -> bool {
        *self.0.borrow()
    }

    /// Resolves once stopping is asked for (or the trigger is gone).
    pub async fn wait(&mut self) {
        let _ = self.0.wait_for(|v| *v).await;
    }
}

/// Fires `trigger` on SIGTERM or SIGINT (Ctrl-C).
pub fn on_signals(trigger: Trigger) {
    tokio::spawn(async move {
        #[cfg(unix)]
        {
            use tokio::signal::unix::{signal, SignalKind};
            let (Ok(mut term), Ok(mut int)) = (
                signal(SignalKind::terminate()),
                signal(SignalKind::interrupt()),
            ) else {
                tracing::warn!("cannot install signal handlers; stop with SIGKILL");
                return;
            };
            tokio::select! {
                _ = term.recv() => tracing::info!("SIGTERM: finishing the work in hand"),
                _ = int.recv() => tracing::info!("SIGINT: finishing the work in hand"),
            }
        }
        #[cfg(not(unix))]
        {
            let _ = tokio::signal::ctrl_c().await;
        }
        trigger.fire();
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn a_late_subscriber_sees_an_earlier_fire() {
        let (t, mut early) = channel();
        t.fire();
        let mut late = t.subscribe();
        late.wait().await;
        early.wait().await;
        assert!(late.is_fired() && early.is_fired());
    }
}
