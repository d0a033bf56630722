//! `planner resume RUN_DIR [--yes]`: goes on with a run that did not complete (killed, the
//! power cut, a stop), in the same run folder. It checks the mission and its plan are the ones
//! the journal names, shows what was done and what is left, asks once, re-localizes the crawler
//! where the journal left it before anything moves, drives the interrupted leg again from its
//! start and the rest after it, and writes the summary, evaluation and report of the whole
//! inspection. The earlier session's documents are kept under `sessions/N/`; its records are
//! appended to, never rewritten (a row torn by the interruption is cut off first).

use super::run::{end_on_stall, stop_on_signals, utc_now};
use anyhow::{Context, Result};
use planner_exec::RunOptions;
use planner_exec::clock::{Clock, Offset, SimClock, WallClock};
use planner_exec::records::Recorder;
use planner_exec::resume::{Resumption, from_journal};
use planner_records::journal::{self, Event, RowSpan};
use planner_records::rows::TrackRow;
use planner_records::{RunFile, RunFolder, read_rows};
use planner_report::rebuild;
use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// How far the first fix may be from where the journal left the crawler: distance to the
/// followed edge, mm, and skew, degrees (a crawler placed by hand within a few centimetres and
/// degrees of the mark).
const AGREE_MM: f64 = 30.0;
const AGREE_DEG: f64 = 3.0;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The run folder of the run to go on with.
    run: PathBuf,
    /// Resume without asking (after the preview).
    #[arg(long)]
    yes: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Go at the wall clock's pace (hardware always does).
    #[arg(long)]
    real_time: bool,
    /// Let the mission load plugin libraries from its own `plugin_path` (see `planner run`).
    #[arg(long)]
    allow_plugin_path: bool,
    /// Simulation only: where the simulated crawler is put down, instead of where the preview
    /// asks (to rehearse a crawler placed wrong: its re-localization then refuses).
    #[arg(long, value_name = "X_MM,Y_MM,HEADING_DEG")]
    sim_placed: Option<String>,
}

/// `X_MM,Y_MM,HEADING_DEG` as a pose, m and radians.
fn parse_pose(s: &str) -> Result<planner_sdk::Pose2> {
    let v: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| anyhow::anyhow!("--sim-placed {s}: give X_MM,Y_MM,HEADING_DEG"))?;
    let [x, y, h] = v[..] else {
        anyhow::bail!("--sim-placed {s}: give X_MM,Y_MM,HEADING_DEG");
    };
    Ok(planner_sdk::Pose2::new(x / 1e3, y / 1e3, h.to_radians()))
}

/// Rows of each record file the journal counts must be there: fewer is a journal that is not
/// these records' (another run's), and nothing is resumed.
fn records_hold(folder: &RunFolder, r: &Resumption) -> Result<()> {
    let k = r.kept_rows;
    for (file, counted) in [
        (RunFile::Track, k.track),
        (RunFile::Scans, k.scans),
        (RunFile::Gauges, k.gauges),
    ] {
        let path = folder.path(file);
        let rows = planner_records::whole_rows(&path)?;
        if rows < counted {
            anyhow::bail!(
                "{}: {rows} rows, where the journal counts {counted} (a journal from another run?): not resumed",
                path.display()
            );
        }
    }
    Ok(())
}

/// Moves the documents the last session wrote under `sessions/N/` (the first N not taken), so
/// that the whole inspection's can take their place; nothing is deleted. Returns where.
fn keep_documents(folder: &RunFolder, session: u32) -> Result<Option<PathBuf>> {
    let present: Vec<RunFile> = RunFile::DOCUMENTS
        .into_iter()
        .filter(|f| folder.path(*f).exists())
        .collect();
    if present.is_empty() {
        return Ok(None);
    }
    let to = (session - 1..)
        .map(|n| folder.dir().join("sessions").join(n.to_string()))
        .find(|p| !p.exists())
        .expect("a free name");
    std::fs::create_dir_all(&to).with_context(|| format!("cannot make {}", to.display()))?;
    for f in present {
        let dest = to.join(f.name());
        std::fs::rename(folder.path(f), &dest)
            .with_context(|| format!("cannot move {} to {}", f.name(), dest.display()))?;
    }
    Ok(Some(to))
}

/// The run's mission and plan, if they are the ones its journal names; else why not.
fn checked(
    folder: &RunFolder,
    read: &journal::Read,
) -> Result<(planner_mission::Mission, planner_plan::plan::Plan)> {
    let dir = folder.dir().display();
    let Some(Event::Session { mission_sha256, .. }) = read.entries.first().map(|e| &e.event) else {
        anyhow::bail!("{dir}: the journal does not begin with its session entry; not resumed");
    };
    let mission_path = folder.path(RunFile::Mission);
    let text =
        std::fs::read(&mission_path).with_context(|| format!("{dir} is not a run folder"))?;
    let now = journal::sha256_hex(&text);
    if now != *mission_sha256 {
        anyhow::bail!(
            "{}: the mission was changed after the run (SHA-256 {} now, {} in the journal); a \
             resumption goes on with the mission that was run, nothing else: not resumed",
            mission_path.display(),
            &now[..12],
            &mission_sha256[..12]
        );
    }
    let m = planner_mission::load(&mission_path)?;
    let plan = planner_plan::plan(&m);
    if let Some((plan_now, plan_sha256)) = rebuild::plan_differs(&plan, read) {
        let recorded = std::fs::read_to_string(folder.path(RunFile::Plan))
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok());
        let legs_then = recorded
            .as_ref()
            .and_then(|v| v["legs"].as_array().map(Vec::len));
        anyhow::bail!(
            "{dir}: this planner plans the mission differently from the run's plan ({} legs now{}; \
             plan SHA-256 {} now, {} in the journal; another version?): not resumed",
            plan.legs.len(),
            legs_then.map_or(String::new(), |n| format!(", {n} in plan.json")),
            &plan_now[..12],
            &plan_sha256[..12]
        );
    }
    Ok((m, plan))
}

/// What the resumption will do, as `planner plan` shows a plan.
fn preview(dir: &Path, plan: &planner_plan::plan::Plan, r: &Resumption, covered: f64) -> String {
    let f = &r.from;
    let mut s = format!(
        "{}: mission {}, session {} (the last ended: {})\n  done: {} of {} legs ({} scan lines, {} gauges), {:.1} % of the plate scanned\n",
        dir.display(),
        plan.mission.name,
        r.session,
        r.last_stop,
        f.next,
        f.queue.len(),
        f.lines.len(),
        f.gauges.len(),
        covered * 100.0
    );
    if let Some(leg) = f.queue.get(f.next) {
        s += &format!(
            "  {} leg {} ({}{}): driven again from its start{}\n",
            if r.interrupted.is_some() {
                "interrupted:"
            } else {
                "next:"
            },
            leg.number,
            planner_exec::leg_label(leg),
            leg.line
                .map_or(String::new(), |l| format!(", line {}", l + 1)),
            if r.interrupted.is_some() {
                "; what it recorded before is kept and marked superseded"
            } else {
                ""
            }
        );
        s += &format!(
            "  place the crawler at ({:.0}, {:.0}) mm, heading {:.1}°: it re-localizes there before moving (within {AGREE_MM:.0} mm and {AGREE_DEG:.0}°)\n",
            f.pose.x * 1e3,
            f.pose.y * 1e3,
            f.pose.heading.to_degrees()
        );
    }
    let rest = &f.queue[f.next.min(f.queue.len())..];
    s += &format!(
        "  to drive: {} legs, about {:.0} s\n",
        rest.len(),
        rest.iter().map(|l| l.duration).sum::<f64>()
    );
    for leg in rest {
        s += &format!(
            "    leg {:>3}  {:<16} {:<6} ({:.0}, {:.0}) → ({:.0}, {:.0}) mm\n",
            leg.number,
            planner_exec::leg_label(leg),
            leg.travel.to_string(),
            leg.from.x * 1e3,
            leg.from.y * 1e3,
            leg.to.x * 1e3,
            leg.to.y * 1e3
        );
    }
    s
}

fn confirmed() -> Result<bool> {
    eprint!("resume? [y/N] ");
    let mut line = String::new();
    std::io::stdin().lock().read_line(&mut line)?;
    Ok(matches!(line.trim(), "y" | "Y" | "yes"))
}

pub fn run(a: Args) -> Result<ExitCode> {
    let folder = RunFolder::at(&a.run);
    let dir = a.run.display().to_string();
    if let Some(pid) = planner_records::create::live_lock(&a.run) {
        anyhow::bail!("{dir}: a run is writing this folder (process {pid}); not resumed");
    }
    let read = journal::read(&folder.path(RunFile::Journal))
        .with_context(|| format!("{dir}: no journal to resume from"))?;
    let (mut m, plan) = checked(&folder, &read)?;
    let r = from_journal(&plan, &read, (AGREE_MM / 1e3, AGREE_DEG.to_radians())).map_err(|e| {
        anyhow::anyhow!(
            "{}: {e}: not resumed",
            folder.path(RunFile::Journal).display()
        )
    })?;
    records_hold(&folder, &r)?;
    let placed = a.sim_placed.as_deref().map(parse_pose).transpose()?;
    let (so_far, _) = planner_results::evaluate_folder(&plan, &m.acceptance, &folder)?;
    print!("{}", preview(&a.run, &plan, &r, so_far.coverage.plate));
    if !a.yes && !confirmed()? {
        eprintln!("not resumed; nothing changed");
        return Ok(ExitCode::from(super::EXIT_USAGE));
    }
    // Nothing before this point wrote anything.
    let lock = planner_records::RunFolder::reopen(&a.run)?;
    let (mut rec, cut) = Recorder::resume(lock, &read)
        .with_context(|| format!("cannot go on with the records in {dir}"))?;
    if let Some(to) = keep_documents(&folder, r.session)? {
        eprintln!(
            "the last session's summary and report are kept in {}",
            to.display()
        );
    }
    let recording_name = format!("run-{}.mcap", r.session);
    let mission_text = std::fs::read_to_string(folder.path(RunFile::Mission))?;
    let plugins = super::run::plugins_of(&m);
    let recording_path = folder.dir().join(&recording_name);
    // The records' times go on from the last one written.
    let last_track = read_rows::<TrackRow>(&folder.path(RunFile::Track))
        .ok()
        .and_then(|rows| rows.last().map(|(_, t)| t.time_s.get()))
        .unwrap_or(0.0);
    let dt = 1.0 / m.control.rate_hz;
    let t0 = r.last_time_s.max(last_track) + dt;
    let on_wall = a.real_time || planner_exec::backends::needs_real_time(&m);
    let wall = WallClock::default();
    // The session's recording counts from the run's time 0: on the wall, this session's start
    // less the mission time already gone; simulated, the mission's fixed start.
    let epoch_ns = if on_wall {
        (wall.unix_ns_at_start() - (t0 * 1e9) as i64).max(0) as u64
    } else {
        m.simulation.start_unix_ns
    };
    let recording = planner_telemetry::recording::Recording::create(
        &recording_path,
        &plan,
        &mission_text,
        &plugins,
        epoch_ns,
        planner_telemetry::recording::Pace::of(on_wall),
    )
    .with_context(|| format!("cannot create {}", recording_path.display()))?;
    rec.observe(Box::new(recording));
    let now_rows = rec.rows();
    rec.journal(Event::Resumed {
        time_s: (t0 * 1e3).round() / 1e3,
        session: r.session,
        leg: r.interrupted,
        superseded: RowSpan {
            from: r.kept_rows,
            to: now_rows,
        },
        cut_bytes: cut,
        recording: Some(recording_name.clone()),
    })
    .with_context(|| format!("cannot append to the journal in {dir}"))?;
    let _ = rec.log(
        t0,
        planner_exec::telemetry::Level::Info,
        &format!(
            "session {}: resumed{}; {} bytes torn by the interruption cut off; recording {recording_name}",
            r.session,
            r.interrupted
                .map_or(String::new(), |l| format!(" at the start of leg {l}")),
            cut
        ),
    );
    // The crawler stands where the journal left it (in simulation, it is put there).
    m.start.pose = placed.unwrap_or(r.from.pose);
    let trust = planner_plugin_host::Trust {
        mission_paths: a.allow_plugin_path,
    };
    let mut b = planner_exec::backends::build_trusting(&m, trust)?;
    let mut opts = RunOptions {
        resume: Some(r.from.clone()),
        ..RunOptions::default()
    };
    stop_on_signals(&opts)?;
    opts.on_stall = Some(end_on_stall(&a.run));
    let rest: f64 = r.from.queue[r.from.next.min(r.from.queue.len())..]
        .iter()
        .map(|l| l.duration)
        .sum();
    opts.bytes_per_s = super::run::disk_check(&m, rest, &folder);
    let (mut sim, mut wall) = (SimClock::default(), wall);
    let inner: &mut dyn Clock = if on_wall { &mut wall } else { &mut sim };
    let mut clock = Offset { inner, offset: t0 };
    let bar = if a.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(r.from.queue.len() as u64)
    };
    let mut progress = |p: &planner_exec::Progress| bar.set_position(p.leg as u64);
    let result = planner_exec::run(&plan, &mut b, &mut rec, &mut clock, &opts, &mut progress);
    bar.finish_and_clear();
    let mut unwritten: Vec<String> = Vec::new();
    if let Err((name, e)) = rec.close_observers(result.stop.time_s) {
        unwritten.push(format!("cannot finish {name}: {e}"));
    }
    drop(rec);
    // The whole inspection, every session's records, from the folder.
    let read = journal::read(&folder.path(RunFile::Journal))?;
    let rebuild::Rebuilt {
        evaluation: e,
        readings,
        summary,
        revision,
        html,
    } = rebuild::documents(&plan, &folder, &read, utc_now().1)?;
    if let Err(err) = planner_results::write_files(
        &plan,
        &m.acceptance,
        &e,
        &readings,
        &folder,
        &summary.started_utc,
        revision,
    ) {
        unwritten.push(format!("cannot write the evaluation in {dir}: {err}"));
    }
    unwritten.extend(super::write_documents(&folder, &summary, html)?);
    unwritten.extend(super::write_nde(&plan, &folder));
    let mut lines = super::verdict_lines(&m.name, &e);
    lines.push(format!(
        "  run: {} — {} of {} legs over {} sessions, {:.1} % of the plate scanned",
        summary.stop.message,
        summary.legs_done,
        summary.legs_total,
        r.session,
        e.coverage.plate * 100.0
    ));
    super::session_end(lines, &folder, &unwritten, &result.stop, &e, &dir)
}
