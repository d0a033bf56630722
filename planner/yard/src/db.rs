//! The yard's database: SQLite embedded (`sqlite://FILE`) or PostgreSQL (`postgres://…`),
//! through sqlx's driver-neutral pool and one schema, migrated at open. Every write that must
//! go together (a run, its documents and its plate done) is one transaction.

use crate::YardError;
use serde::{Deserialize, Serialize};
use sqlx::AnyPool;
use sqlx::any::{AnyPoolOptions, AnyRow};
use sqlx::migrate::{Migration, MigrationType, Migrator};
use sqlx::{Row, Transaction};
use std::borrow::Cow;

/// The schema's migrations, in order (embedded: the binary carries its schema).
const MIGRATIONS: [(i64, &str, &str); 1] =
    [(1, "yard", include_str!("../migrations/0001_yard.sql"))];

/// A plate of the queue.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlateRow {
    /// The queue entry.
    pub entry: String,
    /// The plate's id.
    pub plate_id: String,
    /// Heat (cast) number.
    pub heat_number: Option<String>,
    /// Grade.
    pub grade: Option<String>,
    /// The delivery.
    pub delivery: Option<String>,
    /// Size, mm.
    pub length_mm: f64,
    /// See `length_mm`.
    pub width_mm: f64,
    /// See `length_mm`.
    pub thickness_mm: f64,
    /// Acceptance standard.
    pub standard: String,
    /// Its class or level.
    pub class: Option<String>,
    /// The probe back end the mission names.
    pub probe: String,
    /// The mission.
    pub mission_name: String,
    /// Expected inspection time, s.
    pub expected_s: f64,
    /// When queued.
    pub added_utc: String,
    /// `queued`, `running`, `done`, `held`.
    pub state: String,
    /// Planned for or inspecting it.
    pub crawler: Option<String>,
    /// Why that crawler (or why none).
    pub explanation: Option<String>,
    /// The run under way.
    pub attempt: Option<String>,
    /// When that run started.
    pub started_utc: Option<String>,
    /// The run that completed it.
    pub done_run: Option<String>,
    /// Its verdict.
    pub verdict: Option<String>,
}

/// A run recorded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRow {
    /// Its id.
    pub run_id: String,
    /// The queue entry.
    pub entry: String,
    /// The plate.
    pub plate_id: String,
    /// The heat.
    pub heat_number: Option<String>,
    /// Who inspected.
    pub crawler: String,
    /// The mission.
    pub mission_name: String,
    /// Every leg driven.
    pub completed: bool,
    /// How it ended.
    pub stop_kind: String,
    /// The verdict.
    pub verdict: String,
    /// Area scanned, percent.
    pub coverage_percent: Option<f64>,
    /// When.
    pub started_utc: String,
    /// When.
    pub finished_utc: String,
    /// When the office had it.
    pub received_utc: String,
    /// Its documents' names (served at `/runs/<run_id>/<name>`).
    pub documents: Vec<String>,
}

/// A crawler known to the office.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CrawlerRow {
    /// Its name.
    pub name: String,
    /// Its kit, JSON.
    pub kit_json: String,
    /// Whether its liveliness token is there.
    pub online: bool,
    /// First joined.
    pub joined_utc: String,
    /// Last heard of.
    pub last_seen_utc: String,
}

/// An office event.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EventRow {
    /// Order.
    pub seq: i64,
    /// When.
    pub utc: String,
    /// `added`, `assigned`, `lost`, `re-queued`, `uploaded`, `refused`, …
    pub kind: String,
    /// The plate's entry.
    pub entry: Option<String>,
    /// The crawler.
    pub crawler: Option<String>,
    /// What happened.
    pub text: String,
}

/// The database.
#[derive(Debug, Clone)]
pub struct Db {
    pool: AnyPool,
    url: String,
}

fn db_err(what: &str) -> impl FnOnce(sqlx::Error) -> YardError + '_ {
    move |e| YardError::Database(format!("{what}: {e}"))
}

const PLATE_COLUMNS: &str = "entry, plate_id, heat_number, grade, delivery, length_mm, width_mm, thickness_mm, standard, class, probe, mission_name, expected_s, added_utc, state, crawler, explanation, attempt, started_utc, done_run, verdict";

fn plate_of(r: &AnyRow) -> Result<PlateRow, sqlx::Error> {
    Ok(PlateRow {
        entry: r.try_get("entry")?,
        plate_id: r.try_get("plate_id")?,
        heat_number: r.try_get("heat_number")?,
        grade: r.try_get("grade")?,
        delivery: r.try_get("delivery")?,
        length_mm: r.try_get("length_mm")?,
        width_mm: r.try_get("width_mm")?,
        thickness_mm: r.try_get("thickness_mm")?,
        standard: r.try_get("standard")?,
        class: r.try_get("class")?,
        probe: r.try_get("probe")?,
        mission_name: r.try_get("mission_name")?,
        expected_s: r.try_get("expected_s")?,
        added_utc: r.try_get("added_utc")?,
        state: r.try_get("state")?,
        crawler: r.try_get("crawler")?,
        explanation: r.try_get("explanation")?,
        attempt: r.try_get("attempt")?,
        started_utc: r.try_get("started_utc")?,
        done_run: r.try_get("done_run")?,
        verdict: r.try_get("verdict")?,
    })
}

impl Db {
    /// Opens (creating an SQLite file if missing) and migrates.
    pub async fn open(url: &str) -> Result<Db, YardError> {
        sqlx::any::install_default_drivers();
        let sqlite = url.starts_with("sqlite:");
        if !sqlite && !url.starts_with("postgres://") && !url.starts_with("postgresql://") {
            return Err(YardError::Config(format!(
                "--db {url}: give sqlite://FILE or postgres://USER@HOST/DB"
            )));
        }
        let full = if sqlite && !url.contains('?') {
            format!("{url}?mode=rwc")
        } else {
            url.to_string()
        };
        // One writer for SQLite (its lock is the file's); a few for a server.
        let pool = AnyPoolOptions::new()
            .max_connections(if sqlite { 1 } else { 4 })
            .acquire_timeout(std::time::Duration::from_secs(10))
            .connect(&full)
            .await
            .map_err(|e| YardError::Database(format!("cannot open {url}: {e}")))?;
        let migrator = Migrator {
            migrations: Cow::Owned(
                MIGRATIONS
                    .iter()
                    .map(|(v, d, sql)| {
                        Migration::new(
                            *v,
                            Cow::Borrowed(*d),
                            MigrationType::Simple,
                            Cow::Borrowed(*sql),
                            false,
                        )
                    })
                    .collect(),
            ),
            ..Migrator::DEFAULT
        };
        migrator
            .run(&pool)
            .await
            .map_err(|e| YardError::Database(format!("cannot migrate {url}: {e}")))?;
        Ok(Db {
            pool,
            url: url.to_string(),
        })
    }

    /// The URL it was opened with.
    pub fn url(&self) -> &str {
        &self.url
    }

    /// Queues a plate; refused when the same plate is already queued or under way.
    pub async fn add_plate(&self, p: &PlateRow, mission_yaml: &str) -> Result<(), YardError> {
        let open = sqlx::query("SELECT entry FROM plates WHERE plate_id = $1 AND state <> 'done'")
            .bind(&p.plate_id)
            .fetch_optional(&self.pool)
            .await
            .map_err(db_err("cannot read the queue"))?;
        if let Some(r) = open {
            let entry: String = r.try_get("entry").unwrap_or_default();
            return Err(YardError::Refused(format!(
                "plate {} is already in the queue ({entry}) and not done",
                p.plate_id
            )));
        }
        sqlx::query(&format!(
            "INSERT INTO plates ({PLATE_COLUMNS}, mission_yaml) VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14, $15, $16, $17, $18, $19, $20, $21, $22)"
        ))
        .bind(&p.entry)
        .bind(&p.plate_id)
        .bind(&p.heat_number)
        .bind(&p.grade)
        .bind(&p.delivery)
        .bind(p.length_mm)
        .bind(p.width_mm)
        .bind(p.thickness_mm)
        .bind(&p.standard)
        .bind(&p.class)
        .bind(&p.probe)
        .bind(&p.mission_name)
        .bind(p.expected_s)
        .bind(&p.added_utc)
        .bind(&p.state)
        .bind(&p.crawler)
        .bind(&p.explanation)
        .bind(&p.attempt)
        .bind(&p.started_utc)
        .bind(&p.done_run)
        .bind(&p.verdict)
        .bind(mission_yaml)
        .execute(&self.pool)
        .await
        .map_err(db_err("cannot queue the plate"))?;
        Ok(())
    }

    /// The mission of a queue entry.
    pub async fn mission_of(&self, entry: &str) -> Result<String, YardError> {
        let r = sqlx::query("SELECT mission_yaml FROM plates WHERE entry = $1")
            .bind(entry)
            .fetch_one(&self.pool)
            .await
            .map_err(db_err("cannot read the plate's mission"))?;
        r.try_get("mission_yaml")
            .map_err(db_err("cannot read the plate's mission"))
    }

    /// Every plate, in the order queued.
    pub async fn plates(&self) -> Result<Vec<PlateRow>, YardError> {
        let rows = sqlx::query(&format!(
            "SELECT {PLATE_COLUMNS} FROM plates ORDER BY added_utc, entry"
        ))
        .fetch_all(&self.pool)
        .await
        .map_err(db_err("cannot read the queue"))?;
        rows.iter()
            .map(plate_of)
            .collect::<Result<_, _>>()
            .map_err(db_err("cannot read the queue"))
    }

    /// The plan's word on a queued plate: for whom, and why.
    pub async fn plan_plate(
        &self,
        entry: &str,
        crawler: Option<&str>,
        explanation: &str,
    ) -> Result<(), YardError> {
        sqlx::query(
            "UPDATE plates SET crawler = $1, explanation = $2 WHERE entry = $3 AND state = 'queued'",
        )
        .bind(crawler)
        .bind(explanation)
        .bind(entry)
        .execute(&self.pool)
        .await
        .map_err(db_err("cannot record the plan"))?;
        Ok(())
    }

    /// A queued plate given to a crawler, under a run id; false when it was no longer queued.
    pub async fn start(
        &self,
        entry: &str,
        crawler: &str,
        run_id: &str,
        utc: &str,
    ) -> Result<bool, YardError> {
        let r = sqlx::query("UPDATE plates SET state = 'running', crawler = $1, attempt = $2, started_utc = $3, explanation = $5 WHERE entry = $4 AND state = 'queued'")
            .bind(crawler)
            .bind(run_id)
            .bind(utc)
            .bind(entry)
            .bind(format!("inspecting as run {run_id} since {utc}"))
            .execute(&self.pool)
            .await
            .map_err(db_err("cannot record the assignment"))?;
        Ok(r.rows_affected() == 1)
    }

    /// A running plate back in the queue (its crawler lost, or its run stopped), or held for
    /// the yard manager after too many stopped runs.
    pub async fn requeue(&self, entry: &str, why: &str, hold: bool) -> Result<(), YardError> {
        sqlx::query("UPDATE plates SET state = $1, attempt = NULL, started_utc = NULL, explanation = $2 WHERE entry = $3 AND state = 'running'")
            .bind(if hold { "held" } else { "queued" })
            .bind(why)
            .bind(entry)
            .execute(&self.pool)
            .await
            .map_err(db_err("cannot re-queue the plate"))?;
        Ok(())
    }

    /// Records a run with its documents, once: false when that run id was recorded before.
    /// A completed run completes its plate, whatever crawler the plate is with now.
    pub async fn record_run(
        &self,
        row: &RunRow,
        summary_json: &str,
        documents: &[(String, Vec<u8>)],
    ) -> Result<bool, YardError> {
        let mut tx: Transaction<'_, sqlx::Any> = self
            .pool
            .begin()
            .await
            .map_err(db_err("cannot record the run"))?;
        let inserted = sqlx::query("INSERT INTO runs (run_id, entry, plate_id, heat_number, crawler, mission_name, completed, stop_kind, verdict, coverage_percent, started_utc, finished_utc, received_utc, summary_json) VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14) ON CONFLICT (run_id) DO NOTHING")
            .bind(&row.run_id)
            .bind(&row.entry)
            .bind(&row.plate_id)
            .bind(&row.heat_number)
            .bind(&row.crawler)
            .bind(&row.mission_name)
            .bind(row.completed as i64)
            .bind(&row.stop_kind)
            .bind(&row.verdict)
            .bind(row.coverage_percent)
            .bind(&row.started_utc)
            .bind(&row.finished_utc)
            .bind(&row.received_utc)
            .bind(summary_json)
            .execute(&mut *tx)
            .await
            .map_err(db_err("cannot record the run"))?
            .rows_affected()
            == 1;
        if !inserted {
            tx.rollback()
                .await
                .map_err(db_err("cannot record the run"))?;
            return Ok(false);
        }
        for (name, content) in documents {
            sqlx::query("INSERT INTO documents (run_id, name, content) VALUES ($1, $2, $3)")
                .bind(&row.run_id)
                .bind(name)
                .bind(content.as_slice())
                .execute(&mut *tx)
                .await
                .map_err(db_err("cannot record the run's documents"))?;
        }
        if row.completed {
            sqlx::query("UPDATE plates SET state = 'done', done_run = $1, verdict = $2, attempt = NULL, crawler = $3 WHERE entry = $4 AND state <> 'done'")
                .bind(&row.run_id)
                .bind(&row.verdict)
                .bind(&row.crawler)
                .bind(&row.entry)
                .execute(&mut *tx)
                .await
                .map_err(db_err("cannot complete the plate"))?;
        }
        tx.commit().await.map_err(db_err("cannot record the run"))?;
        Ok(true)
    }

    /// Runs of a queue entry that stopped before every leg was driven.
    pub async fn stopped_runs(&self, entry: &str) -> Result<usize, YardError> {
        let n: i64 =
            sqlx::query("SELECT COUNT(*) AS n FROM runs WHERE entry = $1 AND completed = 0")
                .bind(entry)
                .fetch_one(&self.pool)
                .await
                .and_then(|r| r.try_get("n"))
                .map_err(db_err("cannot count the stopped runs"))?;
        Ok(n as usize)
    }

    /// Runs of a plate or a heat, oldest first.
    pub async fn history(
        &self,
        plate: Option<&str>,
        heat: Option<&str>,
    ) -> Result<Vec<RunRow>, YardError> {
        let (column, value) = match (plate, heat) {
            (Some(p), _) => ("plate_id", p),
            (None, Some(h)) => ("heat_number", h),
            (None, None) => ("'all'", "all"),
        };
        let rows = sqlx::query(&format!(
            "SELECT run_id, entry, plate_id, heat_number, crawler, mission_name, completed, stop_kind, verdict, coverage_percent, started_utc, finished_utc, received_utc FROM runs WHERE {column} = $1 ORDER BY finished_utc, run_id"
        ))
        .bind(value)
        .fetch_all(&self.pool)
        .await
        .map_err(db_err("cannot read the runs"))?;
        let mut out = Vec::new();
        for r in rows {
            let run_id: String = r
                .try_get("run_id")
                .map_err(db_err("cannot read the runs"))?;
            let docs = sqlx::query("SELECT name FROM documents WHERE run_id = $1 ORDER BY name")
                .bind(&run_id)
                .fetch_all(&self.pool)
                .await
                .map_err(db_err("cannot read the runs"))?;
            let get = |r: &AnyRow| -> Result<RunRow, sqlx::Error> {
                Ok(RunRow {
                    run_id: run_id.clone(),
                    entry: r.try_get("entry")?,
                    plate_id: r.try_get("plate_id")?,
                    heat_number: r.try_get("heat_number")?,
                    crawler: r.try_get("crawler")?,
                    mission_name: r.try_get("mission_name")?,
                    completed: r.try_get::<i64, _>("completed")? != 0,
                    stop_kind: r.try_get("stop_kind")?,
                    verdict: r.try_get("verdict")?,
                    coverage_percent: r.try_get("coverage_percent")?,
                    started_utc: r.try_get("started_utc")?,
                    finished_utc: r.try_get("finished_utc")?,
                    received_utc: r.try_get("received_utc")?,
                    documents: docs
                        .iter()
                        .map(|d| d.try_get("name"))
                        .collect::<Result<_, _>>()?,
                })
            };
            out.push(get(&r).map_err(db_err("cannot read the runs"))?);
        }
        Ok(out)
    }

    /// A run's document.
    pub async fn document(&self, run_id: &str, name: &str) -> Result<Option<Vec<u8>>, YardError> {
        let r = sqlx::query("SELECT content FROM documents WHERE run_id = $1 AND name = $2")
            .bind(run_id)
            .bind(name)
            .fetch_optional(&self.pool)
            .await
            .map_err(db_err("cannot read the document"))?;
        r.map(|r| r.try_get::<Vec<u8>, _>("content"))
            .transpose()
            .map_err(db_err("cannot read the document"))
    }

    /// A crawler joined (or announced a new kit).
    pub async fn join(&self, name: &str, kit_json: &str, utc: &str) -> Result<(), YardError> {
        sqlx::query("INSERT INTO crawlers (name, kit_json, online, joined_utc, last_seen_utc) VALUES ($1, $2, 1, $3, $3) ON CONFLICT (name) DO UPDATE SET kit_json = $2, online = 1, last_seen_utc = $3")
            .bind(name)
            .bind(kit_json)
            .bind(utc)
            .execute(&self.pool)
            .await
            .map_err(db_err("cannot record the crawler"))?;
        Ok(())
    }

    /// A crawler's liveliness seen or lost.
    pub async fn set_online(&self, name: &str, online: bool, utc: &str) -> Result<(), YardError> {
        sqlx::query("UPDATE crawlers SET online = $1, last_seen_utc = $2 WHERE name = $3")
            .bind(online as i64)
            .bind(utc)
            .bind(name)
            .execute(&self.pool)
            .await
            .map_err(db_err("cannot record the crawler"))?;
        Ok(())
    }

    /// The crawlers that have joined.
    pub async fn crawlers(&self) -> Result<Vec<CrawlerRow>, YardError> {
        let rows = sqlx::query(
            "SELECT name, kit_json, online, joined_utc, last_seen_utc FROM crawlers ORDER BY name",
        )
        .fetch_all(&self.pool)
        .await
        .map_err(db_err("cannot read the crawlers"))?;
        rows.iter()
            .map(|r| {
                Ok(CrawlerRow {
                    name: r.try_get("name")?,
                    kit_json: r.try_get("kit_json")?,
                    online: r.try_get::<i64, _>("online")? != 0,
                    joined_utc: r.try_get("joined_utc")?,
                    last_seen_utc: r.try_get("last_seen_utc")?,
                })
            })
            .collect::<Result<_, sqlx::Error>>()
            .map_err(db_err("cannot read the crawlers"))
    }

    /// Records an event; returns it.
    pub async fn event(
        &self,
        utc: &str,
        kind: &str,
        entry: Option<&str>,
        crawler: Option<&str>,
        text: &str,
    ) -> Result<EventRow, YardError> {
        // The next number in the one office that writes events (a single writer).
        let seq: i64 = sqlx::query("SELECT COALESCE(MAX(seq), 0) + 1 AS n FROM events")
            .fetch_one(&self.pool)
            .await
            .and_then(|r| r.try_get("n"))
            .map_err(db_err("cannot record the event"))?;
        sqlx::query("INSERT INTO events (seq, utc, kind, entry, crawler, text) VALUES ($1, $2, $3, $4, $5, $6)")
            .bind(seq)
            .bind(utc)
            .bind(kind)
            .bind(entry)
            .bind(crawler)
            .bind(text)
            .execute(&self.pool)
            .await
            .map_err(db_err("cannot record the event"))?;
        Ok(EventRow {
            seq,
            utc: utc.into(),
            kind: kind.into(),
            entry: entry.map(Into::into),
            crawler: crawler.map(Into::into),
            text: text.into(),
        })
    }

    /// The last `n` events, oldest first.
    pub async fn events(&self, n: i64) -> Result<Vec<EventRow>, YardError> {
        let rows = sqlx::query(
            "SELECT seq, utc, kind, entry, crawler, text FROM events ORDER BY seq DESC LIMIT $1",
        )
        .bind(n)
        .fetch_all(&self.pool)
        .await
        .map_err(db_err("cannot read the events"))?;
        let mut out = rows
            .iter()
            .map(|r| {
                Ok(EventRow {
                    seq: r.try_get("seq")?,
                    utc: r.try_get("utc")?,
                    kind: r.try_get("kind")?,
                    entry: r.try_get("entry")?,
                    crawler: r.try_get("crawler")?,
                    text: r.try_get("text")?,
                })
            })
            .collect::<Result<Vec<_>, sqlx::Error>>()
            .map_err(db_err("cannot read the events"))?;
        out.reverse();
        Ok(out)
    }
}
