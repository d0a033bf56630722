//! `planner run MISSION.yaml`: plan the mission and drive it in closed loop (in simulation by
//! default), writing the run folder as it goes: `track.csv`, `gauges.csv`, `scans.csv`,
//! `log.txt`, then `summary.json` and `report.html`, with the plan beside them.

use super::EXIT_INFEASIBLE;
use anyhow::{Context, Result};
use planner_exec::{RunOptions, backends, clock::SimClock, records::Recorder};
use planner_plan::json;
use planner_records::{Existing, FolderError, RunFile, RunFolder, journal};
use planner_report::{report, svg};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Exit code of a run that stopped before completing the mission.
pub const EXIT_STOPPED: u8 = 4;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The mission file.
    mission: PathBuf,
    /// Run folder (default `runs/<mission>-<UTC time>/`). A run folder is written once: an
    /// existing one is refused (exit 2) unless --force.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// With --out onto an existing run folder: move it aside (to DIR.replaced-N) and run.
    #[arg(long, requires = "out")]
    force: bool,
    /// Run a plan with infeasible legs anyway (they are driven as planned, at your risk).
    #[arg(long)]
    allow_infeasible: bool,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
    /// Serve the run live on the Foxglove WebSocket protocol (open Foxglove, connect to
    /// ws://ADDR); a simulated run then goes at real time, so that it can be watched.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "127.0.0.1:8765")]
    live: Option<String>,
    /// Record what the RealSense camera sees to this `.bag` file as well (live camera only), so
    /// that `planner localize --bag` can re-run the localizer on exactly those frames.
    #[arg(long, value_name = "FILE.bag")]
    record: Option<PathBuf>,
    /// Publish the run on ROS 2 (DDS domain from ROS_DOMAIN_ID, or --ros2-domain): /tf, the
    /// depth image, /odom, /diagnostics, /planner/mission_state; commands on /planner/command.
    /// A simulated run then goes at real time. Needs a build with `--features ros2`.
    #[arg(long)]
    ros2: bool,
    /// The DDS domain for --ros2 (default: ROS_DOMAIN_ID, else 0).
    #[arg(long, value_name = "ID", requires = "ros2")]
    ros2_domain: Option<u32>,
    /// Plan, then wait with the drive disabled for `start` on /planner/command (with --ros2).
    #[arg(long, requires = "ros2")]
    wait_start: bool,
    /// Keep the wall clock's pace (10 Hz ticks in real time) even when every back end looks
    /// simulated: for plugin libraries that drive hardware. Built-in hardware (a CAN drive, a
    /// live camera) always does.
    #[arg(long)]
    real_time: bool,
    /// Print the run's progress as one JSON line a second on stdout (for a supervising
    /// program: `planner yard join` reads them).
    #[arg(long)]
    status_lines: bool,
    /// Load plugin libraries the mission names by path, or from a `plugins` folder beside it,
    /// as well as from PLANNER_PLUGIN_PATH. A library is code that runs with your rights: only
    /// for missions you trust.
    #[arg(long)]
    allow_plugin_path: bool,
}

/// UTC date and time from the system clock, as `YYYYMMDD-HHMMSS` and ISO 8601.
pub fn utc_now() -> (String, String) {
    planner_records::utc::now()
}

/// What the mission records a second (its recording at the mission's image rate and its
/// record files), after a warning when the disk of `folder` holds less than `seconds` of it.
/// Short of space the run still goes: what fits is kept, and the run stops safely when the
/// disk is full.
pub(crate) fn disk_check(
    m: &planner_mission::model::Mission,
    seconds: f64,
    folder: &RunFolder,
) -> f64 {
    use planner_telemetry::recording::{RECORD_BYTES_PER_TICK, estimated_bytes};
    let hz = m.control.rate_hz;
    let per_s =
        estimated_bytes(1.0, hz, m.recording.depth_image_every) + RECORD_BYTES_PER_TICK * hz;
    let need = per_s * seconds;
    if let Some(free) = folder.free_bytes()
        && (free as f64) < need
    {
        eprintln!(
            "warning: {:.0} MB free on the disk of {}, less than the about {:.0} MB this mission records; the run stops safely, its records kept, when the disk is full",
            free as f64 / 1e6,
            folder.dir().display(),
            need / 1e6
        );
    }
    per_s
}

pub fn run(a: Args) -> Result<ExitCode> {
    let mut m = planner_mission::load(&a.mission)?;
    if let Some(r) = &a.record {
        match &mut m.localization.source {
            planner_mission::model::SourceSpec::Realsense(c) if c.file.is_none() => {
                // Relative to where the command runs, like --out; never over an earlier one.
                if r.exists() {
                    anyhow::bail!(
                        "--record {}: exists already; a recording is never overwritten",
                        r.display()
                    );
                }
                c.record = Some(std::path::absolute(r).unwrap_or_else(|_| r.clone()));
            }
            planner_mission::model::SourceSpec::Realsense(_) => anyhow::bail!(
                "--record: {} plays a recording back; record a live camera",
                a.mission.display()
            ),
            other => anyhow::bail!(
                "--record: {}'s frames come from {}, not a RealSense camera",
                a.mission.display(),
                other.name()
            ),
        }
    }
    let plan = planner_plan::plan(&m);
    if !plan.feasible() && !a.allow_infeasible {
        eprintln!(
            "{}: the plan is not feasible ({}); nothing was driven. See `planner plan`.",
            a.mission.display(),
            plan.problem_summary()
        );
        return Ok(ExitCode::from(EXIT_INFEASIBLE));
    }
    let mut opts = RunOptions::default();
    if a.wait_start {
        opts.start = Some(Default::default());
    }
    stop_on_signals(&opts)?;
    // The run's time 0 on the wall: the bridge stamps from it, the loop keeps its pace.
    let mut wall_clock = planner_exec::clock::WallClock::default();
    // Joined before the run folder exists, so that a bridge that cannot start leaves nothing.
    let bridge = if a.ros2 {
        Some(ros2_bridge(
            &a,
            &plan,
            &opts,
            wall_clock.unix_ns_at_start(),
        )?)
    } else {
        None
    };
    // Built before the run folder exists, so that a back end that cannot start (a library not
    // found, a bus down, settings refused) leaves no folder behind.
    let trust = planner_plugin_host::Trust {
        mission_paths: a.allow_plugin_path,
    };
    let mut b = backends::build_trusting(&m, trust)?;
    let (stamp, iso) = utc_now();
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(format!("{}-{stamp}", m.name)));
    let existing = if a.force {
        Existing::MoveAside
    } else {
        Existing::Refuse
    };
    let created = match RunFolder::create(&dir, existing) {
        Ok(c) => c,
        Err(e @ (FolderError::Exists(_) | FolderError::Locked { .. })) => {
            eprintln!("error: {e}");
            return Ok(ExitCode::from(super::EXIT_USAGE));
        }
        Err(e) => return Err(e).context("cannot create the run folder"),
    };
    if let Some(aside) = &created.moved_aside {
        eprintln!(
            "--force: the earlier run folder {} was moved to {}",
            dir.display(),
            aside.display()
        );
    }
    let mut rec = Recorder::new(created.lock)
        .with_context(|| format!("cannot create the run folder {}", dir.display()))?;
    let folder = rec.folder().clone();
    let mission_text = std::fs::read_to_string(&a.mission).unwrap_or_default();
    super::write_file(&folder.path(RunFile::Mission), &mission_text)?;
    let plugins = plugins_of(&m);
    // Hardware keeps the wall clock's pace; watched live, a simulated run goes at that pace too.
    let on_wall = a.live.is_some() || a.ros2 || a.real_time || b.real_time;
    // The recording's clock: the wall's at run time 0, or the simulated run's fixed start.
    let epoch_ns = if on_wall {
        wall_clock.unix_ns_at_start().max(0) as u64
    } else {
        m.simulation.start_unix_ns
    };
    let mut recording = planner_telemetry::recording::Recording::create(
        &folder.path(RunFile::Recording),
        &plan,
        &mission_text,
        &plugins,
        epoch_ns,
        planner_telemetry::recording::Pace::of(on_wall),
    )
    .with_context(|| {
        format!(
            "cannot create {}",
            folder.path(RunFile::Recording).display()
        )
    })?;
    if let Some(addr) = &a.live {
        let (host, port) = addr
            .rsplit_once(':')
            .and_then(|(h, p)| p.parse::<u16>().ok().map(|p| (h.to_string(), p)))
            .with_context(|| format!("--live {addr}: give HOST:PORT, e.g. 127.0.0.1:8765"))?;
        let bound = recording.serve(&host, port)?;
        eprintln!("live view: open Foxglove and connect to ws://{host}:{bound}");
        if !is_loopback(&host) {
            eprintln!(
                "warning: --live {addr} listens beyond this machine: anyone who can reach it sees the run (camera, plan, positions); it takes no commands"
            );
        }
    }
    rec.observe(Box::new(recording));
    if a.status_lines {
        rec.observe(Box::new(super::status_lines::StatusLines::new()));
    }
    if let Some(bridge) = bridge {
        rec.observe(bridge);
    }
    let plan_text = json::to_text(&plan);
    super::write_file(&folder.path(RunFile::Plan), &plan_text)?;
    // The journal's first entry names what the run was made from, so that a resumption can
    // tell the mission or its plan changed.
    rec.journal(journal::Event::Session {
        format: journal::JOURNAL_FORMAT.into(),
        session: 1,
        mission_sha256: journal::sha256_hex(mission_text.as_bytes()),
        plan_sha256: journal::sha256_hex(plan_text.as_bytes()),
        started_utc: iso.clone(),
        recording: Some(RunFile::Recording.name().into()),
    })
    .with_context(|| format!("cannot start the journal in {}", dir.display()))?;
    super::write_file(&folder.path(RunFile::PlanMap), &svg::render(&plan))?;
    let bar = if a.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        let pb = indicatif::ProgressBar::new(plan.legs.len() as u64);
        pb.set_style(
            indicatif::ProgressStyle::with_template("{bar:30} leg {pos}/{len} {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        pb
    };
    let mut last_leg = 0;
    let wall = std::time::Instant::now();
    let mut progress = |p: &planner_exec::Progress| {
        if p.leg != last_leg {
            last_leg = p.leg;
            bar.set_position(p.leg as u64);
            bar.set_message(format!(
                "{:.1} m driven, about {:.0} s left",
                p.driven,
                wall_time_left(p.time_left, p.elapsed, wall.elapsed().as_secs_f64())
            ));
        }
    };
    let mut sim_clock = SimClock::default();
    let clock: &mut dyn planner_exec::clock::Clock = if on_wall {
        &mut wall_clock
    } else {
        &mut sim_clock
    };
    opts.on_stall = Some(end_on_stall(&dir));
    opts.bytes_per_s = disk_check(&m, plan.totals.duration, &folder);
    let result = planner_exec::run(&plan, &mut b, &mut rec, clock, &opts, &mut progress);
    bar.finish_and_clear();
    // What cannot be written now (a full disk, the folder gone) is named, and the rest still
    // tried: every file written so far stays as it is.
    let mut unwritten: Vec<String> = Vec::new();
    if let Err((name, e)) = rec.close_observers(result.stop.time_s) {
        unwritten.push(format!(
            "cannot finish {}: {e}",
            folder.dir().join(name).display()
        ));
    }
    let (mut evaluation, readings) =
        planner_results::evaluate_rows(&plan, &m.acceptance, &folder, rec.scans(), rec.gauges())?;
    if result.stop.kind != planner_exec::StopKind::Completed {
        evaluation.incomplete(&format!("{}: {}", result.stop.kind, result.stop.message));
    }
    let revision = planner_records::evaluation::RevisionDoc {
        number: 1,
        evaluated_utc: utc_now().1,
    };
    if let Err(e) = planner_results::write_files(
        &plan,
        &m.acceptance,
        &evaluation,
        &readings,
        &folder,
        &iso,
        revision.clone(),
    ) {
        unwritten.push(format!(
            "cannot write the evaluation in {}: {e}",
            dir.display()
        ));
    }
    let summary = report::summary(&plan, &result, &evaluation, &iso);
    let view = planner_report::view::RunView::of_run(&plan, &result);
    let html =
        planner_report::record::document(&plan, &view, &summary, &evaluation, &revision, &iso);
    unwritten.extend(super::write_documents(&folder, &summary, html)?);
    unwritten.extend(super::write_nde(&plan, &folder));
    let mut lines = super::verdict_lines(&m.name, &evaluation);
    lines.push(format!(
        "  run: {} — {} of {} legs, {:.1} % of the plate scanned, {} of {} gauges",
        result.stop.message,
        result.legs_done,
        result.legs_total,
        evaluation.coverage.plate * 100.0,
        result.gauges.len(),
        plan.layout.gauges.len(),
    ));
    lines.push(format!(
        "  frames: {} localized + {} refused = {}; {:.0} s of mission in {:.1} s ({}× real time){}",
        result.frames - result.refused_frames,
        result.refused_frames,
        result.frames,
        result.run_time_s,
        result.wall_time_s,
        summary.speed_up,
        if result.waited_s > 0.0 {
            format!(
                ", after {:.0} s waiting for the start command",
                result.waited_s
            )
        } else {
            String::new()
        }
    ));
    if let Some(t) = result.truth {
        lines.push(format!(
            "  against truth: cross-track {:.1} ± {:.1} mm (mean |e| {:.1} mm), edge estimate RMSE {:.1} mm, skew RMSE {:.2}°",
            t.cross_track_error_mm.mean, t.cross_track_error_mm.sd, t.cross_track_error_mm.mean_abs, t.edge_estimate_error_mm.rmse, t.skew_error_deg.rmse
        ));
    }
    super::session_end(
        lines,
        &folder,
        &unwritten,
        &result.stop,
        &evaluation,
        &a.mission.display().to_string(),
    )
}

/// The last resort: a loop that stays silent after the supervisor stopped the drive is given
/// up on, with what was recorded row by row left in `dir`.
pub(super) fn end_on_stall(dir: &Path) -> planner_exec::OnStall {
    let dir = dir.to_path_buf();
    std::sync::Arc::new(move |why: &str| {
        eprintln!(
            "planner: {why}; ending the process. The records up to the last tick are in {}",
            dir.display()
        );
        std::process::exit(i32::from(EXIT_STOPPED));
    })
}

/// The back ends a mission names, slot by slot, as the recording's metadata lists them.
pub(super) fn plugins_of(m: &planner_mission::Mission) -> [(&'static str, &str); 4] {
    [
        ("localization", m.localization.plugin.plugin.as_str()),
        ("source", m.localization.source.name()),
        ("drive", m.drive.plugin.as_str()),
        ("probe", m.probe.plugin.plugin.as_str()),
    ]
}

/// Wall-clock seconds left: the mission time left at the pace the run has kept so far (a
/// simulation runs faster than the clock, hardware at it); the plan's own figure until a second
/// of mission has passed.
fn wall_time_left(mission_left: f64, mission_elapsed: f64, wall_elapsed: f64) -> f64 {
    if mission_elapsed > 1.0 {
        mission_left * wall_elapsed / mission_elapsed
    } else {
        mission_left
    }
}

/// Whether `host` is this machine only.
fn is_loopback(host: &str) -> bool {
    let h = host.trim_start_matches('[').trim_end_matches(']');
    h == "localhost"
        || h.parse::<std::net::IpAddr>()
            .is_ok_and(|ip| ip.is_loopback())
}

/// Ctrl-C, SIGTERM (what systemd, docker and supervisors send) and SIGHUP (a closed terminal)
/// e-stop the run: the supervisor quick-stops the drive at once, even with the loop held in a
/// back-end call; the run then ends with its records closed and its report written (exit 4).
pub(super) fn stop_on_signals(opts: &RunOptions) -> Result<()> {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP])
        .context("cannot install the signal handlers")?;
    let (estop, cause) = (opts.estop.clone(), opts.estop_cause.clone());
    std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || {
            for s in signals.forever() {
                let name = match s {
                    SIGINT => "SIGINT (Ctrl-C)",
                    SIGTERM => "SIGTERM",
                    _ => "SIGHUP",
                };
                let _ = cause.set(format!("{name} received"));
                estop.store(true, std::sync::atomic::Ordering::SeqCst);
            }
        })
        .context("cannot start the signal thread")?;
    Ok(())
}

/// The ROS 2 bridge, as one more observer of the run.
#[cfg(feature = "ros2")]
fn ros2_bridge(
    a: &Args,
    plan: &planner_plan::plan::Plan,
    opts: &RunOptions,
    epoch_ns: i64,
) -> Result<Box<dyn planner_exec::telemetry::Telemetry>> {
    use planner_telemetry::ros2::{Bridge, Plugins, Ros2Options, checked_domain};
    let mut o = Ros2Options::from_env()?;
    o.epoch_ns = epoch_ns;
    if let Some(d) = a.ros2_domain {
        o.domain_id = checked_domain(d)?;
    }
    let m = &plan.mission;
    let plugins = Plugins {
        localizer: &m.localization.plugin.plugin,
        drive: &m.drive.plugin,
        probe: &m.probe.plugin.plugin,
    };
    let bridge = Bridge::start(plan, &plugins, &o, opts)?;
    eprintln!(
        "warning: --ros2: anyone on DDS domain {} can read this run and publish start, stop or estop on /planner/command (see \"Safety and trust\" in the README)",
        bridge.domain()
    );
    eprintln!(
        "ROS 2: node /planner on DDS domain {}{}",
        bridge.domain(),
        if a.wait_start {
            "; waiting for `start` on /planner/command"
        } else {
            ""
        }
    );
    Ok(Box::new(bridge))
}

#[cfg(not(feature = "ros2"))]
fn ros2_bridge(
    _: &Args,
    _: &planner_plan::plan::Plan,
    _: &RunOptions,
    _: i64,
) -> Result<Box<dyn planner_exec::telemetry::Telemetry>> {
    anyhow::bail!(
        "--ros2: this planner was built without ROS 2 support; build it with `cargo build --release -p planner --features ros2`"
    )
}

#[cfg(test)]
mod tests {
    use super::{is_loopback, wall_time_left};

    #[test]
    fn time_left_goes_at_the_runs_own_pace() {
        // 100 s of mission in 12.5 s of wall time: 8× real time, 240 s of mission left is 30 s.
        assert_eq!(wall_time_left(240.0, 100.0, 12.5), 30.0);
        // On hardware, the pace is the clock's.
        assert_eq!(wall_time_left(240.0, 100.0, 100.0), 240.0);
        assert_eq!(wall_time_left(240.0, 0.5, 0.01), 240.0);
    }

    #[test]
    fn only_this_machines_addresses_count_as_loopback() {
        for h in ["127.0.0.1", "127.1.2.3", "localhost", "::1", "[::1]"] {
            assert!(is_loopback(h), "{h}");
        }
        for h in ["0.0.0.0", "::", "192.168.1.20", "crawler.local", ""] {
            assert!(!is_loopback(h), "{h}");
        }
    }
}
