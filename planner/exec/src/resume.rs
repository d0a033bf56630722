//! Where an unfinished run goes on from, read off its journal: the legs as the run had queued
//! them (each follow-up laid again from what the journal says it rastered around, the rest
//! re-planned after it as the run did), the leg it was in, to be driven again from its start,
//! and what was done before. Nothing here touches the run folder.

use crate::ResumeFrom;
use planner_plan::plan::{Flagged, Plan, PlannedLeg, follow_up, replan_rest};
use planner_records::journal::{Event, Read, RowCounts};
use planner_sdk::math::{Point2, Real};
use planner_sdk::{LegKind, Pose2};
use thiserror::Error;

/// Why a journal cannot be gone on with.
#[derive(Debug, Error, PartialEq)]
pub enum ResumeError {
    /// The journal does not begin with its session entry.
    #[error("the journal does not begin with its session entry")]
    NoSession,
    /// The run completed: nothing is left to do.
    #[error("the run completed ({0}): there is nothing to resume")]
    Completed(String),
    /// The journal's legs are not the plan's: another run's journal, or another plan.
    #[error(
        "journal entry {seq}: leg {found} where the plan's leg {expected} was due (a journal from another run?)"
    )]
    OtherRun {
        /// The entry.
        seq: u64,
        /// The leg it names.
        found: usize,
        /// The leg the queue had next.
        expected: usize,
    },
}

/// What a resumption goes on from, and what it tells the inspector.
#[derive(Debug, Clone)]
pub struct Resumption {
    /// For the executor.
    pub from: ResumeFrom,
    /// The session about to begin (2 for the first resumption).
    pub session: u32,
    /// The leg that was interrupted, if the run stopped in one.
    pub interrupted: Option<usize>,
    /// Rows in the record files when the last completed unit ended: the interrupted leg's
    /// rows come after them.
    pub kept_rows: RowCounts,
    /// The last mission time the journal records, s.
    pub last_time_s: Real,
    /// How the last session ended (`interrupted` when the journal just stops).
    pub last_stop: String,
}

fn time_of(e: &Event) -> Option<f64> {
    match e {
        Event::LegStarted { time_s, .. }
        | Event::LegEnded { time_s, .. }
        | Event::Gauge { time_s, .. }
        | Event::ScanClosed { time_s, .. }
        | Event::Indication { time_s, .. }
        | Event::FollowUp { time_s, .. }
        | Event::Resumed { time_s, .. }
        | Event::Stop { time_s, .. } => Some(*time_s),
        Event::Session { .. } => None,
    }
}

/// Replays the journal `read` of a run of `plan`. `agree` is how far the first fix may be from
/// the journal's pose (distance to the edge, m; skew, rad).
pub fn from_journal(
    plan: &Plan,
    read: &Read,
    agree: (Real, Real),
) -> Result<Resumption, ResumeError> {
    if !matches!(
        read.entries.first().map(|e| &e.event),
        Some(Event::Session { .. })
    ) {
        return Err(ResumeError::NoSession);
    }
    let m = &plan.mission;
    let start = m.start.pose;
    let mut queue: Vec<PlannedLeg> = plan.legs.clone();
    let mut k = 0usize;
    let mut pose = Pose2::new(start.x, start.y, m.start.travel.heading());
    let (mut legs, mut scans, mut follow_ups) = (0, 0, 0);
    let mut lines: Vec<usize> = Vec::new();
    let mut gauges: Vec<usize> = Vec::new();
    // Gauges of the leg under way count once it ends: a resumption drives it again.
    let mut pending: Vec<usize> = Vec::new();
    let mut kept_rows = RowCounts::default();
    let mut session = 1;
    let mut in_leg = None;
    let mut last_stop = None;
    let mut last_time_s: Real = 0.0;
    for entry in &read.entries {
        if let Some(t) = time_of(&entry.event) {
            last_time_s = last_time_s.max(t);
        }
        match &entry.event {
            Event::LegStarted { leg, .. } => {
                let expected = queue.get(k).map_or(0, |l| l.number);
                if *leg != expected {
                    return Err(ResumeError::OtherRun {
                        seq: entry.seq,
                        found: *leg,
                        expected,
                    });
                }
                in_leg = Some(*leg);
                last_stop = None;
            }
            Event::LegEnded {
                leg,
                x_mm,
                y_mm,
                heading_deg,
                rows,
                ..
            } => {
                let Some(done) = queue.get(k).filter(|l| l.number == *leg) else {
                    return Err(ResumeError::OtherRun {
                        seq: entry.seq,
                        found: *leg,
                        expected: queue.get(k).map_or(0, |l| l.number),
                    });
                };
                legs += 1;
                if done.follow_up {
                    follow_ups += 1;
                } else if done.kind == LegKind::Scan {
                    scans += 1;
                    if let Some(line) = done.line {
                        lines.push(line);
                    }
                }
                gauges.append(&mut pending);
                pose = Pose2::new(x_mm / 1e3, y_mm / 1e3, heading_deg.to_radians());
                kept_rows = *rows;
                in_leg = None;
                k += 1;
            }
            // The journal numbers gauges from 1.
            Event::Gauge { gauge, .. } => pending.push(gauge.saturating_sub(1)),
            Event::FollowUp {
                around,
                from_mm,
                after_leg,
                ..
            } => {
                // As the run did on the leg just ended: the follow-ups from where it ended, the
                // rest of the mission re-planned from where they end.
                let ended = k.checked_sub(1).and_then(|i| queue.get(i));
                let Some(ended) = ended.filter(|l| l.number == *after_leg) else {
                    return Err(ResumeError::OtherRun {
                        seq: entry.seq,
                        found: *after_leg,
                        expected: ended.map_or(0, |l| l.number),
                    });
                };
                let travel = ended.travel;
                let at: Vec<Flagged> = around
                    .iter()
                    .map(|a| Flagged {
                        from: Point2::new(a[0] / 1e3, a[1] / 1e3),
                        to: Point2::new(a[2] / 1e3, a[3] / 1e3),
                    })
                    .collect();
                let from = Point2::new(from_mm[0] / 1e3, from_mm[1] / 1e3);
                let extra = follow_up(plan, &at, (from, travel), k + 1);
                let after = extra.last().map_or((from, travel), |l| (l.to, l.travel));
                let rest = replan_rest(plan, &lines, &gauges, after, k + 1 + extra.len());
                queue.truncate(k);
                queue.extend(extra);
                queue.extend(rest);
            }
            Event::Resumed { superseded, .. } => {
                session += 1;
                pending.clear();
                kept_rows = superseded.to;
                in_leg = None;
                last_stop = None;
            }
            Event::Stop { kind, message, .. } => {
                if kind == "completed" {
                    return Err(ResumeError::Completed(message.clone()));
                }
                last_stop = Some(kind.clone());
            }
            Event::Session { .. } | Event::ScanClosed { .. } | Event::Indication { .. } => {}
        }
    }
    // The leg turns to its heading before it drives: the crawler is placed facing it, where
    // its edge is in view to re-localize against.
    if let Some(leg) = queue.get(k) {
        pose.heading = leg.travel.heading();
    }
    Ok(Resumption {
        from: ResumeFrom {
            queue,
            next: k,
            pose,
            done: (legs, scans, follow_ups),
            lines,
            gauges,
            agree,
        },
        session: session + 1,
        interrupted: in_leg,
        kept_rows,
        last_time_s,
        last_stop: last_stop.unwrap_or_else(|| "interrupted".into()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use planner_records::journal::{Entry, JOURNAL_FORMAT};

    fn plan() -> Plan {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../missions/receipt-2x1-steel.yaml");
        planner_plan::plan(&planner_mission::load(&path).unwrap())
    }

    fn read(events: Vec<Event>) -> Read {
        let mut all = vec![Event::Session {
            format: JOURNAL_FORMAT.into(),
            session: 1,
            mission_sha256: String::new(),
            plan_sha256: String::new(),
            started_utc: String::new(),
            recording: None,
        }];
        all.extend(events);
        Read {
            entries: all
                .into_iter()
                .enumerate()
                .map(|(i, event)| Entry {
                    seq: i as u64 + 1,
                    event,
                })
                .collect(),
            torn_bytes: 0,
            whole_len: 0,
        }
    }

    fn started(leg: usize) -> Event {
        Event::LegStarted {
            time_s: leg as f64,
            leg,
            kind: "scan".into(),
            line: None,
        }
    }

    fn gauge(gauge: usize, leg: usize) -> Event {
        Event::Gauge {
            time_s: 0.5,
            gauge,
            leg,
            thickness_mm: Some(12.0),
            row: 1,
        }
    }

    #[test]
    fn the_leg_under_way_is_driven_again_and_only_ended_legs_count() {
        let plan = plan();
        let rows = RowCounts {
            track: 40,
            scans: 12,
            gauges: 1,
        };
        let r = from_journal(
            &plan,
            &read(vec![
                started(1),
                gauge(1, 1),
                Event::LegEnded {
                    time_s: 1.5,
                    leg: 1,
                    line: None,
                    x_mm: 500.0,
                    y_mm: 250.0,
                    heading_deg: 0.4,
                    rows,
                },
                started(2),
                gauge(2, 2),
            ]),
            (0.03, 0.05),
        )
        .unwrap();
        assert_eq!((r.from.next, r.interrupted, r.session), (1, Some(2), 2));
        // Leg 2's gauge was taken on the pass to be driven again: not counted.
        assert_eq!(r.from.gauges, [0]);
        assert_eq!(r.kept_rows, rows);
        assert_eq!(r.last_stop, "interrupted");
        let leg2 = &plan.legs[1];
        assert_eq!((r.from.pose.x, r.from.pose.y), (0.5, 0.25));
        assert_eq!(r.from.pose.heading, leg2.travel.heading());
        assert_eq!(r.from.queue.len(), plan.legs.len());
    }

    #[test]
    fn another_runs_legs_or_a_completed_run_are_refused() {
        let plan = plan();
        let e = from_journal(&plan, &read(vec![started(3)]), (0.03, 0.05)).unwrap_err();
        assert_eq!(
            e,
            ResumeError::OtherRun {
                seq: 2,
                found: 3,
                expected: 1
            }
        );
        let done = Event::Stop {
            time_s: 9.0,
            kind: "completed".into(),
            message: "all legs driven".into(),
            leg: None,
            part: None,
        };
        assert!(matches!(
            from_journal(&plan, &read(vec![done]), (0.03, 0.05)),
            Err(ResumeError::Completed(_))
        ));
        let mut no_session = read(vec![]);
        no_session.entries.clear();
        assert_eq!(
            from_journal(&plan, &no_session, (0.03, 0.05)).unwrap_err(),
            ResumeError::NoSession
        );
    }
}
