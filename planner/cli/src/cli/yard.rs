//! `planner yard …`: the office (`serve`), a crawler (`join`) and the commands that talk to
//! the office (`add`, `status`, `history`). The yard's logic is in planner-yard; here are the
//! arguments, the tokio runtime and what people read.

use anyhow::{Context, Result, bail};
use clap::{Args as ClapArgs, Subcommand};
use planner_yard::office::{OfficeConfig, Status};
use planner_yard::proto::{Caller, NewPlate, Reply, Request};
use planner_yard::{client::Client, crawler, db::Db, delivery, kit::Kit, net};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

#[derive(Debug, ClapArgs)]
pub struct Args {
    #[command(subcommand)]
    command: YardCommand,
}

/// Where a yard command's session goes, and how.
#[derive(Debug, ClapArgs)]
struct Link {
    /// The office's Zenoh endpoint.
    #[arg(long, value_name = "ENDPOINT", default_value = net::DEFAULT_ENDPOINT)]
    connect: String,
    /// The yard's name (keys are under yard/NAME/).
    #[arg(long, default_value = "yard")]
    yard: String,
    /// The yard's shared key (also from PLANNER_YARD_KEY).
    #[arg(long)]
    key: Option<String>,
    /// A Zenoh configuration file (JSON5) instead of the defaults: TLS, user/password.
    #[arg(long, value_name = "FILE")]
    zenoh_config: Option<PathBuf>,
}

#[derive(Debug, Subcommand)]
enum YardCommand {
    /// The office: keeps the queue in the database, plans plates onto crawlers, serves the
    /// yard page.
    Serve {
        /// `sqlite://FILE` or `postgres://USER@HOST/DB`.
        #[arg(long, value_name = "URL")]
        db: String,
        /// Where to listen for crawlers and commands (Zenoh endpoint).
        #[arg(long, value_name = "ENDPOINT", default_value = net::DEFAULT_ENDPOINT)]
        listen: String,
        /// The office's config (YAML: yard, key, crawlers, setup_s, grace_s, max_stopped_runs).
        #[arg(long, value_name = "FILE")]
        config: Option<PathBuf>,
        /// The yard page's address; `off` for none.
        #[arg(long, value_name = "ADDR", default_value = "127.0.0.1:8080")]
        http: String,
        /// A Zenoh configuration file (JSON5) instead of the defaults.
        #[arg(long, value_name = "FILE")]
        zenoh_config: Option<PathBuf>,
    },
    /// A crawler: joins the yard, inspects the plates it is given, uploads each run.
    Join {
        /// This crawler's name (one per crawler).
        #[arg(long)]
        name: String,
        /// Run folders and the uploads not yet acknowledged (default `yard-cache/NAME`).
        #[arg(long, value_name = "DIR")]
        db_cache: Option<PathBuf>,
        /// What this crawler's kit can inspect (YAML: probes, standards, min/max_thickness_mm,
        /// max_length_mm, max_width_mm); default: the simulator's.
        #[arg(long, value_name = "FILE")]
        kit: Option<PathBuf>,
        /// Leave after this many plates (all uploaded).
        #[arg(long, value_name = "N")]
        plates: Option<usize>,
        #[command(flatten)]
        link: Link,
    },
    /// Queue plates: mission files, or a CSV delivery note with --template.
    Add {
        /// Mission files, or one delivery note (.csv).
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// The mission a delivery note's rows are made from.
        #[arg(long, value_name = "MISSION")]
        template: Option<PathBuf>,
        /// The delivery the plates came in (for mission files).
        #[arg(long)]
        delivery: Option<String>,
        #[command(flatten)]
        link: Link,
    },
    /// The delivery, the crawlers and why each plate is where it is.
    Status {
        /// As JSON.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        link: Link,
    },
    /// Every inspection of a plate or a heat, with verdicts and reports.
    History {
        /// The plate's id.
        #[arg(long, conflicts_with = "heat", required_unless_present = "heat")]
        plate: Option<String>,
        /// The heat (cast) number.
        #[arg(long)]
        heat: Option<String>,
        /// As JSON.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        link: Link,
    },
}

fn runtime() -> Result<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("cannot start the async runtime")
}

impl Link {
    /// The key given, else PLANNER_YARD_KEY's (kept out of the process list).
    fn key(&self) -> Option<String> {
        self.key
            .clone()
            .or_else(|| std::env::var("PLANNER_YARD_KEY").ok())
    }
}

fn zenoh_connect(l: &Link) -> Result<zenoh::Config> {
    Ok(net::config(
        l.zenoh_config.as_deref(),
        None,
        Some(&l.connect),
        Some(Duration::from_secs(15)),
    )?)
}

pub fn run(a: Args) -> Result<ExitCode> {
    let rt = runtime()?;
    rt.block_on(async move {
        match a.command {
            YardCommand::Serve {
                db,
                listen,
                config,
                http,
                zenoh_config,
            } => {
                let cfg = match &config {
                    Some(p) => OfficeConfig::load(p)?,
                    None => OfficeConfig::default(),
                };
                if cfg.crawlers.is_empty() {
                    eprintln!("warning: no crawlers named in a --config: the office accepts any crawler that reaches {listen}");
                }
                let http = if http == "off" {
                    None
                } else {
                    Some(http.parse().with_context(|| format!("--http {http}: give HOST:PORT"))?)
                };
                let zc = net::config(zenoh_config.as_deref(), Some(&listen), None, None)?;
                let db = Db::open(&db).await?;
                planner_yard::office::serve(cfg, db, zc, http).await?;
                Ok(ExitCode::SUCCESS)
            }
            YardCommand::Join {
                name,
                db_cache,
                kit,
                plates,
                link,
            } => {
                let kit = match &kit {
                    Some(p) => {
                        let text = std::fs::read_to_string(p)
                            .with_context(|| format!("cannot read {}", p.display()))?;
                        serde_yaml::from_str::<Kit>(&text)
                            .with_context(|| format!("{}: not a kit", p.display()))?
                    }
                    None => Kit::default(),
                };
                let cfg = crawler::CrawlerConfig {
                    cache: db_cache.unwrap_or_else(|| PathBuf::from("yard-cache").join(&name)),
                    name,
                    yard: link.yard.clone(),
                    key: link.key(),
                    kit,
                    run: crawler::RunCommand {
                        program: std::env::current_exe().context("cannot find this program")?,
                        args: vec!["run".into()],
                    },
                    max_plates: plates,
                };
                let zc = net::config(link.zenoh_config.as_deref(), None, Some(&link.connect), None)?;
                crawler::join(cfg, zc).await?;
                Ok(ExitCode::SUCCESS)
            }
            YardCommand::Add {
                files,
                template,
                delivery,
                link,
            } => {
                let plates = read_plates(&files, template.as_deref(), delivery)?;
                match ask_office(&link, |caller| Request::Add { caller, plates }).await? {
                    Reply::Added { entries } => {
                        for e in &entries {
                            println!("queued {e}");
                        }
                        Ok(ExitCode::SUCCESS)
                    }
                    other => bail!("unexpected reply: {other:?}"),
                }
            }
            YardCommand::Status { json, link } => {
                match ask_office(&link, |caller| Request::Status { caller }).await? {
                    Reply::Status(s) if json => {
                        println!("{}", serde_json::to_string_pretty(&s)?);
                        Ok(ExitCode::SUCCESS)
                    }
                    Reply::Status(s) => {
                        print!("{}", status_text(&s));
                        Ok(ExitCode::SUCCESS)
                    }
                    other => bail!("unexpected reply: {other:?}"),
                }
            }
            YardCommand::History {
                plate,
                heat,
                json,
                link,
            } => {
                let request = |caller| Request::History {
                    caller,
                    plate: plate.clone(),
                    heat: heat.clone(),
                };
                match ask_office(&link, request).await? {
                    Reply::History { runs } if json => {
                        println!("{}", serde_json::to_string_pretty(&runs)?);
                        Ok(ExitCode::SUCCESS)
                    }
                    Reply::History { runs } => {
                        let what = plate.map_or_else(|| format!("heat {}", heat.unwrap_or_default()), |p| format!("plate {p}"));
                        if runs.is_empty() {
                            println!("no inspection of {what} on record");
                        }
                        for r in &runs {
                            println!(
                                "{}  {}  {}  by {}: {} ({}{}), report /runs/{}/report.html",
                                r.finished_utc,
                                r.plate_id,
                                r.heat_number.as_deref().unwrap_or("-"),
                                r.crawler,
                                r.verdict,
                                r.stop_kind,
                                r.coverage_percent.map_or(String::new(), |c| format!(", {c:.1} % scanned")),
                                r.run_id
                            );
                        }
                        Ok(ExitCode::SUCCESS)
                    }
                    other => bail!("unexpected reply: {other:?}"),
                }
            }
        }
    })
}

/// One request to the office for a command; a refusal is an error that says why.
async fn ask_office(link: &Link, request: impl FnOnce(Caller) -> Request) -> Result<Reply> {
    let c = Client::connect(zenoh_connect(link)?, &link.yard, link.key()).await?;
    let r = c.ask(&request(c.caller()), Duration::from_secs(15)).await;
    c.close().await;
    match r? {
        Reply::Refused { reason } => bail!("the office refused: {reason}"),
        reply => Ok(reply),
    }
}

/// Mission files, or a delivery note and its template, as plates for the queue; each checked
/// here first, so that a mistake is named by its file and line before anything is sent.
fn read_plates(
    files: &[PathBuf],
    template: Option<&Path>,
    delivery: Option<String>,
) -> Result<Vec<NewPlate>> {
    let read = |p: &Path| {
        std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display()))
    };
    if let [note] = files
        && note.extension().is_some_and(|e| e == "csv")
    {
        let t = template.context("a delivery note needs --template MISSION")?;
        return delivery::missions(note, &read(note)?, t, &read(t)?).map_err(anyhow::Error::msg);
    }
    let mut out = Vec::new();
    for f in files {
        let text = read(f)?;
        planner_mission::load_str(&text, f)?;
        out.push(NewPlate {
            source: f.display().to_string(),
            mission_yaml: text,
            delivery: delivery.clone(),
        });
    }
    Ok(out)
}

fn status_text(s: &Status) -> String {
    use std::fmt::Write;
    let mut o = String::new();
    let _ = writeln!(o, "yard {} (database {})", s.yard, s.database);
    let n = |st: &str| s.plates.iter().filter(|p| p.state == st).count();
    let _ = writeln!(
        o,
        "{} plates: {} done, {} running, {} queued, {} held; the rest done in about {:.0} min",
        s.plates.len(),
        n("done"),
        n("running"),
        n("queued"),
        n("held"),
        s.makespan_s / 60.0
    );
    for p in &s.plates {
        let _ = writeln!(
            o,
            "  {:<14} {:<8} {:<10} {}{}",
            p.plate_id,
            p.state,
            p.crawler.as_deref().unwrap_or("-"),
            p.verdict.as_deref().unwrap_or(""),
            if p.state == "done" {
                format!(" (run {})", p.done_run.as_deref().unwrap_or(""))
            } else {
                format!(" — {}", p.explanation.as_deref().unwrap_or(""))
            }
        );
    }
    for c in &s.crawlers {
        let live = c.live.as_ref();
        let _ = writeln!(
            o,
            "  crawler {:<10} {} {}",
            c.name,
            if c.online { "online " } else { "offline" },
            live.map_or(String::new(), |l| match &l.plate_id {
                Some(p) => format!(
                    "on {p}, leg {} of {}, {:.0} %{}",
                    l.leg,
                    l.legs,
                    l.progress_percent,
                    if l.faults.is_empty() {
                        String::new()
                    } else {
                        format!(", faults: {}", l.faults.join("; "))
                    }
                ),
                None => l.state.clone(),
            })
        );
    }
    o
}
