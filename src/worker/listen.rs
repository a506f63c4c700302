//! The LISTEN connection: wakes the claim loop when `tetto.queue_footprints` notifies
//! `tetto_jobs`.
//!
//! The connection is driven by `db::connect::forward_notifications` (the usual
//! `connection.await` drops notifications). After every (re)connect it wakes the claim
//! loop once, since notifications sent while disconnected are lost.

use std::sync::Arc;

use tokio_postgres::NoTls;

use super::conn::Backoff;
use super::shutdown::Shutdown;
use super::Shared;
use crate::db::connect::forward_notifications;
use crate::db::queue::{self, CHANNEL};
use crate::db::DbTarget;

pub(crate) async fn listen(target: DbTarget, shared: Arc<Shared>, mut stop: Shutdown) {
    let mut backoff = Backoff::new();
    loop {
        if stop.is_fired() {
            return;
        }
        match target.config().connect(NoTls).await {
            Ok((client, connection)) => {
                let (driver, mut nrx) = forward_notifications(connection);
                match queue::listen(&client).await {
                    Ok(()) => {
                        backoff.reset();
                        tracing::debug!("listening on {CHANNEL}");
                        shared.wake.notify_one();
                        loop {
                            tokio::select! {
                                n = nrx.recv() => match n {
                                    Some(()) => shared.wake.notify_one(),
                                    None => break,
                                },
                                _ = stop.wait() => {
                                    driver.abort();
                                    return;
                                }
                            }
                        }
                    }
                    Err(e) => tracing::warn!(error = %e, "LISTEN failed"),
                }
                driver.abort();
            }
            Err(e) => tracing::debug!(error = %e, "listen connection failed"),
        }
        let wait = backoff.next();
        tokio::select! {
            _ = tokio::time::sleep(wait) => {}
            _ = stop.wait() => return,
        }
    }
}
