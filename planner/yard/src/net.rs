//! Zenoh sessions as the yard opens them: TCP, no multicast scouting (a yard network is
//! configured, not discovered), the office listening, crawlers and commands connecting to it.
//! A Zenoh configuration file (`--zenoh-config`) replaces these defaults entirely, for TLS or
//! user/password authentication.

use crate::YardError;
use crate::proto::{self, Reply};
use std::path::Path;

/// Where the office listens, and where the others connect, unless told.
pub const DEFAULT_ENDPOINT: &str = "tcp/127.0.0.1:7447";

/// How an endpoint is named when it is not valid JSON text.
fn quoted(list: &[&str]) -> String {
    serde_json::to_string(list).unwrap_or_else(|_| "[]".into())
}

/// The session's config: `listen` for the office, `connect` for the others, who wait for the
/// office at most `wait` when opening (none: as long as it takes; a crawler started before
/// the office waits for it).
pub fn config(
    file: Option<&Path>,
    listen: Option<&str>,
    connect: Option<&str>,
    wait: Option<std::time::Duration>,
) -> Result<zenoh::Config, YardError> {
    let mut c = match file {
        Some(f) => zenoh::Config::from_file(f)
            .map_err(|e| YardError::Config(format!("{}: {e}", f.display())))?,
        None => zenoh::Config::default(),
    };
    let set = |c: &mut zenoh::Config, k: &str, v: &str| {
        c.insert_json5(k, v)
            .map_err(|e| YardError::Config(format!("zenoh {k} = {v}: {e}")))
    };
    if file.is_none() {
        set(&mut c, "mode", "\"peer\"")?;
        set(&mut c, "scouting/multicast/enabled", "false")?;
        let ms = wait.map_or(-1, |w| w.as_millis() as i64);
        set(&mut c, "connect/timeout_ms", &ms.to_string())?;
        set(
            &mut c,
            "connect/exit_on_failure",
            if wait.is_some() { "true" } else { "false" },
        )?;
        set(&mut c, "listen/endpoints", "[]")?;
    }
    if let Some(l) = listen {
        set(&mut c, "listen/endpoints", &quoted(&[l]))?;
    }
    if let Some(e) = connect {
        set(&mut c, "connect/endpoints", &quoted(&[e]))?;
    }
    Ok(c)
}

/// Opens a session.
pub async fn open(c: zenoh::Config) -> Result<zenoh::Session, YardError> {
    zenoh::open(c)
        .await
        .map_err(|e| YardError::Network(format!("cannot open the Zenoh session: {e}")))
}

/// How long one query to the office may take.
const ASK_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(10);

/// One query to the office and its reply: `Unreachable` when no office answered.
pub async fn ask(
    session: &zenoh::Session,
    yard: &str,
    payload: Vec<u8>,
) -> Result<Reply, YardError> {
    let replies = session
        .get(proto::office_key(yard))
        .payload(payload)
        .timeout(ASK_TIMEOUT)
        .await
        .map_err(|e| YardError::Network(e.to_string()))?;
    let reply = replies
        .recv_async()
        .await
        .map_err(|_| YardError::Unreachable)?;
    let sample = reply.result().map_err(|e| {
        YardError::Network(format!(
            "the office answered an error: {}",
            e.payload().try_to_string().unwrap_or_default()
        ))
    })?;
    serde_json::from_slice(&sample.payload().to_bytes())
        .map_err(|e| YardError::Network(format!("the office's reply: {e}")))
}
