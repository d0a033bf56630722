//! `planner plan FILE [--json PATH] [--svg PATH]`: the plan as a table, JSON and a plate map.

use super::EXIT_INFEASIBLE;
use anyhow::Result;
use planner_plan::json;
use planner_report::{svg, table};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The mission file.
    mission: PathBuf,
    /// Write the plan as JSON to this file (`-` for standard output, which then holds only it).
    #[arg(long, value_name = "PATH")]
    json: Option<PathBuf>,
    /// Write the plate map as SVG to this file.
    #[arg(long, value_name = "PATH")]
    svg: Option<PathBuf>,
    /// Exit 0 even when the plan has infeasible legs or misses its coverage.
    #[arg(long)]
    allow_infeasible: bool,
    /// Do not print the table.
    #[arg(long, short)]
    quiet: bool,
}

/// What the run's recording will take on disk, at the mission's image rate and at every frame.
fn recording_estimate(plan: &planner_plan::plan::Plan) -> String {
    use planner_telemetry::recording::estimated_bytes;
    let m = &plan.mission;
    let every = m.recording.depth_image_every;
    let (t, hz) = (plan.totals.duration, m.control.rate_hz);
    let mb = |n| estimated_bytes(t, hz, n) / 1e6;
    let rate = match every {
        0 => "no depth images".to_string(),
        1 => "every depth image".to_string(),
        n => format!("one depth image in {n}"),
    };
    format!(
        "Recording (run.mcap): about {:.0} MB for the mission ({rate}; {:.0} MB per minute){}",
        mb(every),
        estimated_bytes(60.0, hz, every) / 1e6,
        if every == 1 {
            String::new()
        } else {
            format!("; every frame would take about {:.0} MB", mb(1))
        }
    )
}

/// What sizing one indication across the lines adds to the run: the follow-up laid around a
/// flaw no larger than the beam found mid-plate (larger flaws take a larger square).
fn follow_up_allowance(plan: &planner_plan::plan::Plan) -> String {
    use planner_plan::plan::{Flagged, follow_up, follow_up_side};
    let m = &plan.mission;
    if !m.acceptance.follow_up {
        return "Follow-up: off (acceptance.follow_up: false): an indication seen on one line is left unsized and the verdict not evaluated".into();
    }
    let centre = planner_sdk::math::Point2::new(m.plate.length / 2.0, m.plate.width / 2.0);
    let f = Flagged {
        from: centre,
        to: centre,
    };
    let legs = follow_up(plan, &[f], (centre, planner_sdk::Travel::East), 0);
    let seconds: f64 = legs.iter().map(|l| l.duration).sum();
    format!(
        "Follow-up allowance: each indication adds about {:.0} s ({} lines at {:.0} mm index over a {:.0} mm square around it, more for a larger flaw), sizing it across the lines",
        seconds,
        legs.len(),
        m.probe.follow_up_index * 1e3,
        follow_up_side(m, &f) * 1e3
    )
}

pub fn run(a: Args) -> Result<ExitCode> {
    let m = planner_mission::load(&a.mission)?;
    let plan = planner_plan::plan(&m);
    let json_to_stdout = a.json.as_deref() == Some(Path::new("-"));
    if !a.quiet && !json_to_stdout {
        super::out(table::render(&plan).trim_end())?;
        super::out(&recording_estimate(&plan))?;
        super::out(&follow_up_allowance(&plan))?;
    }
    if let Some(path) = &a.json {
        let text = json::to_text(&plan);
        if json_to_stdout {
            std::io::stdout().write_all(text.as_bytes())?;
        } else {
            super::write_file(path, &text)?;
        }
    }
    if let Some(path) = &a.svg {
        super::write_file(path, &svg::render(&plan))?;
    }
    if plan.feasible() || a.allow_infeasible {
        Ok(ExitCode::SUCCESS)
    } else {
        eprintln!(
            "{}: the plan is not feasible ({}); fix the mission or pass --allow-infeasible",
            a.mission.display(),
            plan.problem_summary()
        );
        Ok(ExitCode::from(EXIT_INFEASIBLE))
    }
}
