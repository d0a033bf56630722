//! A crawler in the yard (`planner yard join`): announces itself with a liveliness token and
//! its kit, asks the office for a plate whenever it is free, runs that plate's mission with
//! `planner run` in a run folder of its cache (the same executor, simulator or hardware as the
//! mission says), publishes its state once a second, and uploads the finished run. An upload
//! waits in the cache's outbox until the office has acknowledged it, across restarts of either
//! side; the office records a run id once, so a repeated upload is harmless: exactly once.
//! A run is marked as started in the cache before it begins: one this crawler stopped during
//! (killed, a power cut) is uploaded as a stopped run with what its folder holds when the
//! crawler comes back, so the office sees every attempt.

use crate::YardError;
use crate::kit::Kit;
use crate::proto::{self, Assignment, Caller, CrawlerState, Reply, Request, Upload, UploadHeader};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::io::AsyncBufReadExt;

/// What the mission's run prints a line of, as JSON, while it goes (`planner run
/// --status-lines`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RunProgress {
    /// The leg being driven.
    pub leg: usize,
    /// Legs planned.
    pub legs: usize,
    /// Mission time so far, s.
    pub elapsed_s: f64,
    /// Gauges taken.
    pub gauges: usize,
    /// Line-scan samples.
    pub samples: usize,
    /// Samples with an indication.
    pub indications: usize,
    /// Warnings and errors so far (the last few).
    pub faults: Vec<String>,
}

/// How a crawler runs a mission: the program and the arguments before the mission's own
/// (`planner run`); `--out DIR -q --status-lines` follow.
#[derive(Debug, Clone)]
pub struct RunCommand {
    /// The program.
    pub program: PathBuf,
    /// Its first arguments.
    pub args: Vec<String>,
}

/// A crawler's settings.
#[derive(Debug, Clone)]
pub struct CrawlerConfig {
    /// Its name (one per crawler in a yard).
    pub name: String,
    /// The yard.
    pub yard: String,
    /// The yard's key, if it has one.
    pub key: Option<String>,
    /// Its kit.
    pub kit: Kit,
    /// Run folders and the outbox.
    pub cache: PathBuf,
    /// How missions are run.
    pub run: RunCommand,
    /// Stop after this many plates (for tests and a shift's end); none: until stopped.
    pub max_plates: Option<usize>,
}

struct Link {
    session: zenoh::Session,
    cfg: CrawlerConfig,
    caller: Caller,
}

impl Link {
    async fn ask(&self, payload: Vec<u8>) -> Result<Reply, YardError> {
        crate::net::ask(&self.session, &self.cfg.yard, payload).await
    }

    async fn request(&self, r: &Request) -> Result<Reply, YardError> {
        self.ask(serde_json::to_vec(r).unwrap_or_default()).await
    }
}

/// One crawler's loop: until `max_plates` are done or a signal.
pub async fn join(cfg: CrawlerConfig, zenoh_cfg: zenoh::Config) -> Result<(), YardError> {
    let session = crate::net::open(zenoh_cfg).await?;
    let zerr = |e: zenoh::Error| YardError::Network(e.to_string());
    let _token = session
        .liveliness()
        .declare_token(proto::alive_key(&cfg.yard, &cfg.name))
        .await
        .map_err(zerr)?;
    let publisher = session
        .declare_publisher(proto::state_key(&cfg.yard, &cfg.name))
        .await
        .map_err(zerr)?;
    let cancels = session
        .declare_subscriber(proto::cancel_key(&cfg.yard, &cfg.name))
        .await
        .map_err(zerr)?;
    let caller = Caller::new(&cfg.name, cfg.key.clone(), &session);
    for d in ["runs", "outbox", "sent"] {
        std::fs::create_dir_all(cfg.cache.join(d))
            .map_err(|e| YardError::Io(format!("{}: {e}", cfg.cache.join(d).display())))?;
    }
    let link = Link {
        session: session.clone(),
        cfg: cfg.clone(),
        caller,
    };
    let state = Arc::new(Mutex::new(CrawlerState {
        name: cfg.name.clone(),
        state: "idle".into(),
        ..Default::default()
    }));
    // The state, once a second, whatever the loop is doing.
    let st = state.clone();
    let heartbeat = tokio::spawn(async move {
        let mut t = tokio::time::interval(Duration::from_secs(1));
        loop {
            t.tick().await;
            let text = serde_json::to_vec(&*st.lock().unwrap_or_else(|p| p.into_inner()))
                .unwrap_or_default();
            let _ = publisher.put(text).await;
        }
    });
    let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
        .map_err(|e| YardError::Io(e.to_string()))?;
    let result = tokio::select! {
        r = work(&link, &state, &cancels) => r,
        _ = tokio::signal::ctrl_c() => Ok(()),
        _ = term.recv() => Ok(()),
    };
    heartbeat.abort();
    let _ = session.close().await;
    result
}

fn set(state: &Mutex<CrawlerState>, f: impl FnOnce(&mut CrawlerState)) {
    f(&mut state.lock().unwrap_or_else(|p| p.into_inner()));
}

async fn hello(link: &Link) -> Result<(), YardError> {
    loop {
        match link
            .request(&Request::Hello {
                caller: link.caller.clone(),
                kit: link.cfg.kit.clone(),
            })
            .await
        {
            Ok(Reply::Welcome { .. }) => return Ok(()),
            Ok(Reply::Refused { reason }) => return Err(YardError::Refused(reason)),
            Ok(other) => return Err(YardError::Network(format!("unexpected reply {other:?}"))),
            Err(YardError::Unreachable) | Err(YardError::Network(_)) => {
                tokio::time::sleep(Duration::from_secs(1)).await
            }
            Err(e) => return Err(e),
        }
    }
}

/// A run this crawler began, as marked in `runs/` before it starts: what its upload needs when
/// the crawler stops before it can stage one.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Started {
    run_id: String,
    entry: String,
    plate_id: String,
    started_utc: String,
}

/// The mark of a started run.
fn started_mark(cache: &Path, run_id: &str) -> PathBuf {
    cache.join("runs").join(format!("{run_id}.started.json"))
}

/// Whether the run has its upload staged or sent.
fn staged(cache: &Path, run_id: &str) -> bool {
    let name = format!("{run_id}.json");
    cache.join("outbox").join(&name).exists() || cache.join("sent").join(&name).exists()
}

/// How long a run cut off by this crawler's stop is given to end its own safe stop, s.
const CUT_OFF_GRACE_S: u64 = 30;

/// Stages, as stopped runs, the runs this crawler began and stopped during: each one marked
/// started with no upload staged. A run whose `planner run` still holds its folder (finishing
/// its safe stop) is waited for, a while.
async fn recover(link: &Link) -> Result<(), YardError> {
    let cache = &link.cfg.cache;
    let marks: Vec<PathBuf> = std::fs::read_dir(cache.join("runs"))
        .map(|d| {
            d.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.to_string_lossy().ends_with(".started.json"))
                .collect()
        })
        .unwrap_or_default();
    for mark in marks {
        let Some(s) = std::fs::read(&mark)
            .ok()
            .and_then(|b| serde_json::from_slice::<Started>(&b).ok())
        else {
            eprintln!(
                "{}: {} is not a run's mark; left as it is",
                link.cfg.name,
                mark.display()
            );
            continue;
        };
        if !staged(cache, &s.run_id) {
            let dir = cache.join("runs").join(&s.run_id);
            let t0 = std::time::Instant::now();
            while planner_records::create::live_lock(&dir).is_some()
                && t0.elapsed() < Duration::from_secs(CUT_OFF_GRACE_S)
            {
                tokio::time::sleep(Duration::from_millis(200)).await;
            }
            stage(link, &s, &dir)?;
            eprintln!(
                "{}: {} was cut off when this crawler stopped; uploading it as a stopped run",
                link.cfg.name, s.run_id
            );
        }
        let _ = std::fs::remove_file(&mark);
    }
    Ok(())
}

async fn work(
    link: &Link,
    state: &Mutex<CrawlerState>,
    cancels: &zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
) -> Result<(), YardError> {
    hello(link).await?;
    eprintln!("{}: joined yard {}", link.cfg.name, link.cfg.yard);
    recover(link).await?;
    let mut done = 0usize;
    loop {
        deliver(link, state).await;
        if link.cfg.max_plates.is_some_and(|n| done >= n) && pending(&link.cfg.cache).is_empty() {
            return Ok(());
        }
        if link.cfg.max_plates.is_some_and(|n| done >= n) {
            tokio::time::sleep(Duration::from_secs(1)).await;
            continue;
        }
        let reply = link
            .request(&Request::Next {
                caller: link.caller.clone(),
            })
            .await;
        match reply {
            Ok(Reply::Assigned(a)) if link.cfg.cache.join("runs").join(&a.run_id).exists() => {
                // Given again a run this crawler has driven already: the office has not yet
                // recorded its upload (refused or not yet through). A run folder is never reused;
                // the upload is tried again until the office has it.
                eprintln!(
                    "{}: {} was driven here already; waiting for its upload to be recorded",
                    link.cfg.name, a.run_id
                );
                tokio::time::sleep(Duration::from_secs(5)).await;
            }
            Ok(Reply::Assigned(a)) => {
                eprintln!(
                    "{}: inspecting {} ({})",
                    link.cfg.name, a.plate_id, a.run_id
                );
                run_one(link, state, cancels, &a).await?;
                done += 1;
            }
            Ok(Reply::Wait { .. }) => tokio::time::sleep(Duration::from_secs(1)).await,
            Ok(Reply::Refused { reason }) if reason.contains("say hello") => hello(link).await?,
            Ok(Reply::Refused { reason }) => return Err(YardError::Refused(reason)),
            Ok(other) => return Err(YardError::Network(format!("unexpected reply {other:?}"))),
            Err(_) => tokio::time::sleep(Duration::from_secs(1)).await,
        }
    }
}

async fn run_one(
    link: &Link,
    state: &Mutex<CrawlerState>,
    cancels: &zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
    a: &Assignment,
) -> Result<(), YardError> {
    let cache = &link.cfg.cache;
    let dir = cache.join("runs").join(&a.run_id);
    let mission = cache.join("runs").join(format!("{}.yaml", a.run_id));
    std::fs::write(&mission, &a.mission_yaml)
        .map_err(|e| YardError::Io(format!("{}: {e}", mission.display())))?;
    let started = Started {
        run_id: a.run_id.clone(),
        entry: a.entry.clone(),
        plate_id: a.plate_id.clone(),
        started_utc: planner_records::utc::now().1,
    };
    let mark = started_mark(cache, &a.run_id);
    write_atomic(
        &mark,
        &serde_json::to_vec_pretty(&started).unwrap_or_default(),
    )?;
    set(state, |s| {
        s.state = "running".into();
        s.entry = Some(a.entry.clone());
        s.plate_id = Some(a.plate_id.clone());
        s.leg = 0;
        s.legs = 0;
        s.progress_percent = 0.0;
        s.faults.clear();
    });
    let mut cmd = tokio::process::Command::new(&link.cfg.run.program);
    // SAFETY: between fork and exec only prctl is called, which is async-signal-safe.
    unsafe {
        // The mission stops (SIGTERM: its safe stop, its records kept) if this process dies,
        // even by SIGKILL: never a crawler driving unwatched.
        cmd.pre_exec(|| {
            rustix::process::set_parent_process_death_signal(Some(rustix::process::Signal::TERM))
                .map_err(std::io::Error::from)
        });
    }
    let mut child = cmd
        .args(&link.cfg.run.args)
        .arg(&mission)
        .arg("--out")
        .arg(&dir)
        .arg("-q")
        .arg("--status-lines")
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .stdin(Stdio::null())
        .spawn()
        .map_err(|e| {
            YardError::Io(format!(
                "cannot start {}: {e}",
                link.cfg.run.program.display()
            ))
        })?;
    let stdout = child.stdout.take();
    let mut lines = stdout.map(|o| tokio::io::BufReader::new(o).lines());
    let pid = child.id();
    // Should this crawler stop waiting for the run (its own stop), the run stops safely.
    let mut guard = TermOnDrop(pid);
    loop {
        tokio::select! {
            line = async {
                match lines.as_mut() {
                    Some(l) => l.next_line().await,
                    None => std::future::pending().await,
                }
            } => {
                match line {
                    Ok(Some(text)) => {
                        if let Ok(p) = serde_json::from_str::<RunProgress>(&text) {
                            set(state, |s| {
                                s.leg = p.leg;
                                s.legs = p.legs;
                                s.elapsed_s = p.elapsed_s;
                                // Legs, not time: follow-up scans add legs and time the plan did not expect.
                                s.progress_percent = if p.legs > 0 { 100.0 * p.leg.saturating_sub(1) as f64 / p.legs as f64 } else { 0.0 };
                                s.gauges = p.gauges;
                                s.samples = p.samples;
                                s.indications = p.indications;
                                s.faults = p.faults;
                            });
                        }
                    }
                    _ => lines = None,
                }
            }
            c = cancels.recv_async() => {
                if let Ok(c) = c && c.payload().try_to_string().is_ok_and(|e| e == a.entry) {
                    eprintln!("{}: {} completed by another crawler; stopping", link.cfg.name, a.plate_id);
                    // SIGTERM: the run's own safe stop, its records kept.
                    if let Some(pid) = pid.and_then(|p| rustix::process::Pid::from_raw(p as i32)) {
                        let _ = rustix::process::kill_process(pid, rustix::process::Signal::TERM);
                    }
                }
            }
            status = child.wait() => {
                guard.0 = None;
                let _ = status.map_err(|e| YardError::Io(e.to_string()))?;
                break;
            }
        }
    }
    set(state, |s| s.state = "uploading".into());
    stage(link, &started, &dir)?;
    let _ = std::fs::remove_file(&mark);
    deliver(link, state).await;
    set(state, |s| {
        s.state = "idle".into();
        s.entry = None;
        s.plate_id = None;
    });
    Ok(())
}

/// A running `planner run`, sent SIGTERM (its own safe stop, its records and summary written)
/// when dropped before it ended: a SIGKILL would leave its run without a summary.
struct TermOnDrop(Option<u32>);

impl Drop for TermOnDrop {
    fn drop(&mut self) {
        if let Some(pid) = self
            .0
            .and_then(|p| rustix::process::Pid::from_raw(p as i32))
        {
            let _ = rustix::process::kill_process(pid, rustix::process::Signal::TERM);
        }
    }
}

/// The outbox entry of a finished run: its header, written before any upload is tried.
fn stage(link: &Link, started: &Started, dir: &Path) -> Result<(), YardError> {
    let summary = std::fs::read_to_string(dir.join("summary.json")).unwrap_or_else(|_| "{}".into());
    let s: serde_json::Value = serde_json::from_str(&summary).unwrap_or_default();
    let completed = s["completed"].as_bool().unwrap_or(false);
    let header = UploadHeader {
        caller: link.caller.clone(),
        run_id: started.run_id.clone(),
        entry: started.entry.clone(),
        completed,
        stop_kind: s["stop"]["kind"]
            .as_str()
            .unwrap_or("no-summary")
            .to_string(),
        verdict: s["verdict"]["status"]
            .as_str()
            .unwrap_or("not-evaluated")
            .to_string(),
        coverage_percent: s["coverage"]["achieved_percent"].as_f64(),
        started_utc: started.started_utc.clone(),
        finished_utc: planner_records::utc::now().1,
        summary_json: summary,
        documents: Vec::new(),
    };
    let path = link
        .cfg
        .cache
        .join("outbox")
        .join(format!("{}.json", started.run_id));
    write_atomic(
        &path,
        &serde_json::to_vec_pretty(&header).unwrap_or_default(),
    )
}

fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), YardError> {
    let tmp = path.with_extension("tmp");
    let io = |e: std::io::Error| YardError::Io(format!("{}: {e}", path.display()));
    {
        use std::io::Write;
        let mut f = std::fs::File::create(&tmp).map_err(io)?;
        f.write_all(bytes).map_err(io)?;
        f.sync_all().map_err(io)?;
    }
    std::fs::rename(&tmp, path).map_err(io)
}

/// Outbox entries waiting, oldest first.
pub fn pending(cache: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(cache.join("outbox"))
        .map(|d| {
            d.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|e| e == "json"))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// The documents uploaded with a run: every file of its folder but the recording (kept on the
/// crawler: it is large, and the run's records are in the others).
fn documents(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(|e| e.ok())
                .filter(|e| e.file_type().is_ok_and(|t| t.is_file()))
                .filter_map(|e| {
                    let name = e.file_name().to_string_lossy().to_string();
                    let keep = !name.ends_with(".mcap")
                        && !name.starts_with('.')
                        && !name.ends_with(".lock");
                    keep.then(|| std::fs::read(e.path()).ok().map(|b| (name, b)))
                        .flatten()
                })
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// Tries every outbox entry once; an acknowledged one moves to `sent`.
async fn deliver(link: &Link, state: &Mutex<CrawlerState>) {
    let waiting = pending(&link.cfg.cache);
    set(state, |s| s.queued_uploads = waiting.len());
    for path in waiting {
        let Ok(text) = std::fs::read(&path) else {
            continue;
        };
        let Ok(mut header) = serde_json::from_slice::<UploadHeader>(&text) else {
            eprintln!(
                "{}: {} is not an upload; left as it is",
                link.cfg.name,
                path.display()
            );
            continue;
        };
        // The caller as it is now: after a restart the session is another.
        header.caller = link.caller.clone();
        let dir = link.cfg.cache.join("runs").join(&header.run_id);
        let docs = documents(&dir);
        header.documents = docs
            .iter()
            .map(|(n, b)| (n.clone(), b.len() as u64))
            .collect();
        let upload = Upload {
            header,
            contents: docs.into_iter().map(|(_, b)| b).collect(),
        };
        match link.ask(upload.encode()).await {
            Ok(Reply::Uploaded { duplicate }) => {
                let sent = link
                    .cfg
                    .cache
                    .join("sent")
                    .join(path.file_name().unwrap_or_default());
                if let Err(e) = std::fs::rename(&path, &sent) {
                    eprintln!("{}: {}: {e}", link.cfg.name, path.display());
                }
                eprintln!(
                    "{}: {} uploaded{}",
                    link.cfg.name,
                    upload.header.run_id,
                    if duplicate {
                        " (the office had it already)"
                    } else {
                        ""
                    }
                );
            }
            Ok(Reply::Refused { reason }) => {
                eprintln!(
                    "{}: upload of {} refused: {reason}; kept in the outbox",
                    link.cfg.name, upload.header.run_id
                );
            }
            Ok(_) | Err(_) => {
                // The office unreachable: kept, tried again at the next free moment.
            }
        }
    }
    set(state, |s| s.queued_uploads = pending(&link.cfg.cache).len());
}
