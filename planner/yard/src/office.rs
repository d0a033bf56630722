//! The office (`planner yard serve`): the queue in the database, the crawlers by their
//! liveliness, the plan re-made whenever a crawler joins, leaves or finishes or a plate is
//! added, and every request answered in turn by one task (so that no two requests race on the
//! queue). What it knows survives it: at start it reads the queue back and keeps the plates of
//! crawlers still alive running on them; those of crawlers gone for `grace_s` are re-queued.

use crate::db::{CrawlerRow, Db, EventRow, PlateRow};
use crate::kit::Kit;
use crate::proto::{self, Assignment, Caller, CrawlerState, NewPlate, Reply, Request, Upload};
use crate::schedule::{self, Crew, Job};
use crate::{YardError, plates};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;
use std::time::{Duration, Instant};
use tokio::sync::watch;

/// The office's configuration file (YAML).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OfficeConfig {
    /// The yard's name: every key is under `yard/<name>/`, so yards on one network stay apart.
    pub yard: String,
    /// A key every crawler and command must give (none: any caller that reaches the office).
    pub key: Option<String>,
    /// The crawlers it accepts, by name (empty: any name).
    pub crawlers: Vec<String>,
    /// Time a crew takes to carry its crawler onto the next plate and set it down, s.
    pub setup_s: f64,
    /// How long a crawler may be unseen before its plate goes back to the queue, s.
    pub grace_s: f64,
    /// Stopped runs of one plate after which it is held for the yard manager.
    pub max_stopped_runs: usize,
}

impl Default for OfficeConfig {
    fn default() -> OfficeConfig {
        OfficeConfig {
            yard: "yard".into(),
            key: None,
            crawlers: Vec::new(),
            setup_s: 300.0,
            grace_s: 10.0,
            max_stopped_runs: 3,
        }
    }
}

impl OfficeConfig {
    /// Reads a config file.
    pub fn load(path: &Path) -> Result<OfficeConfig, YardError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| YardError::Config(format!("{}: {e}", path.display())))?;
        serde_yaml::from_str(&text)
            .map_err(|e| YardError::Config(format!("{}: {e}", path.display())))
    }
}

/// A crawler as the status shows it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CrawlerView {
    /// Its name.
    pub name: String,
    /// Liveliness token present.
    pub online: bool,
    /// Its kit.
    pub kit: Option<Kit>,
    /// Its last published state.
    pub live: Option<CrawlerState>,
    /// Last heard of.
    pub last_seen_utc: String,
}

/// The yard's state: what `planner yard status` prints and the page shows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Status {
    /// The yard's name.
    pub yard: String,
    /// The database (without its password).
    pub database: String,
    /// The queue.
    pub plates: Vec<PlateRow>,
    /// The crawlers.
    pub crawlers: Vec<CrawlerView>,
    /// When the plan has the delivery done, s from now.
    pub makespan_s: f64,
    /// The last events.
    pub events: Vec<EventRow>,
}

/// The database URL without a password, for people.
pub fn redacted(url: &str) -> String {
    match (url.find("://"), url.rfind('@')) {
        (Some(s), Some(at)) if at > s => {
            let cred = &url[s + 3..at];
            match cred.split_once(':') {
                Some((user, _)) => format!("{}{user}:***{}", &url[..s + 3], &url[at..]),
                None => url.to_string(),
            }
        }
        _ => url.to_string(),
    }
}

struct Live {
    session: Option<String>,
    online: bool,
    seen: Instant,
    state: Option<CrawlerState>,
}

/// The office's state between requests.
pub struct Office {
    cfg: OfficeConfig,
    db: Db,
    live: BTreeMap<String, Live>,
    makespan_s: f64,
    /// Each crawler's planned queue, in order, from the last plan.
    queues: BTreeMap<String, Vec<String>>,
    /// The last status, for the page.
    status: watch::Sender<Option<Status>>,
    session: Option<zenoh::Session>,
}

fn utc() -> String {
    planner_records::utc::now().1
}

fn minutes(s: f64) -> String {
    if s >= 3600.0 {
        format!(
            "{}h{:02}",
            (s / 3600.0) as u64,
            ((s % 3600.0) / 60.0).round() as u64
        )
    } else {
        format!("{:.0} min", s / 60.0)
    }
}

impl Office {
    /// An office over its database.
    pub fn new(cfg: OfficeConfig, db: Db) -> (Office, watch::Receiver<Option<Status>>) {
        let (tx, rx) = watch::channel(None);
        (
            Office {
                cfg,
                db,
                live: BTreeMap::new(),
                makespan_s: 0.0,
                queues: BTreeMap::new(),
                status: tx,
                session: None,
            },
            rx,
        )
    }

    async fn note(&self, kind: &str, entry: Option<&str>, crawler: Option<&str>, text: &str) {
        // An event that cannot be written is said on stderr, not dropped silently.
        if let Err(e) = self.db.event(&utc(), kind, entry, crawler, text).await {
            eprintln!("office: {e} ({kind}: {text})");
        }
    }

    fn check(&self, c: &Caller, crawler: bool) -> Result<(), String> {
        if c.protocol != proto::PROTOCOL {
            return Err(format!(
                "protocol {} spoken, the office speaks {}: use the same planner version",
                c.protocol,
                proto::PROTOCOL
            ));
        }
        if self.cfg.key.is_some() && c.key != self.cfg.key {
            return Err(format!("{}: wrong or missing yard key", c.name));
        }
        if crawler && !self.cfg.crawlers.is_empty() && !self.cfg.crawlers.contains(&c.name) {
            return Err(format!(
                "{}: not a crawler of this yard (the office's config names {})",
                c.name,
                self.cfg.crawlers.join(", ")
            ));
        }
        Ok(())
    }

    /// Re-makes the plan: queued plates over the crawlers online, each plate's crawler and the
    /// reason recorded.
    pub async fn replan(&mut self) -> Result<(), YardError> {
        let plates = self.db.plates().await?;
        let crawlers = self.db.crawlers().await?;
        let online: Vec<(&CrawlerRow, Kit)> = crawlers
            .iter()
            .filter(|c| self.live.get(&c.name).is_some_and(|l| l.online))
            .filter_map(|c| serde_json::from_str(&c.kit_json).ok().map(|k| (c, k)))
            .collect();
        let crews: Vec<Crew> = online
            .iter()
            .map(|(c, _)| {
                let busy = plates
                    .iter()
                    .find(|p| p.state == "running" && p.crawler.as_deref() == Some(&c.name))
                    .map(|p| {
                        let live = self.live.get(&c.name).and_then(|l| l.state.as_ref());
                        let done = live.map_or(0.0, |s| s.elapsed_s);
                        (p.expected_s - done).max(0.0)
                    })
                    .unwrap_or(0.0);
                Crew {
                    name: c.name.clone(),
                    ready_in_s: busy,
                }
            })
            .collect();
        let queued: Vec<&PlateRow> = plates.iter().filter(|p| p.state == "queued").collect();
        // Per queued plate, per crawler online: why that kit cannot inspect it, if it cannot.
        let refusals: Vec<Vec<Option<String>>> = queued
            .iter()
            .map(|p| {
                let needs = plates::needs_of(p);
                online.iter().map(|(_, k)| k.refuses(&needs)).collect()
            })
            .collect();
        let jobs: Vec<Job> = queued
            .iter()
            .zip(&refusals)
            .map(|(p, r)| Job {
                id: p.entry.clone(),
                duration_s: p.expected_s,
                eligible: r.iter().map(Option::is_none).collect(),
            })
            .collect();
        let s = schedule::schedule(&jobs, &crews, self.cfg.setup_s);
        let lb = schedule::lower_bound(&jobs, &crews, self.cfg.setup_s);
        self.makespan_s = s.makespan();
        self.queues = s
            .queues
            .iter()
            .enumerate()
            .map(|(ci, q)| {
                (
                    crews[ci].name.clone(),
                    q.iter().map(|&j| queued[j].entry.clone()).collect(),
                )
            })
            .collect();
        for (ci, q) in s.queues.iter().enumerate() {
            let mut at = crews[ci].ready_in_s;
            for (k, &j) in q.iter().enumerate() {
                at += jobs[j].duration_s + self.cfg.setup_s;
                let p = queued[j];
                let others: Vec<String> = online
                    .iter()
                    .zip(&refusals[j])
                    .filter_map(|((c, _), why)| {
                        why.as_ref().map(|w| format!("not {}: {w}", c.name))
                    })
                    .collect();
                let mut text = format!(
                    "planned for {}: {} of its queue, done in about {} ({} to inspect + {} to set up); delivery done in about {} (at least {})",
                    crews[ci].name,
                    ordinal(k + 1),
                    minutes(at),
                    minutes(jobs[j].duration_s),
                    minutes(self.cfg.setup_s),
                    minutes(s.makespan()),
                    minutes(lb),
                );
                if crews[ci].ready_in_s > 0.0 {
                    text.push_str(&format!(
                        "; {} is busy for about {} more",
                        crews[ci].name,
                        minutes(crews[ci].ready_in_s)
                    ));
                }
                for o in others {
                    text.push_str("; ");
                    text.push_str(&o);
                }
                self.db
                    .plan_plate(&p.entry, Some(&crews[ci].name), &text)
                    .await?;
            }
        }
        for &j in &s.unassignable {
            let p = queued[j];
            let text = if online.is_empty() {
                "waiting: no crawler online".to_string()
            } else {
                let why: Vec<String> = online
                    .iter()
                    .zip(&refusals[j])
                    .filter_map(|((c, _), why)| why.as_ref().map(|w| format!("{}: {w}", c.name)))
                    .collect();
                format!(
                    "waiting: no crawler online can inspect it ({})",
                    why.join("; ")
                )
            };
            self.db.plan_plate(&p.entry, None, &text).await?;
        }
        Ok(())
    }

    /// The yard's state now.
    pub async fn status(&self) -> Result<Status, YardError> {
        let crawlers = self
            .db
            .crawlers()
            .await?
            .into_iter()
            .map(|c| {
                let l = self.live.get(&c.name);
                CrawlerView {
                    online: l.is_some_and(|l| l.online),
                    kit: serde_json::from_str(&c.kit_json).ok(),
                    live: l.and_then(|l| l.state.clone()),
                    last_seen_utc: c.last_seen_utc,
                    name: c.name,
                }
            })
            .collect();
        Ok(Status {
            yard: self.cfg.yard.clone(),
            database: redacted(self.db.url()),
            plates: self.db.plates().await?,
            crawlers,
            makespan_s: self.makespan_s,
            events: self.db.events(30).await?,
        })
    }

    async fn publish(&self) {
        match self.status().await {
            Ok(s) => {
                self.status.send_replace(Some(s));
            }
            Err(e) => eprintln!("office: {e}"),
        }
    }

    /// Answers one request.
    pub async fn handle(&mut self, req: Request) -> Reply {
        refused_on_error(self.answer(req).await)
    }

    async fn answer(&mut self, req: Request) -> Result<Reply, YardError> {
        match req {
            Request::Hello { caller, kit } => {
                if let Err(reason) = self.check(&caller, true) {
                    self.note("refused", None, Some(&caller.name), &reason)
                        .await;
                    return Ok(Reply::Refused { reason });
                }
                if let Some(l) = self.live.get(&caller.name)
                    && l.online
                    && l.session.as_deref().is_some_and(|s| s != caller.session)
                    && l.seen.elapsed() < Duration::from_secs_f64(self.cfg.grace_s)
                {
                    let reason = format!(
                        "a crawler named {} is connected already (another session); names are one per crawler",
                        caller.name
                    );
                    self.note("refused", None, Some(&caller.name), &reason)
                        .await;
                    return Ok(Reply::Refused { reason });
                }
                let kit_json = serde_json::to_string(&kit).unwrap_or_default();
                self.db.join(&caller.name, &kit_json, &utc()).await?;
                self.live.insert(
                    caller.name.clone(),
                    Live {
                        session: Some(caller.session.clone()),
                        online: true,
                        seen: Instant::now(),
                        state: None,
                    },
                );
                // A crawler that joins anew has nothing under way: what the office thought it
                // was inspecting goes back to the queue.
                self.requeue_of(&caller.name, "its crawler joined again without it")
                    .await?;
                self.note(
                    "joined",
                    None,
                    Some(&caller.name),
                    &format!("kit {kit_json}"),
                )
                .await;
                self.replan().await?;
                self.publish().await;
                Ok(Reply::Welcome {
                    setup_s: self.cfg.setup_s,
                })
            }
            Request::Next { caller } => {
                if let Err(reason) = self.check(&caller, true) {
                    return Ok(Reply::Refused { reason });
                }
                let known = self
                    .live
                    .get(&caller.name)
                    .is_some_and(|l| l.session.as_deref() == Some(caller.session.as_str()));
                if !known {
                    return Ok(Reply::Refused {
                        reason: format!("{}: not joined (say hello first)", caller.name),
                    });
                }
                if let Some(l) = self.live.get_mut(&caller.name) {
                    l.online = true;
                    l.seen = Instant::now();
                }
                let plates = self.db.plates().await?;
                if let Some(p) = plates
                    .iter()
                    .find(|p| p.state == "running" && p.crawler.as_deref() == Some(&caller.name))
                {
                    // Asked again (its reply was lost): the same plate under the same run id.
                    return Ok(Reply::Assigned(Assignment {
                        entry: p.entry.clone(),
                        run_id: p.attempt.clone().unwrap_or_default(),
                        plate_id: p.plate_id.clone(),
                        mission_yaml: self.db.mission_of(&p.entry).await?,
                        expected_s: p.expected_s,
                    }));
                }
                self.replan().await?;
                let plates = self.db.plates().await?;
                // The first of its queue, in the plan's order.
                let mine = self
                    .queues
                    .get(&caller.name)
                    .and_then(|q| q.first())
                    .and_then(|e| plates.iter().find(|p| &p.entry == e && p.state == "queued"));
                let Some(p) = mine else {
                    let queued = plates.iter().filter(|p| p.state == "queued").count();
                    let reason = if queued == 0 {
                        "nothing queued".to_string()
                    } else {
                        format!(
                            "{queued} plates queued, none planned for {} now",
                            caller.name
                        )
                    };
                    return Ok(Reply::Wait { reason });
                };
                let (stamp, _) = planner_records::utc::now();
                let run_id = format!("{}-{}-{stamp}", safe(&p.plate_id), safe(&caller.name));
                if !self
                    .db
                    .start(&p.entry, &caller.name, &run_id, &utc())
                    .await?
                {
                    return Ok(Reply::Wait {
                        reason: "the plan changed; ask again".into(),
                    });
                }
                self.note(
                    "assigned",
                    Some(&p.entry),
                    Some(&caller.name),
                    &format!(
                        "{} to {} as {run_id}: {}",
                        p.plate_id,
                        caller.name,
                        p.explanation.as_deref().unwrap_or("")
                    ),
                )
                .await;
                self.replan().await?;
                self.publish().await;
                Ok(Reply::Assigned(Assignment {
                    entry: p.entry.clone(),
                    run_id,
                    plate_id: p.plate_id.clone(),
                    mission_yaml: self.db.mission_of(&p.entry).await?,
                    expected_s: p.expected_s,
                }))
            }
            Request::Add { caller, plates } => {
                if let Err(reason) = self.check(&caller, false) {
                    return Ok(Reply::Refused { reason });
                }
                self.add(&plates).await
            }
            Request::Status { caller } => {
                if let Err(reason) = self.check(&caller, false) {
                    return Ok(Reply::Refused { reason });
                }
                Ok(Reply::Status(Box::new(self.status().await?)))
            }
            Request::History {
                caller,
                plate,
                heat,
            } => {
                if let Err(reason) = self.check(&caller, false) {
                    return Ok(Reply::Refused { reason });
                }
                Ok(Reply::History {
                    runs: self.db.history(plate.as_deref(), heat.as_deref()).await?,
                })
            }
        }
    }

    async fn add(&mut self, new: &[NewPlate]) -> Result<Reply, YardError> {
        // All or nothing: every plate checked before any is queued.
        let (stamp, now) = planner_records::utc::now();
        let mut rows = Vec::new();
        let mut problems = Vec::new();
        for (i, p) in new.iter().enumerate() {
            match plates::row_of(p, &format!("{stamp}-{:03}", i + 1), &now) {
                Ok(row) => rows.push((row, &p.mission_yaml)),
                Err(e) => problems.push(e),
            }
        }
        if !problems.is_empty() {
            return Ok(Reply::Refused {
                reason: problems.join("\n"),
            });
        }
        let mut entries = Vec::new();
        for (r, yaml) in &rows {
            let mut r = r.clone();
            r.entry = format!("{}@{}", r.plate_id, r.entry);
            if let Err(e) = self.db.add_plate(&r, yaml).await {
                if entries.is_empty() {
                    return Ok(Reply::Refused {
                        reason: e.to_string(),
                    });
                }
                return Ok(Reply::Refused {
                    reason: format!("{e} (queued before it: {})", entries.join(", ")),
                });
            }
            self.note(
                "added",
                Some(&r.entry),
                None,
                &format!(
                    "{} ({} × {} × {} mm, {} {}), about {} to inspect",
                    r.plate_id,
                    r.length_mm,
                    r.width_mm,
                    r.thickness_mm,
                    r.standard,
                    r.class.as_deref().unwrap_or(""),
                    minutes(r.expected_s)
                ),
            )
            .await;
            entries.push(r.entry.clone());
        }
        self.replan().await?;
        self.publish().await;
        Ok(Reply::Added { entries })
    }

    async fn requeue_of(&mut self, crawler: &str, why: &str) -> Result<(), YardError> {
        let plates = self.db.plates().await?;
        for p in plates
            .iter()
            .filter(|p| p.state == "running" && p.crawler.as_deref() == Some(crawler))
        {
            let stopped = self.db.stopped_runs(&p.entry).await?;
            let text = format!(
                "re-queued: {why} ({crawler}, run {})",
                p.attempt.as_deref().unwrap_or("?")
            );
            self.db
                .requeue(&p.entry, &text, stopped >= self.cfg.max_stopped_runs)
                .await?;
            self.note("re-queued", Some(&p.entry), Some(crawler), &text)
                .await;
        }
        Ok(())
    }

    /// Records an upload, once.
    pub async fn upload(&mut self, u: Upload) -> Reply {
        refused_on_error(self.record(u).await)
    }

    async fn record(&mut self, u: Upload) -> Result<Reply, YardError> {
        let h = &u.header;
        if let Err(reason) = self.check(&h.caller, true) {
            return Ok(Reply::Refused { reason });
        }
        let plates = self.db.plates().await?;
        let Some(p) = plates.iter().find(|p| p.entry == h.entry) else {
            return Ok(Reply::Refused {
                reason: format!("{}: no such plate in the queue", h.entry),
            });
        };
        let row = crate::db::RunRow {
            run_id: h.run_id.clone(),
            entry: h.entry.clone(),
            plate_id: p.plate_id.clone(),
            heat_number: p.heat_number.clone(),
            crawler: h.caller.name.clone(),
            mission_name: p.mission_name.clone(),
            completed: h.completed,
            stop_kind: h.stop_kind.clone(),
            verdict: h.verdict.clone(),
            coverage_percent: h.coverage_percent,
            started_utc: h.started_utc.clone(),
            finished_utc: h.finished_utc.clone(),
            received_utc: utc(),
            documents: Vec::new(),
        };
        let docs: Vec<(String, Vec<u8>)> = h
            .documents
            .iter()
            .map(|(n, _)| n.clone())
            .zip(u.contents.iter().cloned())
            .collect();
        let was_done = p.state == "done";
        let other = (p.state == "running" && p.attempt.as_deref() != Some(&h.run_id))
            .then(|| p.crawler.clone())
            .flatten();
        if !self.db.record_run(&row, &h.summary_json, &docs).await? {
            return Ok(Reply::Uploaded { duplicate: true });
        }
        let mut text = format!(
            "{} by {}: {} ({}), {} bytes of documents",
            p.plate_id,
            h.caller.name,
            h.verdict,
            h.stop_kind,
            u.contents.iter().map(Vec::len).sum::<usize>()
        );
        if h.completed && was_done {
            text.push_str(
                "; the plate had been completed already: kept as a record, the first stands",
            );
        }
        self.note("uploaded", Some(&h.entry), Some(&h.caller.name), &text)
            .await;
        if h.completed {
            if let Some(o) = other
                && let Some(s) = &self.session
            {
                // Completed by the crawler it was first given to: the one now on it stops.
                let _ = s
                    .put(proto::cancel_key(&self.cfg.yard, &o), h.entry.clone())
                    .await;
                self.note(
                    "cancelled",
                    Some(&h.entry),
                    Some(&o),
                    "completed by another crawler",
                )
                .await;
            }
        } else if p.attempt.as_deref() == Some(&h.run_id) {
            let stopped = self.db.stopped_runs(&p.entry).await?;
            let hold = stopped >= self.cfg.max_stopped_runs;
            let why = format!(
                "{} stopped ({}); {}",
                h.run_id,
                h.stop_kind,
                if hold {
                    format!("held after {stopped} stopped runs: see the reports")
                } else {
                    "re-queued".into()
                }
            );
            self.db.requeue(&p.entry, &why, hold).await?;
            self.note(
                if hold { "held" } else { "re-queued" },
                Some(&h.entry),
                Some(&h.caller.name),
                &why,
            )
            .await;
        }
        self.replan().await?;
        self.publish().await;
        Ok(Reply::Uploaded { duplicate: false })
    }

    /// A crawler's liveliness seen or lost.
    pub async fn liveliness(&mut self, name: &str, alive: bool) -> Result<(), YardError> {
        let known = self.db.crawlers().await?.iter().any(|c| c.name == name);
        if !known {
            return Ok(());
        }
        let l = self.live.entry(name.to_string()).or_insert(Live {
            session: None,
            online: alive,
            seen: Instant::now(),
            state: None,
        });
        l.online = alive;
        l.seen = Instant::now();
        self.db.set_online(name, alive, &utc()).await?;
        self.note(
            if alive { "online" } else { "lost" },
            None,
            Some(name),
            if alive {
                "liveliness token seen"
            } else {
                "liveliness token lost (its session ended or the network broke)"
            },
        )
        .await;
        if !alive {
            self.requeue_of(name, "its crawler was lost").await?;
        }
        self.replan().await?;
        self.publish().await;
        Ok(())
    }

    /// A crawler's state sample.
    pub fn state(&mut self, s: CrawlerState) {
        if let Some(l) = self.live.get_mut(&s.name) {
            l.seen = Instant::now();
            l.state = Some(s);
        }
    }

    /// Plates running on crawlers not seen within the grace time (after a restart of the
    /// office, whose liveliness history names the crawlers still there) go back to the queue.
    pub async fn sweep(&mut self, started: Instant) -> Result<(), YardError> {
        if started.elapsed() < Duration::from_secs_f64(self.cfg.grace_s) {
            return Ok(());
        }
        let plates = self.db.plates().await?;
        let mut changed = false;
        for p in plates.iter().filter(|p| p.state == "running") {
            let Some(c) = p.crawler.clone() else { continue };
            if !self.live.get(&c).is_some_and(|l| l.online) {
                self.requeue_of(&c, "its crawler is not online").await?;
                changed = true;
            }
        }
        if changed {
            self.replan().await?;
        }
        self.publish().await;
        Ok(())
    }
}

/// An error is the caller's to know (and the office's log's), never swallowed: a crawler keeps
/// its upload and tries again.
fn refused_on_error(r: Result<Reply, YardError>) -> Reply {
    r.unwrap_or_else(|e| {
        eprintln!("office: {e}");
        Reply::Refused {
            reason: e.to_string(),
        }
    })
}

fn safe(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn ordinal(n: usize) -> String {
    match n {
        1 => "first".into(),
        2 => "second".into(),
        3 => "third".into(),
        n => format!("{n}th"),
    }
}

/// Runs the office: the Zenoh session, the page, the loop. Ends on Ctrl-C or SIGTERM.
pub async fn serve(
    cfg: OfficeConfig,
    db: Db,
    zenoh_cfg: zenoh::Config,
    http: Option<std::net::SocketAddr>,
) -> Result<(), YardError> {
    let yard = cfg.yard.clone();
    let session = crate::net::open(zenoh_cfg).await?;
    let zerr = |e: zenoh::Error| YardError::Network(e.to_string());
    let queryable = session
        .declare_queryable(proto::office_key(&yard))
        .await
        .map_err(zerr)?;
    let alive = session
        .liveliness()
        .declare_subscriber(proto::alive_all(&yard))
        .history(true)
        .await
        .map_err(zerr)?;
    let states = session
        .declare_subscriber(proto::state_all(&yard))
        .await
        .map_err(zerr)?;
    let (mut office, status) = Office::new(cfg, db.clone());
    office.session = Some(session.clone());
    office.replan().await?;
    office.publish().await;
    if let Some(addr) = http {
        let bound = crate::page::serve(addr, db, status).await?;
        eprintln!("yard page: http://{bound}/");
    }
    eprintln!(
        "office of yard {yard} ready (database {})",
        redacted(office.db.url())
    );
    let started = Instant::now();
    let mut tick = tokio::time::interval(Duration::from_secs(1));
    let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
        .map_err(|e| YardError::Network(e.to_string()))?;
    loop {
        tokio::select! {
            q = queryable.recv_async() => {
                let Ok(q) = q else { break };
                let bytes = q.payload().map(|p| p.to_bytes().into_owned()).unwrap_or_default();
                let reply = match Upload::decode(&bytes) {
                    Some(Ok(u)) => office.upload(u).await,
                    Some(Err(e)) => Reply::Refused { reason: e },
                    None => match serde_json::from_slice::<Request>(&bytes) {
                        Ok(r) => office.handle(r).await,
                        Err(e) => Reply::Refused { reason: format!("not a yard request: {e}") },
                    },
                };
                let out = serde_json::to_vec(&reply).unwrap_or_default();
                if let Err(e) = q.reply(q.key_expr().clone(), out).await {
                    eprintln!("office: cannot reply: {e}");
                }
            }
            s = alive.recv_async() => {
                let Ok(s) = s else { break };
                let key = s.key_expr().as_str().to_string();
                if let Some(name) = proto::crawler_of(&key) {
                    let up = s.kind() == zenoh::sample::SampleKind::Put;
                    if let Err(e) = office.liveliness(name, up).await {
                        eprintln!("office: {e}");
                    }
                }
            }
            s = states.recv_async() => {
                let Ok(s) = s else { break };
                if let Ok(st) = serde_json::from_slice::<CrawlerState>(&s.payload().to_bytes()) {
                    office.state(st);
                }
            }
            _ = tick.tick() => {
                if let Err(e) = office.sweep(started).await {
                    eprintln!("office: {e}");
                }
            }
            _ = tokio::signal::ctrl_c() => break,
            _ = term.recv() => break,
        }
    }
    eprintln!("office stopped; the queue is in the database");
    let _ = session.close().await;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_password_never_reaches_the_page() {
        assert_eq!(
            redacted("postgres://yard:s3cret@db.local/yard"),
            "postgres://yard:***@db.local/yard"
        );
        assert_eq!(redacted("sqlite://yard.db"), "sqlite://yard.db");
    }
}
