//! The plan: the pattern's lines as legs in driving order, with the transits between them, the
//! gauges on each, coverage, timing, and everything that makes the plan infeasible.

use crate::coverage::{self, Coverage, Rect};
use crate::legs::{self, Flag, Geometry, Job, Variant};
use crate::pattern::{self, Axis, Layout, Zone};
use crate::sequence::{self, Leg, Tour};
use crate::transit::{self, Ring};
use planner_mission::model::Mission;
use planner_sdk::math::{Point2, Real};
use planner_sdk::{Guidance, LegDescription, LegKind, StopCondition, Travel};
use serde::Serialize;
use std::f64::consts::FRAC_PI_2;

/// A spot gauge taken on a leg.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GaugeStop {
    /// The gauge's id in the layout.
    pub gauge: usize,
    /// Along-track position of the crawler origin at the stop, m.
    pub along: Real,
}

/// One leg of the plan, in driving order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlannedLeg {
    /// Position in the sequence, from 1.
    pub number: usize,
    /// Scan, gauge or transit.
    pub kind: LegKind,
    /// The pattern line it scans, if any.
    pub line: Option<usize>,
    /// Body or edge band of that line.
    pub zone: Option<Zone>,
    /// Direction of travel.
    pub travel: Travel,
    /// How the crawler localizes.
    pub guidance: Guidance,
    /// How the leg ends.
    pub stop: StopCondition,
    /// Where the crawler origin starts, plate m.
    pub from: Point2,
    /// Where it stops, plate m.
    pub to: Point2,
    /// Pivot before the leg, degrees, positive counter-clockwise.
    pub turn_before_deg: Real,
    /// Expected duration at the set speed, including the pivot before and the gauge stops, s.
    pub duration: Real,
    /// Whether the probe records along the leg.
    pub probe_on: bool,
    /// Gauges taken on the leg, in driving order.
    pub gauges: Vec<GaugeStop>,
    /// Along-track interval of the line the probe covers, m.
    pub covered: Option<(Real, Real)>,
    /// Why it cannot be driven; empty when it can.
    pub flags: Vec<Flag>,
    /// A follow-up scan inserted during the run around an indication (A578 §7.3).
    pub follow_up: bool,
}

impl PlannedLeg {
    /// Length, m.
    pub fn length(&self) -> Real {
        (self.to - self.from).norm()
    }

    /// The leg as the plugins see it.
    pub fn description(&self) -> LegDescription {
        LegDescription {
            number: self.number,
            kind: self.kind,
            travel: self.travel,
            guidance: self.guidance,
            stop: self.stop,
            start: transit::along(self.travel, self.from),
            end: transit::along(self.travel, self.to),
            cross: transit::cross(self.travel, self.from),
            probe_on: self.probe_on,
            gauge_stops: self.gauges.iter().map(|g| g.along).collect(),
        }
    }
}

/// What sequencing saved against the pattern's own order.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SequenceSummary {
    /// Transit time of the baseline order, s.
    pub baseline_transit_s: Real,
    /// Transit time of the chosen order, s.
    pub optimized_transit_s: Real,
}

/// Totals over the plan.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Totals {
    /// Scan legs.
    pub scan_legs: usize,
    /// Gauge-only legs.
    pub gauge_legs: usize,
    /// Transit legs.
    pub transit_legs: usize,
    /// Length of the scan legs, m.
    pub scan_length: Real,
    /// Length of everything else, m.
    pub transit_length: Real,
    /// Pivot turns.
    pub turns: usize,
    /// Gauges taken.
    pub gauges: usize,
    /// Expected duration, s.
    pub duration: Real,
}

/// A problem with the plan as a whole.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "problem", rename_all = "kebab-case")]
pub enum Problem {
    /// Coverage below the mission's minimum.
    CoverageBelowMinimum {
        /// Achieved, percent.
        achieved_percent: Real,
        /// Required, percent.
        required_percent: Real,
    },
    /// Gauges no leg can take.
    UnreachableGauges {
        /// Their labels (`G1` is the first gauge).
        gauges: Vec<String>,
    },
    /// Legs that cannot be driven.
    InfeasibleLegs {
        /// Their numbers.
        legs: Vec<usize>,
    },
}

impl Problem {
    /// A sentence for people.
    pub fn message(&self) -> String {
        match self {
            Problem::CoverageBelowMinimum {
                achieved_percent,
                required_percent,
            } => format!(
                "coverage {achieved_percent:.1} % is below the required {required_percent:.1} %"
            ),
            Problem::UnreachableGauges { gauges } => format!(
                "{} gauge(s) cannot be reached by any leg: {}",
                gauges.len(),
                list(gauges.iter().cloned())
            ),
            Problem::InfeasibleLegs { legs } => {
                format!(
                    "{} leg(s) cannot be driven: {}",
                    legs.len(),
                    list(legs.iter().map(|l| l.to_string()))
                )
            }
        }
    }
}

fn list(items: impl Iterator<Item = String>) -> String {
    let v: Vec<String> = items.collect();
    if v.len() > 12 {
        format!("{} … ({} more)", v[..12].join(", "), v.len() - 12)
    } else {
        v.join(", ")
    }
}

/// The plan for a mission.
#[derive(Debug, Clone, Serialize)]
pub struct Plan {
    /// The resolved mission.
    pub mission: Mission,
    /// What the camera geometry allows.
    pub geometry: Geometry,
    /// The pattern's lines and gauges.
    pub layout: Layout,
    /// The legs in driving order.
    pub legs: Vec<PlannedLeg>,
    /// Coverage by the scan legs that can be driven.
    pub coverage: Coverage,
    /// Coverage the pattern's lines would give if scanned end to end.
    pub pattern_coverage: Coverage,
    /// Sequencing figures.
    pub sequence: SequenceSummary,
    /// Totals.
    pub totals: Totals,
    /// What makes the plan infeasible; empty when it is not.
    pub problems: Vec<Problem>,
}

impl Plan {
    /// True when every leg can be driven, every gauge reached and the coverage is met.
    pub fn feasible(&self) -> bool {
        self.problems.is_empty()
    }

    /// The problems in one line, for messages.
    pub fn problem_summary(&self) -> String {
        self.problems
            .iter()
            .map(|p| p.message())
            .collect::<Vec<_>>()
            .join("; ")
    }
}

/// Time to pivot a quarter turn and settle, s.
fn quarter_turn_time(m: &Mission) -> Real {
    FRAC_PI_2 * (m.crawler.track_width / 2.0) / m.control.set_speed + m.control.turn_settle
}

/// Plans a mission.
pub fn plan(m: &Mission) -> Plan {
    let g = Geometry::of(m);
    let layout = pattern::lay_out(m);
    let jobs = legs::jobs(m, &g, &layout);
    let (legs, seq) = sequence_legs(
        m,
        &g,
        &layout,
        &jobs,
        (m.start.pose.point(), m.start.travel),
    );
    let strips = strips(m, &legs, &layout);
    let band = m.pattern.edge_band;
    let coverage = coverage::measure(&strips, m.plate.length, m.plate.width, band);
    let nominal = strips_of_lines(m, &layout);
    let pattern_coverage = coverage::measure(&nominal, m.plate.length, m.plate.width, band);
    let mut problems = Vec::new();
    let bad: Vec<usize> = legs
        .iter()
        .filter(|l| !l.flags.is_empty())
        .map(|l| l.number)
        .collect();
    if !bad.is_empty() {
        problems.push(Problem::InfeasibleLegs { legs: bad });
    }
    let mut reached = vec![false; layout.gauges.len()];
    for leg in &legs {
        for s in &leg.gauges {
            reached[s.gauge] = true;
        }
    }
    let unreachable: Vec<String> = (0..reached.len())
        .filter(|i| !reached[*i])
        .map(|i| format!("G{}", i + 1))
        .collect();
    if !unreachable.is_empty() {
        problems.push(Problem::UnreachableGauges {
            gauges: unreachable,
        });
    }
    if let Some(min) = m.pattern.min_coverage
        && coverage.plate < min - 1e-12
    {
        problems.push(Problem::CoverageBelowMinimum {
            achieved_percent: coverage.plate * 100.0,
            required_percent: min * 100.0,
        });
    }
    let totals = totals(&legs);
    Plan {
        mission: m.clone(),
        geometry: g,
        layout,
        legs,
        coverage,
        pattern_coverage,
        sequence: SequenceSummary {
            baseline_transit_s: seq.baseline.cost,
            optimized_transit_s: seq.optimized.cost,
        },
        totals,
        problems,
    }
}

/// Orders `jobs` from `start` (a position and the direction the crawler faces) and builds
/// their legs with the transits between them.
fn sequence_legs(
    m: &Mission,
    g: &Geometry,
    layout: &Layout,
    jobs: &[Job],
    start: (Point2, Travel),
) -> (Vec<PlannedLeg>, sequence::Sequencing) {
    let ring = Ring::new(m.plate.length, m.plate.width, g.ring);
    let speed = m.control.set_speed;
    let quarter = quarter_turn_time(m);
    let end_of = |from: Option<(usize, usize)>| match from {
        None => start,
        Some((j, v)) => (jobs[j].variants[v].exit(), jobs[j].variants[v].travel),
    };
    let walk = |from: Option<(usize, usize)>, to: (usize, usize)| {
        let (p, t) = end_of(from);
        let q = &jobs[to.0].variants[to.1];
        transit::walk(&ring, p, t, q.entry(), q.travel, quarter * speed)
    };
    let cost = |from: Option<(usize, usize)>, to: (usize, usize)| {
        let w = walk(from, to);
        w.length / speed + w.quarter_turns as Real * quarter
    };
    let counts: Vec<usize> = jobs.iter().map(|j| j.variants.len()).collect();
    let seq = sequence::sequence(&counts, &cost);
    let legs = build_legs(m, g, layout, jobs, &seq.optimized, &walk, start.1);
    (legs, seq)
}

/// Where a run of flagged samples on a scan line began and ended, plate m: what a follow-up
/// scan is laid around.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Flagged {
    /// First flagged sample.
    pub from: Point2,
    /// Last flagged sample.
    pub to: Point2,
}

/// Side of the square a follow-up rasters around `f`, m: with an A435 grid the grid squares
/// next to it (two spacings), otherwise [`raster_side`].
pub fn follow_up_side(m: &planner_mission::model::Mission, f: &Flagged) -> Real {
    match &m.pattern.pattern {
        planner_mission::model::Pattern::AstmA435Grid { spacing, .. } => 2.0 * spacing,
        _ => raster_side((f.to - f.from).norm(), m.probe.footprint_width),
    }
}

/// Side of the square rastered around a flagged run `run` m long, with strips `strip` m wide:
/// the run (which already reaches past the flaw by the beam's tails) plus half a strip each
/// side, at least three strips (so that a flaw wider across than along is still bounded) and
/// at most 600 mm.
pub fn raster_side(run: Real, strip: Real) -> Real {
    (run + strip).clamp(3.0 * strip, 0.6)
}

/// Follow-up scans that size indications found during a run across the lines (ASTM A578 §7.3
/// asks for the extent; EN 10160 evaluates areas, which one line cannot give), driven right
/// after the leg that found them (the rest of the mission is re-planned with [`replan_rest`]):
/// a square of [`follow_up_side`] centred on each flagged run, rastered by lines along X at the
/// probe's follow-up index, driven ring to ring with the probe recording inside the square.
/// Legs are numbered from `first`, sequenced from where the crawler is (`from`).
pub fn follow_up(
    plan: &Plan,
    at: &[Flagged],
    from: (Point2, Travel),
    first: usize,
) -> Vec<PlannedLeg> {
    let m = &plan.mission;
    let half = m.probe.footprint_width / 2.0;
    let index = m.probe.follow_up_index;
    let mut lines = Vec::new();
    for f in at {
        let side = follow_up_side(m, f);
        let p = Point2::from((f.from.coords + f.to.coords) / 2.0);
        let (x0, x1) = (
            (p.x - side / 2.0).max(half),
            (p.x + side / 2.0).min(m.plate.length - half),
        );
        let (y0, y1) = (
            (p.y - side / 2.0).max(half),
            (p.y + side / 2.0).min(m.plate.width - half),
        );
        let mut y = y0;
        while y <= y1 + 1e-9 {
            lines.push(pattern::ScanLine {
                id: lines.len(),
                axis: Axis::X,
                position: y,
                from: x0,
                to: x1,
                zone: Zone::Body,
            });
            y += index;
        }
    }
    let layout = Layout {
        lines,
        gauges: Vec::new(),
    };
    let g = plan.geometry;
    let jobs = legs::jobs(m, &g, &layout);
    let (mut legs, _) = sequence_legs(m, &g, &layout, &jobs, from);
    // Lines a crawler cannot drive are left out: the follow-up is best effort around the flaw.
    legs.retain(|l| l.flags.is_empty());
    for (k, l) in legs.iter_mut().enumerate() {
        l.number = first + k;
        l.follow_up = true;
        l.line = None;
    }
    legs
}

/// The rest of a plan after a detour: the scan lines not yet driven (`done` holds the lines
/// driven) and the gauges not yet taken, sequenced afresh from where the crawler is and
/// numbered from `first`.
pub fn replan_rest(
    plan: &Plan,
    done_lines: &[usize],
    taken: &[usize],
    from: (Point2, Travel),
    first: usize,
) -> Vec<PlannedLeg> {
    let m = &plan.mission;
    let g = plan.geometry;
    let jobs: Vec<Job> = legs::jobs(m, &g, &plan.layout)
        .into_iter()
        .filter(|j| match j.kind {
            LegKind::Scan => !done_lines.contains(&j.line.id),
            _ => j.gauges.iter().any(|id| !taken.contains(id)),
        })
        .collect();
    let (mut legs, _) = sequence_legs(m, &g, &plan.layout, &jobs, from);
    for (k, l) in legs.iter_mut().enumerate() {
        l.number = first + k;
        l.gauges.retain(|s| !taken.contains(&s.gauge));
    }
    legs
}

fn build_legs(
    m: &Mission,
    g: &Geometry,
    layout: &Layout,
    jobs: &[Job],
    tour: &Tour,
    walk: &dyn Fn(Option<Leg>, Leg) -> transit::Walk,
    start_heading: Travel,
) -> Vec<PlannedLeg> {
    let speed = m.control.set_speed;
    let mut out: Vec<PlannedLeg> = Vec::new();
    let mut heading = start_heading;
    let mut prev = None;
    let push = |out: &mut Vec<PlannedLeg>, mut leg: PlannedLeg, heading: &mut Travel| {
        let turn = turn_deg(*heading, leg.travel);
        let pivot = turn.abs().to_radians() * (m.crawler.track_width / 2.0) / speed;
        let settle = if turn != 0.0 {
            m.control.turn_settle
        } else {
            0.0
        };
        leg.turn_before_deg = turn;
        leg.duration =
            leg.length() / speed + pivot + settle + leg.gauges.len() as Real * m.probe.gauge_dwell;
        leg.number = out.len() + 1;
        *heading = leg.travel;
        out.push(leg);
    };
    for &(j, v) in &tour.order {
        for run in walk(prev, (j, v)).runs() {
            let extent = m.plate.extent_along(run.travel);
            let behind = extent - transit::to_edge_ahead(run.travel, run.from, extent);
            let (guidance, flag) = legs::guidance(
                m,
                g,
                run.travel,
                transit::cross(run.travel, run.from),
                run.length(),
                behind,
            );
            let left = transit::to_edge_ahead(run.travel, run.to, extent);
            let stop = if left <= g.furthest_ahead {
                StopCondition::EdgeAhead {
                    edge: run.travel.edge_ahead(),
                    distance: left,
                }
            } else {
                StopCondition::Odometry {
                    distance: run.length(),
                }
            };
            let leg = PlannedLeg {
                number: 0,
                kind: LegKind::Transit,
                line: None,
                zone: None,
                travel: run.travel,
                guidance,
                stop,
                from: run.from,
                to: run.to,
                turn_before_deg: 0.0,
                duration: 0.0,
                probe_on: false,
                gauges: Vec::new(),
                covered: None,
                flags: flag.into_iter().collect(),
                follow_up: false,
            };
            push(&mut out, leg, &mut heading);
        }
        let job = &jobs[j];
        let var = &job.variants[v];
        let leg = PlannedLeg {
            number: 0,
            kind: job.kind,
            line: (job.kind == LegKind::Scan).then_some(job.line.id),
            zone: (job.kind == LegKind::Scan).then_some(job.line.zone),
            travel: var.travel,
            guidance: var.guidance,
            stop: var.stop,
            from: var.entry(),
            to: var.exit(),
            turn_before_deg: 0.0,
            duration: 0.0,
            probe_on: job.kind == LegKind::Scan,
            gauges: gauge_stops(m, layout, job, var),
            covered: (job.kind == LegKind::Scan && var.covered.1 > var.covered.0)
                .then_some(var.covered),
            flags: var.flags.clone(),
            follow_up: false,
        };
        push(&mut out, leg, &mut heading);
        prev = Some((j, v));
    }
    out
}

/// The gauges of `job` the variant passes, with the crawler position for each, in driving order.
fn gauge_stops(m: &Mission, layout: &Layout, job: &Job, var: &Variant) -> Vec<GaugeStop> {
    let (lo, hi) = (var.start.min(var.end), var.start.max(var.end));
    let mut stops: Vec<GaugeStop> = job
        .gauges
        .iter()
        .filter_map(|&id| {
            let g = &layout.gauges[id];
            let probe_along = if job.line.axis == Axis::X { g.x } else { g.y };
            let along = var.crawler_at(probe_along, m.probe.x);
            (along >= lo - 1e-9 && along <= hi + 1e-9).then_some(GaugeStop { gauge: id, along })
        })
        .collect();
    let dir = legs::direction(var.travel);
    stops.sort_by(|a, b| (dir * a.along).total_cmp(&(dir * b.along)));
    stops
}

fn turn_deg(from: Travel, to: Travel) -> Real {
    let mut d = (to.heading() - from.heading()).to_degrees();
    while d > 180.0 + 1e-9 {
        d -= 360.0;
    }
    while d <= -180.0 + 1e-9 {
        d += 360.0;
    }
    d.round()
}

/// The strips the drivable scan legs cover, m.
fn strips(m: &Mission, legs: &[PlannedLeg], layout: &Layout) -> Vec<Rect> {
    let half = m.probe.footprint_width / 2.0;
    legs.iter()
        .filter(|l| l.kind == LegKind::Scan && l.flags.is_empty())
        .filter_map(|l| {
            let (a, b) = l.covered?;
            let line = &layout.lines[l.line?];
            Some(strip(line.axis, line.position, a, b, half))
        })
        .collect()
}

/// The strips of the pattern's lines scanned end to end, m.
fn strips_of_lines(m: &Mission, layout: &Layout) -> Vec<Rect> {
    let half = m.probe.footprint_width / 2.0;
    layout
        .lines
        .iter()
        .map(|l| strip(l.axis, l.position, l.from, l.to, half))
        .collect()
}

fn strip(axis: Axis, position: Real, a: Real, b: Real, half: Real) -> Rect {
    match axis {
        Axis::X => Rect {
            x0: a,
            x1: b,
            y0: position - half,
            y1: position + half,
        },
        Axis::Y => Rect {
            x0: position - half,
            x1: position + half,
            y0: a,
            y1: b,
        },
    }
}

fn totals(legs: &[PlannedLeg]) -> Totals {
    let count = |k| legs.iter().filter(|l| l.kind == k).count();
    // An empty sum of floats is -0.0; a plan without scans has scanned 0 m.
    let sum = |i: &mut dyn Iterator<Item = Real>| i.fold(0.0, |a, b| a + b);
    Totals {
        scan_legs: count(LegKind::Scan),
        gauge_legs: count(LegKind::Gauge),
        transit_legs: count(LegKind::Transit),
        scan_length: sum(&mut legs
            .iter()
            .filter(|l| l.kind == LegKind::Scan)
            .map(|l| l.length())),
        transit_length: sum(&mut legs
            .iter()
            .filter(|l| l.kind != LegKind::Scan)
            .map(|l| l.length())),
        turns: legs.iter().filter(|l| l.turn_before_deg != 0.0).count(),
        gauges: legs.iter().map(|l| l.gauges.len()).sum(),
        duration: legs.iter().map(|l| l.duration).sum(),
    }
}
