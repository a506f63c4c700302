//! The LISTEN connection: wakes the claim loop when `tetto.queue_footprints` notifies
//! `tetto_jobs`.
//!
//! tokio-postgres delivers notifications only to whoever polls the connection with
//! `Connection::poll_message`; the usual `connection.await` drops them. So this task
//! owns its connection and drives it itself. After every (re)connect it wakes the claim
//! loop once, since notifications sent while disconnected are lost.

use std::sync::Arc;

use futures_util::StreamExt;
use tokio_postgres::{AsyncMessage, NoTls};

use super::conn::Backoff;
use super::shutdown::Shutdown;
use super::Shared;
use crate::db::queue::{self, CHANNEL};
use crate::db::DbTarget;

pub(crate) async fn listen(target: DbTarget, shared: Arc<Shared>, mut stop: Shutdown) {
    let mut backoff = Backoff::new();
    loop {
        if stop.is_fired() {
            return;
        }
        match target.config().connect(NoTls).await {
            Ok((client, mut connection)) => {
                let (ntx, mut nrx) = tokio::sync::mpsc::unbounded_channel::<()>();
                let driver = tokio::spawn(async move {
                    let mut messages =
                        futures_util::stream::poll_fn(move |cx| connection.poll_message(cx));
                    while let Some(m) = messages.next().await {
                        match m {
                            Ok(AsyncMessage::Notification(_)) => {
                                if ntx.send(()).is_err() {
                                    return;
                                }
                            }
                            Ok(_) => {}
                            Err(e) => {
                                tracing::debug!(error = %e, "listen connection closed");
                                return;
                            }
                        }
                    }
                });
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
