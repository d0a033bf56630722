//! A run's summary rebuilt from its journal and record files, for a run that ended without
//! writing one (killed, or the power cut): what the journal says was done, counted from the
//! rows on the disk, and nothing the records do not hold.

use planner_plan::plan::Plan;
use planner_records::evaluation::RevisionDoc;
use planner_records::journal::{self, Event};
use planner_records::rows::{GaugeRow, ScanRow, TrackRow};
use planner_records::summary::{
    FollowUps, SUMMARY_FORMAT, Summary, SummaryCoverage, SummaryFrames, SummaryStop, SummaryVerdict,
};
use planner_records::{RecordError, RunFile, RunFolder};
use planner_results::{Evaluation, Reading};
use thiserror::Error;

/// Why a summary cannot be rebuilt.
#[derive(Debug, Error)]
pub enum RebuildError {
    /// The journal is missing, unreadable or damaged.
    #[error(transparent)]
    Journal(#[from] journal::JournalError),
    /// A record file is.
    #[error(transparent)]
    Records(#[from] RecordError),
    /// The journal does not begin with its session.
    #[error("{}: the journal does not begin with its session entry", .0.display())]
    NoSession(std::path::PathBuf),
}

/// The plan `plan` and the one the journal's session names, as SHA-256 hex (now, then), when
/// they differ: a planner that plans the mission otherwise would describe, or go on with,
/// another inspection than the one recorded. `None` when they agree or the journal names none.
pub fn plan_differs(plan: &Plan, read: &journal::Read) -> Option<(String, String)> {
    let Some(Event::Session { plan_sha256, .. }) = read.entries.first().map(|e| &e.event) else {
        return None;
    };
    let now = journal::sha256_hex(planner_plan::json::to_text(plan).as_bytes());
    (now != *plan_sha256).then(|| (now, plan_sha256.clone()))
}

/// How the run ended, as its journal tells: its stop entry, or, when the journal ends without
/// one, an interruption after the last entry.
pub fn stop_of(read: &journal::Read) -> SummaryStop {
    // The last session's: an earlier session's stop is what it was resumed from.
    let begun = read
        .entries
        .iter()
        .rposition(|e| matches!(e.event, Event::Resumed { .. }))
        .unwrap_or(0);
    let session = &read.entries[begun..];
    let last = session.iter().rev().find_map(|e| match &e.event {
        Event::Stop {
            time_s,
            kind,
            message,
            leg,
            part,
        } => Some(SummaryStop {
            kind: kind.clone(),
            message: message.clone(),
            leg: *leg,
            time_s: *time_s,
            part: part.clone(),
        }),
        _ => None,
    });
    if let Some(stop) = last {
        return stop;
    }
    let (mut time_s, mut leg, mut in_leg) = (0.0, None, false);
    for e in session {
        match &e.event {
            Event::LegStarted {
                time_s: t, leg: l, ..
            } => {
                (time_s, leg, in_leg) = (*t, Some(*l), true);
            }
            Event::LegEnded {
                time_s: t, leg: l, ..
            } => {
                (time_s, leg, in_leg) = (*t, Some(*l), false);
            }
            Event::Gauge { time_s: t, .. }
            | Event::ScanClosed { time_s: t, .. }
            | Event::Indication { time_s: t, .. }
            | Event::FollowUp { time_s: t, .. }
            | Event::Resumed { time_s: t, .. } => time_s = *t,
            Event::Session { .. } | Event::Stop { .. } => {}
        }
    }
    let where_ = match (leg, in_leg) {
        (Some(l), true) => format!("during leg {l}"),
        (Some(l), false) => format!("after leg {l}"),
        (None, _) => "before the first leg".into(),
    };
    SummaryStop {
        kind: "interrupted".into(),
        message: format!(
            "the run ended {where_} without stopping (killed, or the power cut); the last record \
             in the journal is at {time_s:.1} s"
        ),
        leg: leg.filter(|_| in_leg),
        time_s,
        part: None,
    }
}

/// The summary of the run in `folder`, from its journal and record files, with the
/// evaluation `e` made from them. Nothing in it is a figure the records do not hold: the
/// wall time and the errors against truth were never recorded, so they are zero and absent.
pub fn summary(
    plan: &Plan,
    folder: &RunFolder,
    read: &journal::Read,
    e: &Evaluation,
) -> Result<Summary, RebuildError> {
    let started_utc = match read.entries.first().map(|e| &e.event) {
        Some(Event::Session { started_utc, .. }) => started_utc.clone(),
        _ => return Err(RebuildError::NoSession(folder.path(RunFile::Journal))),
    };
    let stop = stop_of(read);
    let (mut legs_done, mut scan_legs_done, mut inserted, mut driven_follow_ups) = (0, 0, 0, 0);
    // After a follow-up the rest of the mission was re-planned: the legs then in the queue.
    let mut legs_total = plan.legs.len();
    let mut kinds: Vec<(usize, String)> = Vec::new();
    for entry in &read.entries {
        match &entry.event {
            Event::LegStarted { leg, kind, .. } => kinds.push((*leg, kind.clone())),
            Event::LegEnded { leg, .. } => {
                legs_done += 1;
                match kinds
                    .iter()
                    .rev()
                    .find(|(l, _)| l == leg)
                    .map(|k| k.1.as_str())
                {
                    Some(planner_exec::FOLLOW_UP_KIND) => driven_follow_ups += 1,
                    Some("scan") => scan_legs_done += 1,
                    _ => {}
                }
            }
            Event::FollowUp {
                legs, replanned, ..
            } => {
                inserted += legs;
                legs_total = legs_done + legs + replanned;
            }
            _ => {}
        }
    }
    let track = journal::current_rows::<TrackRow>(folder, RunFile::Track)?;
    let gauges = journal::current_rows::<GaugeRow>(folder, RunFile::Gauges)?;
    let scans = journal::current_rows::<ScanRow>(folder, RunFile::Scans)?;
    let localized = track
        .iter()
        .filter(|(_, t)| t.meas_edge_mm.is_some())
        .count();
    let refused = track.iter().filter(|(_, t)| t.refused.is_some()).count();
    let th: Vec<f64> = gauges
        .iter()
        .filter_map(|(_, g)| g.thickness_mm.map(|t| t.get()))
        .collect();
    let r3 = |v: f64| (v * 1000.0).round() / 1000.0;
    let run_time_s = track.last().map_or(0.0, |(_, t)| t.time_s.get());
    let m = &plan.mission;
    Ok(Summary {
        format: SUMMARY_FORMAT.into(),
        mission: m.name.clone(),
        plate_id: m.plate.id.clone(),
        started_utc,
        completed: stop.kind == "completed",
        stop,
        legs_done,
        legs_total,
        scan_legs_done,
        scan_legs_total: plan.totals.scan_legs,
        follow_up_legs: FollowUps {
            inserted,
            driven: driven_follow_ups,
        },
        coverage: SummaryCoverage {
            planned_percent: r3(plan.coverage.plate * 100.0),
            achieved_percent: r3(e.coverage.plate * 100.0),
        },
        gauges: crate::report::gauge_figures(&th, plan.layout.gauges.len()),
        indications: e.indications.len(),
        indication_samples: Some(
            scans
                .iter()
                .filter(|(_, s)| s.indication_amplitude_percent.is_some())
                .count(),
        ),
        verdict: Some(SummaryVerdict {
            status: e.verdict.status.name().into(),
            reasons: e.verdict.reasons.clone(),
        }),
        frames: SummaryFrames {
            localized,
            refused,
            total: Some(localized + refused),
        },
        run_time_s: (run_time_s * 10.0).round() / 10.0,
        wall_time_s: 0.0,
        waited_s: 0.0,
        speed_up: 0.0,
        truth: None,
    })
}

/// A run's closing documents made from its folder: the evaluation of every session's records
/// (left unevaluated when the journal's last stop is not a completion), the summary the
/// journal and records support, and the report of both.
pub struct Rebuilt {
    /// The evaluation against the mission's requirement.
    pub evaluation: Evaluation,
    /// The gauge readings it was made from.
    pub readings: Vec<Reading>,
    /// `summary.json`.
    pub summary: Summary,
    /// The evaluation's revision: the run's own (1), evaluated at the time given.
    pub revision: RevisionDoc,
    /// `report.html`.
    pub html: String,
}

/// The closing documents of the run in `folder` of `plan`, from its journal `read` and its
/// records, evaluated at `evaluated_utc`.
pub fn documents(
    plan: &Plan,
    folder: &RunFolder,
    read: &journal::Read,
    evaluated_utc: String,
) -> Result<Rebuilt, RebuildError> {
    let (mut evaluation, readings) =
        planner_results::evaluate_folder(plan, &plan.mission.acceptance, folder)?;
    let stop = stop_of(read);
    if stop.kind != "completed" {
        evaluation.incomplete(&format!("{}: {}", stop.kind, stop.message));
    }
    let summary = summary(plan, folder, read, &evaluation)?;
    let revision = RevisionDoc {
        number: 1,
        evaluated_utc,
    };
    let view = crate::view::RunView::read(folder)?;
    let html = crate::record::document(
        plan,
        &view,
        &summary,
        &evaluation,
        &revision,
        &summary.started_utc,
    );
    Ok(Rebuilt {
        evaluation,
        readings,
        summary,
        revision,
        html,
    })
}
