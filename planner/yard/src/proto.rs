//! What crosses the yard's Zenoh network: the key expressions (namespaced by the yard's name,
//! one session per crawler) and the messages, JSON but for uploads, whose documents travel as
//! raw bytes after a JSON header.
//!
//! - `yard/<yard>/office`: the office's queryable; every request (hello, next, upload, add,
//!   status, history) is a query answered by one reply, so the asker knows it arrived.
//! - `yard/<yard>/crawler/<name>`: the crawler's liveliness token (lost with its session).
//! - `yard/<yard>/crawler/<name>/state`: the crawler's live state, published once a second.
//! - `yard/<yard>/crawler/<name>/cancel`: the office asks a crawler to stop a plate another
//!   crawler has completed.

use crate::kit::Kit;
use serde::{Deserialize, Serialize};

/// The protocol's version; an office refuses a crawler or a client on another.
pub const PROTOCOL: u32 = 1;

/// The office's queryable.
pub fn office_key(yard: &str) -> String {
    format!("yard/{yard}/office")
}

/// A crawler's liveliness token.
pub fn alive_key(yard: &str, name: &str) -> String {
    format!("yard/{yard}/crawler/{name}")
}

/// Every crawler's liveliness token.
pub fn alive_all(yard: &str) -> String {
    format!("yard/{yard}/crawler/*")
}

/// A crawler's live state.
pub fn state_key(yard: &str, name: &str) -> String {
    format!("yard/{yard}/crawler/{name}/state")
}

/// Every crawler's live state.
pub fn state_all(yard: &str) -> String {
    format!("yard/{yard}/crawler/*/state")
}

/// Where the office tells a crawler to stop a plate.
pub fn cancel_key(yard: &str, name: &str) -> String {
    format!("yard/{yard}/crawler/{name}/cancel")
}

/// The crawler's name in one of the keys above.
pub fn crawler_of(key: &str) -> Option<&str> {
    let mut parts = key.split('/');
    match (parts.next(), parts.next(), parts.next(), parts.next()) {
        (Some("yard"), Some(_), Some("crawler"), Some(name)) => Some(name),
        _ => None,
    }
}

/// Who asks, and their proof: the yard's shared key when the office has one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Caller {
    /// The protocol version the caller speaks.
    pub protocol: u32,
    /// A crawler's name, or `client` for the commands.
    pub name: String,
    /// The yard's shared key, when the office's config sets one.
    pub key: Option<String>,
    /// The caller's Zenoh session id (a crawler restarted has a new one).
    pub session: String,
}

impl Caller {
    /// A caller on this protocol, from its session.
    pub fn new(name: &str, key: Option<String>, session: &zenoh::Session) -> Caller {
        Caller {
            protocol: PROTOCOL,
            name: name.to_string(),
            key,
            session: session.zid().to_string(),
        }
    }
}

/// A plate for the queue, as `planner yard add` reads it: a mission's text and where it came
/// from (a file, or a delivery note's line).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NewPlate {
    /// The file or `note.csv line 4`.
    pub source: String,
    /// The mission, YAML.
    pub mission_yaml: String,
    /// The delivery it arrived in, if the note says.
    pub delivery: Option<String>,
}

/// A request to the office.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "request", rename_all = "kebab-case")]
pub enum Request {
    /// A crawler joining, with its kit.
    Hello {
        /// Who.
        caller: Caller,
        /// What it can inspect.
        kit: Kit,
    },
    /// A crawler free for its next plate.
    Next {
        /// Who.
        caller: Caller,
    },
    /// Plates for the queue.
    Add {
        /// Who.
        caller: Caller,
        /// The plates.
        plates: Vec<NewPlate>,
    },
    /// The delivery, the crawlers and the plan.
    Status {
        /// Who.
        caller: Caller,
    },
    /// Every inspection of a plate or of a heat.
    History {
        /// Who.
        caller: Caller,
        /// The plate's id.
        plate: Option<String>,
        /// The heat (cast) number.
        heat: Option<String>,
    },
}

/// A plate given to a crawler.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Assignment {
    /// The queue entry.
    pub entry: String,
    /// The run's id: the upload is recorded under it, once.
    pub run_id: String,
    /// The plate.
    pub plate_id: String,
    /// The mission, YAML.
    pub mission_yaml: String,
    /// Expected inspection time, s.
    pub expected_s: f64,
}

/// A crawler's state, live.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct CrawlerState {
    /// The crawler.
    pub name: String,
    /// `idle`, `running`, `uploading`.
    pub state: String,
    /// The queue entry it is on.
    pub entry: Option<String>,
    /// The plate it is on.
    pub plate_id: Option<String>,
    /// The leg being driven and the legs planned.
    pub leg: usize,
    /// See `leg`.
    pub legs: usize,
    /// Percent of the plan's expected time done.
    pub progress_percent: f64,
    /// Mission time so far, s.
    pub elapsed_s: f64,
    /// Gauges taken, line-scan samples, samples with an indication: the verdict so far.
    pub gauges: usize,
    /// See `gauges`.
    pub samples: usize,
    /// See `gauges`.
    pub indications: usize,
    /// Warnings and faults of the run so far (the last few).
    pub faults: Vec<String>,
    /// Finished runs waiting to reach the office.
    pub queued_uploads: usize,
}

/// A finished run (completed or stopped) for the office's database.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UploadHeader {
    /// Who.
    pub caller: Caller,
    /// The run's id, from its assignment.
    pub run_id: String,
    /// The queue entry.
    pub entry: String,
    /// Whether every leg was driven.
    pub completed: bool,
    /// How it ended (`completed`, `localization-lost`, …).
    pub stop_kind: String,
    /// `meets`, `does-not-meet`, `not-evaluated`.
    pub verdict: String,
    /// Plate area scanned, percent.
    pub coverage_percent: Option<f64>,
    /// When it started and finished, UTC.
    pub started_utc: String,
    /// See `started_utc`.
    pub finished_utc: String,
    /// summary.json.
    pub summary_json: String,
    /// The documents that follow the header, in order: name and length in bytes.
    pub documents: Vec<(String, u64)>,
}

/// An upload: header and documents.
#[derive(Debug, Clone, PartialEq)]
pub struct Upload {
    /// What it is.
    pub header: UploadHeader,
    /// The documents' contents, in the header's order.
    pub contents: Vec<Vec<u8>>,
}

/// An upload's first byte, which no JSON request starts with.
const UPLOAD_TAG: u8 = 0;

impl Upload {
    /// Tag, header length (u32 LE), header JSON, then each document's bytes.
    pub fn encode(&self) -> Vec<u8> {
        let header = serde_json::to_vec(&self.header).unwrap_or_default();
        let mut out = Vec::with_capacity(
            5 + header.len() + self.contents.iter().map(Vec::len).sum::<usize>(),
        );
        out.push(UPLOAD_TAG);
        out.extend_from_slice(&(header.len() as u32).to_le_bytes());
        out.extend_from_slice(&header);
        for c in &self.contents {
            out.extend_from_slice(c);
        }
        out
    }

    /// The inverse of `encode`; `None` for what is not an upload, an error for a torn one.
    pub fn decode(bytes: &[u8]) -> Option<Result<Upload, String>> {
        if bytes.first() != Some(&UPLOAD_TAG) {
            return None;
        }
        Some((|| {
            let n = bytes
                .get(1..5)
                .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
                .ok_or("upload: no header length")?;
            let header: UploadHeader =
                serde_json::from_slice(bytes.get(5..5 + n).ok_or("upload: header cut short")?)
                    .map_err(|e| format!("upload header: {e}"))?;
            let mut at = 5 + n;
            let mut contents = Vec::new();
            for (name, len) in &header.documents {
                let end = at + *len as usize;
                let c = bytes
                    .get(at..end)
                    .ok_or_else(|| format!("upload: {name} cut short"))?;
                contents.push(c.to_vec());
                at = end;
            }
            if at != bytes.len() {
                return Err(format!(
                    "upload: {} bytes after the documents",
                    bytes.len() - at
                ));
            }
            Ok(Upload { header, contents })
        })())
    }
}

/// The office's answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "reply", rename_all = "kebab-case")]
pub enum Reply {
    /// Joined.
    Welcome {
        /// Set-up time per move, s.
        setup_s: f64,
    },
    /// A plate to inspect.
    Assigned(Assignment),
    /// Nothing for this crawler now, and why.
    Wait {
        /// Why.
        reason: String,
    },
    /// Recorded (or already recorded: a duplicate is ignored).
    Uploaded {
        /// Whether it had been recorded before.
        duplicate: bool,
    },
    /// Plates queued, with their entries.
    Added {
        /// The entries.
        entries: Vec<String>,
    },
    /// The yard's state.
    Status(Box<crate::office::Status>),
    /// Inspections found.
    History {
        /// The runs, oldest first.
        runs: Vec<crate::db::RunRow>,
    },
    /// Not done, and why (an unknown crawler, a wrong key, a bad mission, a database error).
    Refused {
        /// Why.
        reason: String,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_upload_round_trips_and_a_torn_one_is_named() {
        let u = Upload {
            header: UploadHeader {
                caller: Caller {
                    protocol: PROTOCOL,
                    name: "a".into(),
                    key: None,
                    session: "s".into(),
                },
                run_id: "r".into(),
                entry: "e".into(),
                completed: true,
                stop_kind: "completed".into(),
                verdict: "meets".into(),
                coverage_percent: Some(12.5),
                started_utc: "t0".into(),
                finished_utc: "t1".into(),
                summary_json: "{}".into(),
                documents: vec![("a.bin".into(), 3), ("b.txt".into(), 2)],
            },
            contents: vec![vec![0, 1, 255], b"hi".to_vec()],
        };
        let bytes = u.encode();
        assert_eq!(Upload::decode(&bytes).unwrap().unwrap(), u);
        assert!(
            Upload::decode(&bytes[..bytes.len() - 1])
                .unwrap()
                .unwrap_err()
                .contains("b.txt cut short")
        );
        assert!(Upload::decode(b"{\"request\":\"status\"}").is_none());
        assert_eq!(crawler_of("yard/y/crawler/a/state"), Some("a"));
        assert_eq!(crawler_of("yard/y/office"), None);
    }
}
