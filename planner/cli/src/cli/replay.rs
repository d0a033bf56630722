//! `planner replay RUN/run.mcap`: feeds a run's recorded depth frames, encoder readings and probe
//! readings through the localizer, fusion and controller again, and compares the estimates and
//! wheel commands tick by tick with the recorded ones; with `--localization-config`, shows how
//! another localizer setting would have behaved on exactly the same data. Where the recording
//! kept one image in N, the ticks with an image are localized again and the others take the
//! estimate recorded for them; the comparison of estimates covers the re-computed ticks.

use anyhow::{Context, Result, bail};
use planner_exec::{RunOptions, backends, clock::SimClock, records::Recorder};
use planner_mission::model::SourceSpec;
use planner_records::{RunFile, RunFolder};
use planner_telemetry::replay::{self, Difference};
use serde_json::{Value, json};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The recording (`run.mcap` in a run folder).
    recording: PathBuf,
    /// Localizer settings (the mission's `localization.config` map, YAML or JSON) to replay with
    /// instead of the recorded ones.
    #[arg(long, value_name = "FILE")]
    localization_config: Option<PathBuf>,
    /// Folder for the replay's own run records (default: `replay/` beside the recording).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Show at most this many differing values (all with --json).
    #[arg(long, default_value_t = 40)]
    show: usize,
    /// One JSON object: the summary and every difference.
    #[arg(long)]
    json: bool,
}

const ESTIMATE_FIELDS: &[&str] = &[
    "parallel_distance_mm",
    "skew_deg",
    "perpendicular_distance_mm",
    "refused",
];
const COMMAND_FIELDS: &[&str] = &["left_mm_s", "right_mm_s"];

fn diff_json(d: &Difference) -> Value {
    json!({"time_s": d.time_s, "field": d.field, "recorded": d.recorded, "replayed": d.replayed})
}

pub fn run(a: Args) -> Result<ExitCode> {
    let bytes = std::fs::read(&a.recording)
        .with_context(|| format!("cannot read {}", a.recording.display()))?;
    let mut recorded = replay::read(&bytes).with_context(|| a.recording.display().to_string())?;
    let run_dir = a
        .recording
        .parent()
        .map(|p| p.to_path_buf())
        .unwrap_or_default();
    let mission_path = RunFolder::at(&run_dir).path(RunFile::Mission);
    let mut m = planner_mission::load_str(&recorded.mission_text, &mission_path)
        .with_context(|| format!("{}: the recorded mission", a.recording.display()))?;
    m.dir = Some(run_dir.clone());
    if let Some(p) = &a.localization_config {
        m.localization.plugin.config = super::read_settings(p)?;
    }
    // The recorded inputs stand in for the camera, the drive and the probe.
    m.localization.source = SourceSpec::Sim;
    m.drive.plugin = "sim".into();
    m.drive.config = Value::Null;
    m.probe.plugin.plugin = "sim-ut".into();
    let plan = planner_plan::plan(&m);
    if let (Some(first), Some(planned)) = (recorded.legs.first(), plan.legs.first())
        && first.1 != planned.number
    {
        bail!(
            "{}: a resumed session's recording (it starts at leg {}); replay runs a mission from its first leg: replay the run's first recording, run.mcap",
            a.recording.display(),
            first.1
        );
    }
    let mut b = backends::build(&m)?;
    let old_estimates = std::mem::take(&mut recorded.estimates);
    let old_commands = std::mem::take(&mut recorded.commands);
    let (frames, truncated, rounded) =
        (recorded.frames.len(), recorded.truncated, recorded.rounded);
    // Which localizing ticks are localized again: those whose image was recorded.
    let recomputed: Vec<usize> = recorded
        .answers
        .iter()
        .enumerate()
        .filter(|(_, a)| matches!(a, replay::Answer::Recompute(_)))
        .map(|(i, _)| i)
        .collect();
    let mission_text = recorded.mission_text.clone();
    replay::install(&mut b, recorded, m.crawler.camera.intrinsics)
        .context("cannot put the recording in place of the back ends")?;

    let out = a.out.clone().unwrap_or_else(|| run_dir.join("replay"));
    let mut rec = Recorder::create(&out)
        .with_context(|| format!("cannot create the replay folder {}", out.display()))?;
    let mcap_path = RunFolder::at(&out).path(RunFile::Recording);
    rec.observe(Box::new(
        planner_telemetry::recording::Recording::create(
            &mcap_path,
            &plan,
            &mission_text,
            &[
                ("localization", m.localization.plugin.plugin.as_str()),
                ("source", "replay"),
            ],
            m.simulation.start_unix_ns,
            planner_telemetry::recording::Pace::AsFastAsPossible,
        )
        .with_context(|| format!("cannot create {}", mcap_path.display()))?,
    ));
    let collector = replay::Collector::default();
    rec.observe(Box::new(collector.clone()));
    let result = planner_exec::run(
        &plan,
        &mut b,
        &mut rec,
        &mut SimClock::default(),
        &RunOptions::default(),
        &mut |_| {},
    );
    rec.close_observers(result.stop.time_s)
        .map_err(|(name, e)| anyhow::anyhow!("cannot finish {name}: {e}"))?;
    let new = collector.take();
    let localizing = old_estimates.len();
    let only_recomputed = |all: &[(u64, Value)]| -> Vec<(u64, Value)> {
        recomputed
            .iter()
            .filter_map(|&i| all.get(i).cloned())
            .collect()
    };
    let (n_est, d_est) = replay::compare(
        &only_recomputed(&old_estimates),
        &only_recomputed(&new.estimates),
        ESTIMATE_FIELDS,
    );
    let recomputed_s: Vec<f64> = recomputed
        .iter()
        .map(|&i| old_estimates[i].0 as f64 / 1e9)
        .collect();
    let (n_cmd, d_cmd) = replay::compare(&old_commands, &new.commands, COMMAND_FIELDS);
    let ticks_differing = |d: &[Difference]| {
        let mut t: Vec<u64> = d.iter().map(|x| (x.time_s * 1e3).round() as u64).collect();
        t.dedup();
        t.len()
    };
    let identical = d_est.is_empty() && d_cmd.is_empty();
    if a.json {
        super::out(&serde_json::to_string_pretty(&json!({
            "recording": a.recording,
            "truncated": truncated,
            "frames": frames,
            "localizing_ticks": localizing,
            "recomputed_ticks_s": recomputed_s,
            "as_recorded_ticks": localizing - recomputed.len(),
            "rounded": rounded,
            "stop": {"kind": result.stop.kind, "message": result.stop.message},
            "estimates": {"count": n_est, "ticks_differing": ticks_differing(&d_est), "differences": d_est.iter().map(diff_json).collect::<Vec<_>>()},
            "commands": {"count": n_cmd, "ticks_differing": ticks_differing(&d_cmd), "differences": d_cmd.iter().map(diff_json).collect::<Vec<_>>()},
            "identical": identical,
        }))?)?;
        return Ok(ExitCode::SUCCESS);
    }
    let all: Vec<&Difference> = d_est.iter().chain(&d_cmd).collect();
    if !all.is_empty() {
        super::out(&format!(
            "{:>9}  {:<28} {:>14} {:>14}",
            "time_s", "field", "recorded", "replayed"
        ))?;
        for d in all.iter().take(a.show) {
            super::out(&format!(
                "{:>9.2}  {:<28} {:>14} {:>14}",
                d.time_s,
                d.field,
                short(&d.recorded),
                short(&d.replayed)
            ))?;
        }
        if all.len() > a.show {
            super::out(&format!(
                "  … {} more (--show N, or --json)",
                all.len() - a.show
            ))?;
        }
    }
    super::out(&format!(
        "{}: {} of {localizing} localizing ticks re-computed from their recorded images{}{}; estimates: {}; wheel commands: {}; the replay ended with {} ({}). Records: {}",
        a.recording.display(),
        recomputed.len(),
        if recomputed.len() < localizing {
            format!(
                ", the other {} given the estimates recorded for them",
                localizing - recomputed.len()
            )
        } else {
            String::new()
        },
        match (truncated, rounded) {
            (true, _) => " (the recording was cut short)",
            (false, true) => {
                " (the recording keeps those estimates rounded: the fusion may differ in the last digits)"
            }
            _ => "",
        },
        if d_est.is_empty() {
            format!("all {n_est} identical")
        } else {
            format!("{} of {n_est} ticks differ", ticks_differing(&d_est))
        },
        if d_cmd.is_empty() {
            format!("all {n_cmd} identical")
        } else {
            format!("{} of {n_cmd} ticks differ", ticks_differing(&d_cmd))
        },
        result.stop.kind,
        result.stop.message,
        out.display()
    ))?;
    Ok(ExitCode::SUCCESS)
}

fn short(v: &Value) -> String {
    match v {
        Value::Number(n) => n.as_f64().map_or(n.to_string(), |x| format!("{x:.3}")),
        Value::Null => "-".into(),
        Value::String(s) => s.chars().take(14).collect(),
        other => other.to_string(),
    }
}
