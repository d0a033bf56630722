//! `planner probe check MISSION`: the first thing to run on a new instrument. Opens the
//! mission's probe alone (nothing else is built and nothing moves), shows what it says of
//! itself, takes a few gauge readings over the mission's dwell and, for a scanning probe, a few
//! line-scan samples, then closes it.

use anyhow::{Context, Result, bail};
use planner_sdk::{PluginError, Probe};
use serde_json::{Value, json};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: Sub,
}

#[derive(Debug, clap::Subcommand)]
enum Sub {
    /// Open the probe, report it and take a few readings; nothing moves.
    Check {
        /// The mission whose `probe:` section names the instrument.
        mission: PathBuf,
        /// Gauge readings to take, each over the dwell.
        #[arg(long, default_value_t = 3)]
        readings: usize,
        /// Dwell of each reading, s (default: the mission's gauge_dwell_s).
        #[arg(long, value_name = "S")]
        dwell: Option<f64>,
        /// Load a plugin library the mission names by path.
        #[arg(long)]
        allow_plugin_path: bool,
        /// One JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
}

/// How often the instrument is polled while dwelling, as the control loop does.
const TICK: Duration = Duration::from_millis(100);

/// Line-scan samples a check takes from a scanning probe.
const SAMPLES: usize = 5;

fn dwell(p: &mut dyn Probe, s: f64) -> Result<(), PluginError> {
    p.start_gauge()?;
    let until = Instant::now() + Duration::from_secs_f64(s);
    while Instant::now() < until {
        std::thread::sleep(TICK);
        p.poll()?;
    }
    Ok(())
}

pub fn run(a: Args) -> Result<ExitCode> {
    let Sub::Check {
        mission,
        readings,
        dwell: dwell_s,
        allow_plugin_path,
        json,
    } = a.command;
    let m = planner_mission::load(&mission)?;
    let dwell_s = dwell_s.unwrap_or(m.probe.gauge_dwell);
    if !(dwell_s.is_finite() && dwell_s > 0.0 && dwell_s <= 60.0) {
        bail!("--dwell {dwell_s}: give 0–60 s");
    }
    let trust = planner_plugin_host::Trust {
        mission_paths: allow_plugin_path,
    };
    let mut p = planner_exec::backends::probe_for_check(&m, trust)
        .with_context(|| format!("{}: probe", mission.display()))?;
    let name = p.name().to_string();
    let fail = |e: PluginError| anyhow::anyhow!("{}: probe {name}: {e}", mission.display());
    p.start().map_err(fail)?;
    let mut gauges = Vec::new();
    for _ in 0..readings {
        dwell(p.as_mut(), dwell_s).map_err(fail)?;
        gauges.push(match p.gauge() {
            Ok(g) => json!({
                "thickness_mm": g.thickness * 1e3,
                "readings": g.readings,
                "spread_mm": g.spread * 1e3,
                "echoes": g.echoes,
            }),
            Err(PluginError::Rejected(why)) => json!({"rejected": why}),
            Err(e) => return Err(fail(e)),
        });
    }
    let mut samples = Vec::new();
    if p.scans() {
        p.start_scan().map_err(fail)?;
        for _ in 0..SAMPLES {
            std::thread::sleep(TICK);
            let s = p.sample().map_err(fail)?;
            samples.push(json!({
                "back_wall_percent": s.back_wall * 100.0,
                "indication": s.indication.map(|i| json!({"depth_mm": i.depth * 1e3, "amplitude_percent": i.amplitude * 100.0})),
            }));
        }
        p.stop_scan().map_err(fail)?;
    }
    let described = p.describe();
    p.stop().map_err(fail)?;
    if json {
        let d: serde_json::Map<String, Value> = described
            .into_iter()
            .map(|(k, v)| (k, Value::String(v)))
            .collect();
        super::out(&serde_json::to_string_pretty(&json!({
            "probe": name,
            "describe": d,
            "dwell_s": dwell_s,
            "gauges": gauges,
            "scans": samples,
        }))?)?;
        return Ok(ExitCode::SUCCESS);
    }
    super::out(&format!("probe {name} ({})", mission.display()))?;
    for (k, v) in &described {
        super::out(&format!("  {k:<10} {v}"))?;
    }
    for (i, g) in gauges.iter().enumerate() {
        let line = match g["rejected"].as_str() {
            Some(why) => format!("rejected: {why}"),
            None => format!(
                "{:.3} mm ({} reading(s) over {dwell_s:.1} s, spread {:.3} mm{})",
                g["thickness_mm"].as_f64().unwrap_or(f64::NAN),
                g["readings"],
                g["spread_mm"].as_f64().unwrap_or(f64::NAN),
                g["echoes"]
                    .as_u64()
                    .map_or(String::new(), |e| format!(", {e} echoes"))
            ),
        };
        super::out(&format!("  gauge {}: {line}", i + 1))?;
    }
    for (i, s) in samples.iter().enumerate() {
        super::out(&format!(
            "  sample {}: back wall {:.0} %{}",
            i + 1,
            s["back_wall_percent"].as_f64().unwrap_or(f64::NAN),
            match &s["indication"] {
                Value::Null => String::new(),
                i => format!(
                    ", echo at {:.1} mm ({:.0} %)",
                    i["depth_mm"].as_f64().unwrap_or(f64::NAN),
                    i["amplitude_percent"].as_f64().unwrap_or(f64::NAN)
                ),
            }
        ))?;
    }
    super::out("probe check: ok (nothing moved)")?;
    Ok(ExitCode::SUCCESS)
}
