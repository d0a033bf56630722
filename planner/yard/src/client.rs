//! The commands' side (`planner yard add|status|history`): one request to the office over
//! Zenoh, as a crawler asks, and its reply.

use crate::YardError;
use crate::proto::{Caller, Reply, Request};
use std::time::Duration;

/// A session to the office for one command.
pub struct Client {
    session: zenoh::Session,
    yard: String,
    key: Option<String>,
}

impl Client {
    /// Connects (in the background: the first request waits for the office up to `wait`).
    pub async fn connect(
        zenoh_cfg: zenoh::Config,
        yard: &str,
        key: Option<String>,
    ) -> Result<Client, YardError> {
        Ok(Client {
            session: crate::net::open(zenoh_cfg).await?,
            yard: yard.to_string(),
            key,
        })
    }

    /// Who asks.
    pub fn caller(&self) -> Caller {
        Caller::new("client", self.key.clone(), &self.session)
    }

    /// One request, tried until the office answers or `wait` is up.
    pub async fn ask(&self, r: &Request, wait: Duration) -> Result<Reply, YardError> {
        let deadline = tokio::time::Instant::now() + wait;
        let payload = serde_json::to_vec(r).unwrap_or_default();
        loop {
            match crate::net::ask(&self.session, &self.yard, payload.clone()).await {
                Err(YardError::Unreachable) if tokio::time::Instant::now() < deadline => {
                    tokio::time::sleep(Duration::from_millis(300)).await
                }
                other => return other,
            }
        }
    }

    /// Closes the session.
    pub async fn close(self) {
        let _ = self.session.close().await;
    }
}
