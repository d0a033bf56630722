//! The commands' side (`planner yard add|status|history`): one request to the office over
//! Zenoh, as a crawler asks, and its reply.

use crate::YardError;
use crate::proto::{self, Caller, Reply, Request};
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
        Caller {
            protocol: proto::PROTOCOL,
            name: "client".into(),
            key: self.key.clone(),
            session: self.session.zid().to_string(),
        }
    }

    /// One request, tried until the office answers or `wait` is up.
    pub async fn ask(&self, r: &Request, wait: Duration) -> Result<Reply, YardError> {
        let deadline = tokio::time::Instant::now() + wait;
        let payload = serde_json::to_vec(r).unwrap_or_default();
        loop {
            let replies = self
                .session
                .get(proto::office_key(&self.yard))
                .payload(payload.clone())
                .timeout(Duration::from_secs(10))
                .await
                .map_err(|e| YardError::Network(e.to_string()))?;
            if let Ok(reply) = replies.recv_async().await {
                let s = reply.result().map_err(|e| {
                    YardError::Network(e.payload().try_to_string().unwrap_or_default().into_owned())
                })?;
                return serde_json::from_slice(&s.payload().to_bytes())
                    .map_err(|e| YardError::Network(format!("the office's reply: {e}")));
            }
            if tokio::time::Instant::now() >= deadline {
                return Err(YardError::Unreachable);
            }
            tokio::time::sleep(Duration::from_millis(300)).await;
        }
    }

    /// Closes the session.
    pub async fn close(self) {
        let _ = self.session.close().await;
    }
}
