//! What the report draws of a run: its estimated and true paths, where frames were refused,
//! the gauges taken and the samples with an indication. Taken from the run as it ends, or read
//! back from its folder's records (`track.csv`, `gauges.csv`, `scans.csv`) when `planner report`
//! writes a revision, so that both reports are drawn from the same figures.

use planner_exec::RunResult;
use planner_records::journal::current_rows;
use planner_records::rows::{GaugeRow, ScanRow, TrackRow};
use planner_records::{RecordError, RunFile, RunFolder, read_rows};
use planner_sdk::math::{Point2, Real};

/// A gauge taken.
#[derive(Debug, Clone, PartialEq)]
pub struct GaugeView {
    /// `G1`, `G2`, …
    pub id: String,
    /// Where it was planned, plate m.
    pub planned: Point2,
    /// Where the probe was (estimated), plate m.
    pub at: Point2,
    /// Thickness, m.
    pub thickness: Real,
    /// Run time, s.
    pub time_s: Real,
}

/// A scan sample with an echo.
#[derive(Debug, Clone, PartialEq)]
pub struct SeenView {
    /// Leg.
    pub leg: usize,
    /// Where the probe was (estimated), plate m.
    pub at: Point2,
    /// Echo depth, m.
    pub depth: Real,
    /// Echo amplitude, 0..1.
    pub amplitude: Real,
    /// Back-wall amplitude, 0..1.
    pub back_wall: Real,
}

/// What the report draws of a run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RunView {
    /// The estimated path, plate m.
    pub path: Vec<Point2>,
    /// The true path (simulation), plate m.
    pub true_path: Vec<Point2>,
    /// Where frames were refused (estimated pose), plate m.
    pub refused_at: Vec<Point2>,
    /// The gauges taken.
    pub gauges: Vec<GaugeView>,
    /// The samples with an echo.
    pub seen: Vec<SeenView>,
    /// Each resumption of the run, in order.
    pub resumptions: Vec<ResumedView>,
}

/// A resumption, as the journal recorded it.
#[derive(Debug, Clone, PartialEq)]
pub struct ResumedView {
    /// The session it began.
    pub session: u32,
    /// Mission time, s.
    pub time_s: Real,
    /// The leg driven again from its start, if the run was in one.
    pub leg: Option<usize>,
    /// Scan samples and gauges of that leg's first pass, superseded.
    pub superseded: (u64, u64),
    /// The path of that first pass (estimated), plate m: driven again, drawn apart.
    pub first_pass: Vec<Point2>,
}

fn p(x: Real, y: Real) -> Point2 {
    Point2::new(x / 1e3, y / 1e3)
}

impl RunView {
    /// From the run as it ends.
    pub fn of_run(plan: &planner_plan::plan::Plan, r: &RunResult) -> RunView {
        RunView {
            path: r.path.clone(),
            true_path: r.true_path.clone(),
            refused_at: r.refused_at.clone(),
            gauges: r
                .gauges
                .iter()
                .map(|g| {
                    let planned = &plan.layout.gauges[g.gauge];
                    GaugeView {
                        id: format!("G{}", g.gauge + 1),
                        planned: Point2::new(planned.x, planned.y),
                        at: g.at,
                        thickness: g.thickness,
                        time_s: g.time_s,
                    }
                })
                .collect(),
            seen: r
                .indications
                .iter()
                .map(|i| SeenView {
                    leg: i.leg,
                    at: i.at,
                    depth: i.depth,
                    amplitude: i.amplitude,
                    back_wall: i.back_wall,
                })
                .collect(),
            resumptions: Vec::new(),
        }
    }

    /// Read back from a run folder's records.
    pub fn read(folder: &RunFolder) -> Result<RunView, RecordError> {
        let mut v = RunView::default();
        // A run without a journal (from before it had one) was never resumed.
        let mut spans = Vec::new();
        if let Ok(read) = planner_records::journal::read(&folder.path(RunFile::Journal)) {
            for e in read.entries {
                if let planner_records::journal::Event::Resumed {
                    session,
                    time_s,
                    leg,
                    superseded: sp,
                    ..
                } = e.event
                {
                    spans.push(sp);
                    v.resumptions.push(ResumedView {
                        session,
                        time_s,
                        leg,
                        superseded: (sp.to.scans - sp.from.scans, sp.to.gauges - sp.from.gauges),
                        first_pass: Vec::new(),
                    });
                }
            }
        }
        for (line, t) in read_rows::<TrackRow>(&folder.path(RunFile::Track))? {
            let at = p(t.est_x_mm.get(), t.est_y_mm.get());
            v.path.push(at);
            if let (Some(x), Some(y)) = (t.true_x_mm, t.true_y_mm) {
                v.true_path.push(p(x.get(), y.get()));
            }
            if t.refused.is_some() {
                v.refused_at.push(at);
            }
            // A row's line is its number plus the header's.
            if let Some(k) = spans.iter().position(|s| s.holds(RunFile::Track, line - 1)) {
                v.resumptions[k].first_pass.push(at);
            }
        }
        // The path is all that was driven; what was measured, less a resumption's superseded
        // first pass of a leg.
        for (_, g) in current_rows::<GaugeRow>(folder, RunFile::Gauges)? {
            let Some(t) = g.thickness_mm else { continue };
            v.gauges.push(GaugeView {
                id: g.id.clone(),
                planned: p(g.planned_x_mm.get(), g.planned_y_mm.get()),
                at: p(g.x_mm.get(), g.y_mm.get()),
                thickness: t.get() / 1e3,
                time_s: g.time_s.get(),
            });
        }
        for (_, s) in current_rows::<ScanRow>(folder, RunFile::Scans)? {
            if let (Some(d), Some(a)) = (s.indication_depth_mm, s.indication_amplitude_percent) {
                v.seen.push(SeenView {
                    leg: s.leg,
                    at: p(s.x_mm.get(), s.y_mm.get()),
                    depth: d.get() / 1e3,
                    amplitude: a.get() / 100.0,
                    back_wall: s.back_wall_percent.get() / 100.0,
                });
            }
        }
        Ok(v)
    }
}
