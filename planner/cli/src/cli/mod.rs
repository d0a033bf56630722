//! Command-line parsing and dispatch; one module per subcommand. Errors are reported for
//! people here, with anyhow; the library returns typed errors.

mod calibrate;
mod drive;
mod eval;
mod localize;
mod pdf;
mod plan;
mod plugins;
mod probe;
mod render;
mod replay;
mod report;
mod resume;
mod run;
mod schema;
mod status_lines;
mod validate;
mod yard;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Exit code for a command that would overwrite records (a run folder that exists).
pub const EXIT_USAGE: u8 = 2;

/// Exit code for a plan that cannot be driven as it stands.
pub const EXIT_INFEASIBLE: u8 = 3;

/// Exit code of a completed run (or a re-evaluation) whose verdict is does-not-meet.
pub const EXIT_DOES_NOT_MEET: u8 = 5;

/// Exit code of a completed run (or a re-evaluation) that could not be evaluated: not scanned
/// as the standard requires, or stopped (a re-evaluation of a stopped run).
pub const EXIT_NOT_EVALUATED: u8 = 6;

/// The exit code a verdict gives: 0 meets, 5 does not meet, 6 not evaluated; scripts act on it.
pub fn verdict_exit(e: &planner_results::Evaluation) -> ExitCode {
    match e.verdict.status {
        planner_results::Status::Meets => ExitCode::SUCCESS,
        planner_results::Status::DoesNotMeet => ExitCode::from(EXIT_DOES_NOT_MEET),
        planner_results::Status::NotEvaluated => ExitCode::from(EXIT_NOT_EVALUATED),
    }
}

/// Plans and runs autonomous ultrasonic inspections of steel plate.
#[derive(Debug, Parser)]
#[command(name = "planner", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Check a mission file and print what it resolves to.
    Validate(validate::Args),
    /// Plan a mission: legs, coverage and time, as a table, JSON and an SVG map.
    Plan(plan::Args),
    /// Run a mission in closed loop (in simulation by default) and write a report.
    Run(run::Args),
    /// Print the JSON Schema of mission files (for editor completion).
    Schema(schema::Args),
    /// Localize the crawler against the plate edges in depth frames (16-bit PNGs).
    Localize(localize::Args),
    /// Measure how far the camera sees a plate reach beyond its edges, from frames of
    /// placements measured with a tape, and write the camera file with it.
    Calibrate(calibrate::Args),
    /// Re-evaluate a finished run against its requirement or another one.
    Report(report::Args),
    /// Go on with a run that did not complete (killed, the power cut, a stop), in its folder:
    /// the interrupted leg again from its start, then the rest.
    Resume(resume::Args),
    /// Print a run's report.html to an A4 PDF (with headless Chromium).
    Pdf(pdf::Args),
    /// List the plugins, or show one plugin's documentation and configuration schema.
    Plugins(plugins::Args),
    /// Reproduce the paper's static and dynamic tests on the simulator.
    Eval(eval::Args),
    /// Replay a run's recording through the localizer and controller, and compare.
    Replay(replay::Args),
    /// The yard: an office that plans a delivery of plates onto crawlers, the crawlers, and
    /// the commands that queue plates and read the results.
    Yard(yard::Args),
    /// Talk to the crawler's drives: `drive check` brings them up and reports them.
    Drive(drive::Args),
    /// Talk to the mission's UT instrument: `probe check` opens it, reports it and takes a
    /// few readings; nothing moves.
    Probe(probe::Args),
    /// Write synthetic depth frames of the paper's static protocol, a camera file and the truth.
    Render(render::Args),
}

/// Runs the command line.
/// Which side of the crawler an edge is on, as the commands that take frames ask it.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum Side {
    Left,
    Right,
}

impl From<Side> for planner_sdk::EdgeSide {
    fn from(s: Side) -> Self {
        match s {
            Side::Left => planner_sdk::EdgeSide::Left,
            Side::Right => planner_sdk::EdgeSide::Right,
        }
    }
}

pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Validate(a) => validate::run(a),
        Command::Plan(a) => plan::run(a),
        Command::Run(a) => run::run(a),
        Command::Schema(a) => schema::run(a),
        Command::Localize(a) => localize::run(a),
        Command::Calibrate(a) => calibrate::run(a),
        Command::Render(a) => render::run(a),
        Command::Eval(a) => eval::run(a),
        Command::Plugins(a) => plugins::run(a),
        Command::Report(a) => report::run(a),
        Command::Resume(a) => resume::run(a),
        Command::Pdf(a) => pdf::run(a),
        Command::Drive(a) => drive::run(a),
        Command::Probe(a) => probe::run(a),
        Command::Replay(a) => replay::run(a),
        Command::Yard(a) => yard::run(a),
    };
    match result {
        Ok(code) => code,
        // A reader that stopped reading (`planner localize ... | head`) is not an error.
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// Writes one line to standard output, returning the error (a closed pipe included) instead of
/// panicking as `println!` would.
pub fn out(line: &str) -> std::io::Result<()> {
    use std::io::Write;
    let mut o = std::io::stdout().lock();
    o.write_all(line.as_bytes())?;
    o.write_all(b"\n")
}

/// The verdict first, for people: `NAME: STATUS REQUIRED`, then what was found, then why it is
/// not evaluated (one line each).
pub fn verdict_lines(name: &str, e: &planner_results::Evaluation) -> Vec<String> {
    use planner_results::Status;
    let mut lines = vec![format!(
        "{name}: {} {}{}",
        e.verdict.status.headline(),
        e.required,
        if e.indicative() {
            " (indicative: the rules are recalled, not verified against the standard's text)"
        } else {
            ""
        }
    )];
    let thickness = e
        .thickness
        .as_ref()
        .map(|t| {
            format!(
                ", thinnest gauge {:.2} mm, {} outside tolerance",
                t.min_mm,
                t.out_of_tolerance.len()
            )
        })
        .unwrap_or_default();
    lines.push(format!(
        "  found: {} indication(s), {} rejectable{thickness}",
        e.indications.len(),
        e.rejectable()
    ));
    if !e.verdict.reasons.is_empty() {
        lines.push(
            if e.verdict.status == Status::DoesNotMeet {
                "  what was not scanned as the standard requires stays unevaluated:"
            } else {
                "  why:"
            }
            .into(),
        );
        lines.extend(e.verdict.reasons.iter().map(|r| format!("    - {r}")));
    }
    lines
}

/// Reads a settings file (a plugin's `config:` map as YAML or JSON), naming the file, line and
/// column of a syntax error.
pub fn read_settings(p: &std::path::Path) -> anyhow::Result<serde_json::Value> {
    use anyhow::Context;
    let text =
        std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display()))?;
    planner_mission::yaml::parse(&text).map_err(|f| {
        let at = f
            .location
            .map(|l| format!(":{}:{}", l.line, l.column))
            .unwrap_or_default();
        anyhow::anyhow!("{}{at}: {}", p.display(), f.message)
    })
}

/// Writes a file of the run or plan, naming it when that fails.
/// A session's closing documents, `summary.json` and `report.html`, each written whole; what
/// cannot be written is said in the list returned, and the other still tried.
pub fn write_documents(
    folder: &planner_records::RunFolder,
    summary: &planner_records::Summary,
    html: String,
) -> anyhow::Result<Vec<String>> {
    use planner_records::RunFile;
    let mut unwritten = Vec::new();
    for (file, text) in [
        (
            RunFile::Summary,
            serde_json::to_string_pretty(summary)? + "\n",
        ),
        (RunFile::Report, html),
    ] {
        if let Err(e) = write_file(&folder.path(file), &text) {
            unwritten.push(format!("{e:#}"));
        }
    }
    Ok(unwritten)
}

/// Writes the run's `results.nde` from its records; what could not be written, if anything.
pub fn write_nde(
    plan: &planner_plan::plan::Plan,
    folder: &planner_records::RunFolder,
) -> Option<String> {
    planner_nde::write_run(plan, folder, &run::utc_now().1)
        .err()
        .map(|e| {
            format!(
                "cannot write the .nde file in {}: {e}",
                folder.dir().display()
            )
        })
}

/// How a session's command ends: its lines (and the report's path) out, what could not be
/// written said, and the exit code: the verdict's when the mission completed with every
/// document written, else 4 (`what` names the run in the stop line).
pub fn session_end(
    mut lines: Vec<String>,
    folder: &planner_records::RunFolder,
    unwritten: &[String],
    stop: &planner_exec::Stop,
    e: &planner_results::Evaluation,
    what: &str,
) -> anyhow::Result<ExitCode> {
    lines.push(format!(
        "  report: {}",
        folder.path(planner_records::RunFile::Report).display()
    ));
    out(&lines.join("\n"))?;
    for u in unwritten {
        eprintln!("error: {u}");
    }
    let completed = stop.kind == planner_exec::StopKind::Completed;
    if completed && unwritten.is_empty() {
        return Ok(verdict_exit(e));
    }
    if !completed {
        eprintln!("{what}: stopped ({}): {}", stop.kind, stop.message);
    }
    Ok(ExitCode::from(run::EXIT_STOPPED))
}

pub fn write_file(path: &std::path::Path, text: &str) -> anyhow::Result<()> {
    use anyhow::Context;
    planner_records::document::write_whole(path, text.as_bytes())
        .with_context(|| format!("cannot write {}", path.display()))
}
