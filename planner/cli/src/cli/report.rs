//! `planner report RUN_DIR [--standard …] [--class S2/E3] [--level B]`: re-evaluates a finished
//! run against the mission's requirement or another one, without running it again. It never
//! edits the run: it writes a numbered revision beside it (`revisions/N/`), or none when an
//! earlier one holds the same findings. A run that ended without its summary (killed, or the
//! power cut) first gets the summary and report it would have written, rebuilt from its
//! journal and record files (only files that are missing are written).

use anyhow::{Context, Result};
use planner_mission::file::{AcceptanceFile, AcceptanceStandard};
use planner_records::evaluation::RevisionDoc;
use planner_records::revisions::{self, Revision, RevisionRow};
use planner_records::{ReportDoc, RunFile, RunFolder, Summary, journal};
use planner_report::view::RunView;
use planner_report::{rebuild, record};

use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum Standard {
    En10160,
    A578,
    A435,
}

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The run folder (`planner run` wrote it).
    run: PathBuf,
    /// The standard to evaluate against (default: the mission's).
    #[arg(long, value_enum)]
    standard: Option<Standard>,
    /// EN 10160 classes, body/edge, e.g. S2/E3.
    #[arg(long)]
    class: Option<String>,
    /// A578 level: A, B or C.
    #[arg(long)]
    level: Option<String>,
}

/// The run's own summary and report, for a run that ended without writing them (killed, or
/// the power cut): rebuilt from its journal and record files, beside them, and only the files
/// that are missing (an evaluation the run did write is kept as it is).
fn rebuild(folder: &RunFolder, m: &planner_mission::Mission) -> Result<ExitCode> {
    let journal_path = folder.path(RunFile::Journal);
    let read = journal::read(&journal_path)?;
    let plan = planner_plan::plan(m);
    if rebuild::plan_differs(&plan, &read).is_some() {
        anyhow::bail!(
            "{}: this planner plans the mission differently from the run recorded in {} \
             (another version?): nothing rebuilt",
            folder.dir().display(),
            journal_path.display()
        );
    }
    let rebuild::Rebuilt {
        evaluation: e,
        readings,
        summary,
        revision,
        html,
    } = rebuild::documents(&plan, folder, &read, super::run::utc_now().1)?;
    if !folder.path(RunFile::Evaluation).exists() {
        planner_results::write_files(
            &plan,
            &m.acceptance,
            &e,
            &readings,
            folder,
            &summary.started_utc,
            revision,
        )
        .with_context(|| {
            format!(
                "cannot write the evaluation into {}",
                folder.dir().display()
            )
        })?;
    }
    let write = |file: RunFile, bytes: &[u8]| {
        let path = folder.path(file);
        planner_records::document::write_whole(&path, bytes)
            .with_context(|| format!("cannot write {}", path.display()))
    };
    if !folder.path(RunFile::Report).exists() {
        write(RunFile::Report, html.as_bytes())?;
    }
    if !folder.path(RunFile::Nde).exists()
        && let Some(e) = super::write_nde(&plan, folder)
    {
        anyhow::bail!(e);
    }
    write(
        RunFile::Summary,
        (serde_json::to_string_pretty(&summary)? + "\n").as_bytes(),
    )?;
    super::out(&format!(
        "{}: rebuilt summary.json and report.html from the journal ({} entries{}): {} — {}",
        folder.dir().display(),
        read.entries.len(),
        if read.torn_bytes > 0 {
            format!(", a torn last line of {} bytes dropped", read.torn_bytes)
        } else {
            String::new()
        },
        summary.stop.kind,
        summary.stop.message
    ))?;
    super::out(&super::verdict_lines(&folder.dir().display().to_string(), &e).join("\n"))?;
    Ok(super::verdict_exit(&e))
}

pub fn run(a: Args) -> Result<ExitCode> {
    let folder = RunFolder::at(&a.run);
    if let Some(pid) = planner_records::create::live_lock(&a.run) {
        anyhow::bail!(
            "{}: a run is writing this folder (process {pid}); evaluate it when the run has ended",
            a.run.display()
        );
    }
    let mission_path = folder.path(RunFile::Mission);
    let m = planner_mission::load(&mission_path)
        .with_context(|| format!("{} is not a run folder", a.run.display()))?;
    if !folder.path(RunFile::Summary).exists() && folder.path(RunFile::Journal).exists() {
        let code = rebuild(&folder, &m)?;
        if a.standard.is_none() && a.class.is_none() && a.level.is_none() {
            return Ok(code);
        }
    }
    let criteria = if a.standard.is_some() || a.class.is_some() || a.level.is_some() {
        let file = AcceptanceFile {
            standard: a.standard.map(|s| match s {
                Standard::En10160 => AcceptanceStandard::En10160,
                Standard::A578 => AcceptanceStandard::A578,
                Standard::A435 => AcceptanceStandard::A435,
            }),
            class: a.class.clone(),
            level: a.level.clone(),
            complete_loss_percent: Some(m.acceptance.complete_loss * 100.0),
            counting: None,
            window: None,
            thickness_minus_mm: Some(m.acceptance.tolerance.0 * 1e3),
            thickness_plus_mm: Some(m.acceptance.tolerance.1 * 1e3),
            follow_up: Some(m.acceptance.follow_up),
            group_within_mm: Some(m.acceptance.group_within * 1e3),
        };
        planner_mission::acceptance::criteria(&file, &m.pattern.pattern)?
    } else {
        m.acceptance.clone()
    };
    let plan = planner_plan::plan(&m);
    let (mut e, readings) = planner_results::evaluate_folder(&plan, &criteria, &folder)?;
    // A run that stopped early stays unevaluated, whatever standard it is held to now; without
    // its summary nothing says it completed, so it is not evaluated either.
    let summary = Summary::read(&folder.path(RunFile::Summary));
    match &summary {
        Ok(s) if s.completed => {}
        Ok(s) => e.incomplete(&format!("{}: {}", s.stop.kind, s.stop.message)),
        Err(why) => e.incomplete(&format!("no summary of the run ({why})")),
    }
    // The inspection's date is the run's, never the day of the re-evaluation.
    let inspected = match &summary {
        Ok(s) => s.started_utc.clone(),
        Err(_) => ReportDoc::read(&folder.path(RunFile::ReportJson))
            .map(|r| r.date_utc)
            .unwrap_or_else(|_| "unknown".into()),
    };
    let (_, now) = super::run::utc_now();
    let row = |number| RevisionRow {
        revision: number,
        evaluated_utc: now.clone(),
        required: e.required.clone(),
        status: e.verdict.status.name().into(),
    };
    let written = revisions::revise(&folder, row, |rev, number| {
        let revision = RevisionDoc {
            number,
            evaluated_utc: now.clone(),
        };
        planner_results::write_files(
            &plan,
            &criteria,
            &e,
            &readings,
            rev,
            &inspected,
            revision.clone(),
        )?;
        if let Ok(s) = &summary {
            let view = RunView::read(&folder).map_err(std::io::Error::other)?;
            let html = record::document(&plan, &view, s, &e, &revision, &inspected);
            planner_records::document::write_whole(&rev.path(RunFile::Report), html.as_bytes())?;
        }
        Ok(())
    })
    .with_context(|| format!("cannot write the evaluation into {}", a.run.display()))?;
    super::out(&super::verdict_lines(&a.run.display().to_string(), &e).join("\n"))?;
    for i in &e.indications {
        super::out(&format!(
            "  indication {}: ({:.0}, {:.0}) mm, {:.0} × {:.0} mm, {:.0} mm², depth {}, back wall −{:.0} %{}",
            i.id,
            i.x * 1e3,
            i.y * 1e3,
            i.extent_x * 1e3,
            i.extent_y * 1e3,
            i.area * 1e6,
            i.depth.map_or("-".into(), |d| format!("{:.1} mm", d * 1e3)),
            i.back_wall_loss_percent,
            if i.complete_loss {
                ", complete loss"
            } else {
                ""
            }
        ))?;
    }
    if let Some(t) = &e.thickness {
        super::out(&format!(
            "  thickness: min {:.3} mm at ({:.0}, {:.0}) mm, mean {:.3} mm, {} outside tolerance",
            t.min_mm,
            t.min_at_mm.0,
            t.min_at_mm.1,
            t.mean_mm,
            t.out_of_tolerance.len()
        ))?;
    }
    match written {
        Revision::New(n, dir) => {
            super::out(&format!(
                "  written: revision {n} of the evaluation, in {}:",
                dir.display()
            ))?;
            let mut files = vec![
                RunFile::Evaluation,
                RunFile::Indications,
                RunFile::GaugeGrid,
                RunFile::ReportJson,
            ];
            if summary.is_ok() {
                files.push(RunFile::Report);
            }
            for f in files {
                super::out(&format!("    {}", f.name()))?;
            }
            if summary.is_err() {
                super::out("  (no report.html: the run has no summary to draw it from)")?;
            }
        }
        Revision::Same(n, dir) => super::out(&format!(
            "  nothing written: revision {n} ({}) holds these findings already",
            dir.display()
        ))?,
    }
    Ok(super::verdict_exit(&e))
}
