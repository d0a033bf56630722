//! The run's report for people (`report.html`, self-contained with an inline SVG map) and for
//! machines (`summary.json`, whose `truth` names other tools read).

use super::svg::{DRAW_WIDTH, Frame, MARGIN, esc};
use crate::view::RunView;
use planner_exec::RunResult;
use planner_plan::plan::Plan;
use planner_records::summary::{
    ErrorFigures, FollowUps, SUMMARY_FORMAT, Summary, SummaryCoverage, SummaryFrames,
    SummaryGauges, SummaryStop, SummaryTruth, SummaryVerdict,
};
use planner_results::Evaluation;
use planner_sdk::LegKind;
use planner_sdk::math::{Point2, Real};
use serde_json::Value;
use std::fmt::Write;

fn figures(f: &planner_exec::stats::Figures) -> ErrorFigures {
    let r = |v: f64| (v * 1000.0).round() / 1000.0;
    ErrorFigures {
        n: f.n,
        mean: r(f.mean),
        mean_abs: r(f.mean_abs),
        sd: r(f.sd),
        rmse: r(f.rmse),
        max_abs: r(f.max_abs),
    }
}

/// `summary.json`.
/// `summary.json`'s gauges: readings `th_mm` taken of `planned`.
pub fn gauge_figures(th_mm: &[f64], planned: usize) -> SummaryGauges {
    let (min, max) = th_mm
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    let mean = th_mm.iter().sum::<f64>() / th_mm.len().max(1) as f64;
    let r3 = |v: f64| (v * 1000.0).round() / 1000.0;
    let some = !th_mm.is_empty();
    SummaryGauges {
        taken: th_mm.len(),
        planned,
        min_thickness_mm: some.then(|| r3(min)),
        mean_thickness_mm: some.then(|| r3(mean)),
        max_thickness_mm: some.then(|| r3(max)),
    }
}

pub fn summary(plan: &Plan, run: &RunResult, e: &Evaluation, started_utc: &str) -> Summary {
    let m = &plan.mission;
    let th: Vec<f64> = run.gauges.iter().map(|g| g.thickness * 1e3).collect();
    let r1 = |v: f64| (v * 10.0).round() / 10.0;
    let r3 = |v: f64| (v * 1000.0).round() / 1000.0;
    Summary {
        format: SUMMARY_FORMAT.into(),
        mission: m.name.clone(),
        plate_id: m.plate.id.clone(),
        started_utc: started_utc.into(),
        completed: run.stop.kind == planner_exec::StopKind::Completed,
        stop: SummaryStop {
            kind: run.stop.kind.as_str().into(),
            message: run.stop.message.clone(),
            leg: run.stop.leg,
            time_s: r1(run.stop.time_s),
            // As the part serialises everywhere else (`frame-source`), not in words.
            part: run.stop.part.map(|p| p.key().into()),
        },
        legs_done: run.legs_done,
        legs_total: run.legs_total,
        scan_legs_done: run.scan_legs_done,
        scan_legs_total: plan.totals.scan_legs,
        follow_up_legs: FollowUps {
            inserted: run.follow_up_legs.len(),
            driven: run.follow_up_done,
        },
        coverage: SummaryCoverage {
            planned_percent: r3(plan.coverage.plate * 100.0),
            achieved_percent: r3(e.coverage.plate * 100.0),
        },
        gauges: gauge_figures(&th, plan.layout.gauges.len()),
        indications: e.indications.len(),
        indication_samples: Some(run.indications.len()),
        verdict: Some(SummaryVerdict {
            status: e.verdict.status.name().into(),
            reasons: e.verdict.reasons.clone(),
        }),
        frames: SummaryFrames {
            localized: run.frames - run.refused_frames,
            refused: run.refused_frames,
            total: Some(run.frames),
        },
        run_time_s: r1(run.run_time_s),
        wall_time_s: r3(run.wall_time_s),
        waited_s: r1(run.waited_s),
        speed_up: r1(run.run_time_s / run.wall_time_s.max(1e-9)),
        truth: run.truth.map(|t| SummaryTruth {
            cross_track_error_mm: figures(&t.cross_track_error_mm),
            edge_estimate_error_mm: figures(&t.edge_estimate_error_mm),
            skew_error_deg: figures(&t.skew_error_deg),
            min_clearance_mm: r1(t.min_clearance_mm),
            left_plate: t.min_clearance_mm < 0.0,
        }),
    }
}

/// A figure as `summary.json` writes it (`0.0`, not `0`), for the report beside it.
fn num(v: f64) -> String {
    Value::from(v).to_string()
}

/// Blue (thin) to red (thick) for a thickness within `lo..hi`.
fn colour(v: Real, lo: Real, hi: Real) -> String {
    let t = if hi > lo {
        ((v - lo) / (hi - lo)).clamp(0.0, 1.0)
    } else {
        0.5
    };
    let (r, g, b) = (
        40.0 + 215.0 * t,
        120.0 + 60.0 * (1.0 - (2.0 * t - 1.0).abs()),
        255.0 - 215.0 * t,
    );
    format!("rgb({:.0},{:.0},{:.0})", r, g, b)
}

fn polyline(s: &mut String, f: &Frame, pts: &[Point2], colour: &str, width: f64, dash: &str) {
    if pts.len() < 2 {
        return;
    }
    let mut d = String::with_capacity(pts.len() * 14);
    // Thin the path to a point per ~2 px so that long runs stay small.
    let mut last: Option<(f64, f64)> = None;
    for p in pts {
        let (x, y) = f.p(*p);
        if last.is_some_and(|(a, b)| (a - x).abs() + (b - y).abs() < 2.0) {
            continue;
        }
        let _ = write!(
            d,
            "{}{x:.1},{y:.1}",
            if last.is_none() { "M" } else { " L" }
        );
        last = Some((x, y));
    }
    let _ = writeln!(
        s,
        r#"<path d="{d}" fill="none" stroke="{colour}" stroke-width="{width}" stroke-dasharray="{dash}"/>"#
    );
}

/// The banner of a revision's report: which evaluation this is, of which inspection.
pub fn revision_html(
    number: usize,
    evaluated_utc: &str,
    inspected_utc: &str,
    required: &str,
) -> String {
    format!(
        "<h2>Evaluation revision {number}</h2><p>Re-evaluation of the run's records against {} on {}; the inspection itself is of {} (revision 1, the run's own evaluation, is in the run folder and unchanged).</p>",
        esc(required),
        esc(evaluated_utc),
        esc(inspected_utc)
    )
}

/// The run's section of `report.html`: how it ended, legs, coverage, frames, the map of the
/// plate with the paths, the gauges and the samples with an echo.
pub fn run_html(plan: &Plan, run: &RunView, summary: &Summary) -> String {
    let m = &plan.mission;
    let (l, w) = (m.plate.length, m.plate.width);
    let f = Frame {
        scale: DRAW_WIDTH / l,
        width_m: w,
    };
    let (wpx, hpx) = (DRAW_WIDTH + 2.0 * MARGIN, w * f.scale + 2.0 * MARGIN + 60.0);
    let mut svg = String::new();
    let _ = writeln!(
        svg,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{wpx:.0}\" height=\"{hpx:.0}\" viewBox=\"0 0 {wpx:.0} {hpx:.0}\" font-family=\"sans-serif\" font-size=\"12\">\
         <rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"#eceff1\" stroke=\"#263238\" stroke-width=\"2\"/>",
        f.x(0.0),
        f.y(w),
        l * f.scale,
        w * f.scale
    );
    for leg in &plan.legs {
        let colour = if leg.kind == LegKind::Transit {
            "#b0bec5"
        } else {
            "#90caf9"
        };
        polyline(&mut svg, &f, &[leg.from, leg.to], colour, 4.0, "");
    }
    // A leg's first pass, driven again after an interruption: wide and pale under the paths,
    // so the second pass reads as the one that counts.
    for r in &run.resumptions {
        polyline(&mut svg, &f, &r.first_pass, "#ffcc80", 5.0, "");
    }
    polyline(&mut svg, &f, &run.true_path, "#2e7d32", 1.6, "");
    polyline(&mut svg, &f, &run.path, "#0d47a1", 1.2, "4 2");
    for p in &run.refused_at {
        let (x, y) = f.p(*p);
        let _ = writeln!(
            svg,
            r##"<circle cx="{x:.1}" cy="{y:.1}" r="2" fill="#ff9800"/>"##
        );
    }
    let th: Vec<f64> = run.gauges.iter().map(|g| g.thickness).collect();
    let (lo, hi) = th
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    for g in &run.gauges {
        let (x, y) = f.p(g.at);
        let _ = writeln!(
            svg,
            r##"<rect x="{:.1}" y="{:.1}" width="10" height="10" fill="{}" stroke="#263238"><title>G{}: {:.3} mm</title></rect>"##,
            x - 5.0,
            y - 5.0,
            colour(g.thickness, lo, hi),
            g.id,
            g.thickness * 1e3
        );
    }
    for i in &run.seen {
        let (x, y) = f.p(i.at);
        let _ = writeln!(
            svg,
            r##"<circle cx="{x:.1}" cy="{y:.1}" r="4" fill="none" stroke="#d32f2f" stroke-width="1.5"><title>indication at {:.1} mm depth</title></circle>"##,
            i.depth * 1e3
        );
    }
    super::svg::decor(&mut svg, &f, &m.plate);
    let ly = f.y(0.0) + 34.0;
    let _ = writeln!(
        svg,
        "<g font-size=\"12\"><rect x=\"{MARGIN}\" y=\"{:.0}\" width=\"14\" height=\"4\" fill=\"#2e7d32\"/><text x=\"{:.0}\" y=\"{ly:.0}\">true path (simulation)</text>\
         <rect x=\"{:.0}\" y=\"{:.0}\" width=\"14\" height=\"4\" fill=\"#0d47a1\"/><text x=\"{:.0}\" y=\"{ly:.0}\">estimated path</text>\
         <rect x=\"{:.0}\" y=\"{:.0}\" width=\"14\" height=\"6\" fill=\"#90caf9\"/><text x=\"{:.0}\" y=\"{ly:.0}\">planned legs</text>\
         <circle cx=\"{:.0}\" cy=\"{:.0}\" r=\"3\" fill=\"#ff9800\"/><text x=\"{:.0}\" y=\"{ly:.0}\">refused frame</text>\
         <circle cx=\"{:.0}\" cy=\"{:.0}\" r=\"4\" fill=\"none\" stroke=\"#d32f2f\"/><text x=\"{:.0}\" y=\"{ly:.0}\">indication</text>\
         <text x=\"{:.0}\" y=\"{ly:.0}\">gauges: blue thin … red thick</text></g>",
        ly - 5.0,
        MARGIN + 20.0,
        MARGIN + 180.0,
        ly - 5.0,
        MARGIN + 200.0,
        MARGIN + 330.0,
        ly - 6.0,
        MARGIN + 350.0,
        MARGIN + 460.0,
        ly - 4.0,
        MARGIN + 470.0,
        MARGIN + 580.0,
        ly - 4.0,
        MARGIN + 590.0,
        MARGIN + 690.0
    );
    if run.resumptions.iter().any(|r| r.first_pass.len() > 1) {
        let _ = writeln!(
            svg,
            "<g font-size=\"12\"><rect x=\"{MARGIN}\" y=\"{:.0}\" width=\"14\" height=\"6\" fill=\"#ffcc80\"/><text x=\"{:.0}\" y=\"{:.0}\">first pass of a leg driven again after an interruption (superseded)</text></g>",
            ly + 12.0,
            MARGIN + 20.0,
            ly + 18.0
        );
    }
    // Thickness colour scale: the ramp the gauges are drawn with, labelled with the readings'
    // range.
    if lo.is_finite() && hi.is_finite() {
        let (sx, sy) = (MARGIN + 800.0, ly + 14.0);
        for k in 0..20 {
            let v = lo + (hi - lo) * k as f64 / 19.0;
            let _ = write!(
                svg,
                "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"8\" height=\"10\" fill=\"{}\"/>",
                sx + 8.0 * k as f64,
                sy - 10.0,
                colour(v, lo, hi)
            );
        }
        let _ = writeln!(
            svg,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{:.3} mm</text><text x=\"{:.1}\" y=\"{:.1}\">{:.3} mm</text>",
            sx - 4.0,
            sy,
            lo * 1e3,
            sx + 164.0,
            sy,
            hi * 1e3
        );
    }
    svg.push_str("</svg>");
    // People read positions from the plate's marked datum corner.
    let datum = |p: Point2| m.plate.from_datum(p.x, p.y);
    let mut rows = String::new();
    for g in &run.gauges {
        let (planned, at) = (datum(g.planned), datum(g.at));
        let _ = writeln!(
            rows,
            "<tr><td>{}</td><td>{:.1}</td><td>{:.1}</td><td>{:.1}</td><td>{:.1}</td><td>{:.3}</td><td>{:.1}</td></tr>",
            esc(&g.id),
            planned.0 * 1e3,
            planned.1 * 1e3,
            at.0 * 1e3,
            at.1 * 1e3,
            g.thickness * 1e3,
            g.time_s
        );
    }
    let mut ind = String::new();
    for i in &run.seen {
        let at = datum(i.at);
        let _ = writeln!(
            ind,
            "<tr><td>{}</td><td>{:.1}</td><td>{:.1}</td><td>{:.2}</td><td>{:.0}</td><td>{:.0}</td></tr>",
            i.leg,
            at.0 * 1e3,
            at.1 * 1e3,
            i.depth * 1e3,
            i.amplitude * 100.0,
            i.back_wall * 100.0
        );
    }
    let truth = match &summary.truth {
        Some(t) => format!(
            "<tr><th>Cross-track error (true − target)</th><td>mean {:.2} mm ± {:.2} mm (sd), mean |e| {:.2} mm, max {:.2} mm</td></tr>\
             <tr><th>Edge estimate error</th><td>RMSE {:.2} mm</td></tr><tr><th>Skew estimate error</th><td>RMSE {:.3}°</td></tr>\
             <tr><th>Least clearance to an edge (true)</th><td>{:.0} mm</td></tr>",
            t.cross_track_error_mm.mean,
            t.cross_track_error_mm.sd,
            t.cross_track_error_mm.mean_abs,
            t.cross_track_error_mm.max_abs,
            t.edge_estimate_error_mm.rmse,
            t.skew_error_deg.rmse,
            t.min_clearance_mm
        ),
        None => String::new(),
    };
    let mut resumed = String::new();
    for r in &run.resumptions {
        let _ = write!(
            resumed,
            "<li>session {} from {:.1} s: {}</li>",
            r.session,
            r.time_s,
            match r.leg {
                Some(leg) => format!(
                    "leg {leg} driven again from its start; its first pass ({} scan samples, {} gauges) kept in the records and superseded",
                    r.superseded.0, r.superseded.1
                ),
                None => "resumed between legs; nothing superseded".into(),
            }
        );
    }
    if !resumed.is_empty() {
        resumed = format!(
            "<p class=\"stop\" style=\"background:#fff3e0\"><b>Interrupted and resumed</b> ({} time(s)):</p><ul>{resumed}</ul>",
            run.resumptions.len()
        );
    }
    let s = summary;
    format!(
        "<h2>The run</h2><p class=\"stop\" style=\"background:{stop_bg}\"><b>{stop_kind}</b>: {stop_msg}</p>{resumed}\
         <table><tr><th>Plate</th><td>{plate} — {l:.0} × {w:.0} × {t} mm {material}{grade}{heat}</td></tr>\
         <tr><th>Pattern</th><td>{preset}</td></tr>\
         <tr><th>Legs</th><td>{done} of {total} driven ({scans} of {scan_total} scan legs)</td></tr>\
         <tr><th>Coverage</th><td>{cov_a} % achieved of {cov_p} % planned</td></tr>\
         <tr><th>Gauges</th><td>{g_taken} of {g_planned} taken</td></tr>\
         <tr><th>Indications</th><td>{n_ind} ({n_samples} scan samples with an echo or a loss of back wall)</td></tr>\
         <tr><th>Follow-up scans (A578 §7.3)</th><td>{fu_done} of {fu} legs driven around indications</td></tr>\
         <tr><th>Frames</th><td>{frames} localized + {refused} refused = {total_frames}</td></tr>\
         <tr><th>Run time</th><td>{run_t} s ({speed}× real time)</td></tr>{truth}</table>\
         {svg}<h2>Gauges</h2><table><tr><th>id</th><th>planned X mm</th><th>planned Y mm</th><th>X mm</th><th>Y mm</th><th>thickness mm</th><th>time s</th></tr>{rows}</table>\
         <h2>Scan samples with an echo</h2><table><tr><th>leg</th><th>X mm</th><th>Y mm</th><th>depth mm</th><th>amplitude %</th><th>back wall %</th></tr>{ind}</table>",
        stop_bg = if summary.completed {
            "#c8e6c9"
        } else {
            "#ffcdd2"
        },
        stop_kind = esc(&summary.stop.kind),
        stop_msg = esc(&summary.stop.message),
        plate = esc(&m.plate.id),
        l = l * 1e3,
        w = w * 1e3,
        t = m.plate.thickness * 1e3,
        material = m.plate.material.name(),
        grade = m
            .plate
            .grade
            .as_deref()
            .map(|g| format!(", {}", esc(g)))
            .unwrap_or_default(),
        heat = m
            .plate
            .heat_number
            .as_deref()
            .map(|h| format!(", heat {}", esc(h)))
            .unwrap_or_default(),
        preset = m.pattern.pattern.preset().name(),
        done = s.legs_done,
        total = s.legs_total,
        scans = s.scan_legs_done,
        scan_total = plan.totals.scan_legs,
        cov_a = num(s.coverage.achieved_percent),
        cov_p = num(s.coverage.planned_percent),
        g_taken = s.gauges.taken,
        g_planned = plan.layout.gauges.len(),
        n_ind = s.indications,
        n_samples = run.seen.len(),
        fu = s.follow_up_legs.inserted,
        fu_done = s.follow_up_legs.driven,
        frames = s.frames.localized,
        refused = s.frames.refused,
        total_frames = s.frames.localized + s.frames.refused,
        run_t = num(s.run_time_s),
        speed = num(s.speed_up),
    )
}

/// The background a verdict is shown on: green meets, red does not meet, amber not evaluated.
pub(crate) fn verdict_colour(status: planner_results::Status) -> &'static str {
    match status {
        planner_results::Status::Meets => "#c8e6c9",
        planner_results::Status::DoesNotMeet => "#ffcdd2",
        planner_results::Status::NotEvaluated => "#ffe0b2",
    }
}

/// The evaluation's section of `report.html`: verdict, rules applied with their confidence,
/// classes met, and the sized indications.
pub fn evaluation_html(plan: &Plan, e: &planner_results::Evaluation) -> String {
    let mut s = String::new();
    let bg = verdict_colour(e.verdict.status);
    let _ = write!(
        s,
        "<h2>Evaluation against {}</h2><p class=\"stop\" style=\"background:{bg}\">{}</p>",
        esc(&e.required),
        esc(&e.verdict.text)
    );
    if let Some(r) = &e.en10160 {
        let _ = write!(
            s,
            "<table><tr><th>Highest body class met</th><td>{}</td></tr><tr><th>Highest edge class met</th><td>{}</td></tr>",
            r.body_class.unwrap_or("below S0"),
            r.edge_class.unwrap_or("below E0")
        );
        if let Some(q) = r.worst_square {
            // The 1 m square (or the plate, where it is smaller), by its centre, which stays
            // its centre from any corner.
            let p = &plan.mission.plate;
            let centre = p.from_datum(q.x + p.length.min(1.0) / 2.0, q.y + p.width.min(1.0) / 2.0);
            let _ = write!(
                s,
                "<tr><th>Most populated 1 m square</th><td>{} counted in the square centred at ({:.0}, {:.0}) mm from the datum</td></tr>",
                q.count,
                centre.0 * 1e3,
                centre.1 * 1e3
            );
        }
        for (c, why) in r.body_failures.iter().chain(&r.edge_failures) {
            let _ = write!(s, "<tr><th>{c} not met</th><td>{}</td></tr>", esc(why));
        }
        s.push_str("</table>");
    }
    if let Some(a) = &e.astm {
        let _ = write!(s, "<p>Acceptance circle {:.0} mm.</p><ul>", a.circle_mm);
        for f in &a.findings {
            let _ = write!(s, "<li>{}</li>", esc(f));
        }
        s.push_str("</ul>");
    }
    s.push_str("<table><tr><th>rule</th><th>source</th><th>statement</th><th>confidence</th></tr>");
    for r in &e.rules {
        let _ = write!(
            s,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{:?}</td></tr>",
            r.id,
            esc(r.source),
            esc(r.statement),
            r.confidence
        );
    }
    s.push_str("</table><table><tr><th>id</th><th>X mm</th><th>Y mm</th><th>size mm</th><th>area mm²</th><th>depth mm</th><th>back-wall loss %</th><th>zone</th><th>disposition</th></tr>");
    for i in &e.indications {
        let (x, y) = plan.mission.plate.from_datum(i.x, i.y);
        let _ = write!(
            s,
            "<tr><td>{}</td><td>{:.0}</td><td>{:.0}</td><td>{:.0} × {:.0}</td><td>{:.0}</td><td>{}</td><td>{:.0}{}</td><td>{}</td><td>{}</td></tr>",
            i.id,
            x * 1e3,
            y * 1e3,
            i.extent_x * 1e3,
            i.extent_y * 1e3,
            i.area * 1e6,
            i.depth.map_or("-".into(), |d| format!("{:.1}", d * 1e3)),
            i.back_wall_loss_percent,
            if i.complete_loss { " (complete)" } else { "" },
            match i.zone {
                planner_plan::pattern::Zone::Body => "body".to_string(),
                planner_plan::pattern::Zone::Edge(e) => format!("{e} edge band"),
            },
            e.dispositions.get(i.id - 1).copied().unwrap_or("record")
        );
    }
    s.push_str("</table>");
    s.push_str(&coverage_svg(plan, e));
    let excluded = planner_results::export::excluded_areas(plan);
    if !excluded.is_empty() {
        s.push_str("<h3>Not scanned by the plan</h3><ul>");
        for x in &excluded {
            let _ = write!(s, "<li>{}</li>", esc(x));
        }
        s.push_str("</ul>");
    }
    s
}

/// The coverage map: body cells and edge-band metres shaded by the fraction covered, sized
/// indications numbered, coupling-lost samples marked.
fn coverage_svg(plan: &Plan, e: &planner_results::Evaluation) -> String {
    let m = &plan.mission;
    let (l, w, band) = (m.plate.length, m.plate.width, m.pattern.edge_band);
    let f = Frame {
        scale: DRAW_WIDTH / l,
        width_m: w,
    };
    let (wpx, hpx) = (DRAW_WIDTH + 2.0 * MARGIN, w * f.scale + 2.0 * MARGIN + 30.0);
    let mut s = format!(
        "<h3>Coverage ({}): body {:.1} %</h3><svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{wpx:.0}\" height=\"{hpx:.0}\" viewBox=\"0 0 {wpx:.0} {hpx:.0}\" font-family=\"sans-serif\" font-size=\"11\">",
        e.coverage.basis,
        e.coverage.body * 100.0
    );
    let shade = |s: &mut String, x0: f64, y0: f64, x1: f64, y1: f64, frac: f64| {
        let _ = write!(
            s,
            "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"#1e88e5\" fill-opacity=\"{:.3}\" stroke=\"#b0bec5\"><title>{:.1} %</title></rect>",
            f.x(x0),
            f.y(y1),
            (x1 - x0) * f.scale,
            (y1 - y0) * f.scale,
            0.05 + 0.9 * frac.min(1.0),
            frac * 100.0
        );
    };
    for c in &e.coverage.body_cells {
        shade(
            &mut s,
            c.x.max(band),
            c.y.max(band),
            (c.x + 1.0).min(l - band),
            (c.y + 1.0).min(w - band),
            c.fraction,
        );
    }
    for (edge, cells) in &e.coverage.edge_metres {
        for c in cells {
            let (x0, y0, x1, y1) = match edge {
                planner_sdk::PlateEdge::South => (c.x, 0.0, (c.x + 1.0).min(l), band),
                planner_sdk::PlateEdge::North => (c.x, w - band, (c.x + 1.0).min(l), w),
                planner_sdk::PlateEdge::West => (0.0, c.x, band, (c.x + 1.0).min(w)),
                planner_sdk::PlateEdge::East => (l - band, c.x, l, (c.x + 1.0).min(w)),
            };
            shade(&mut s, x0, y0, x1, y1, c.fraction);
        }
    }
    let _ = write!(
        s,
        "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"none\" stroke=\"#263238\" stroke-width=\"2\"/>",
        f.x(0.0),
        f.y(w),
        l * f.scale,
        w * f.scale
    );
    for i in &e.indications {
        let _ = write!(
            s,
            "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"none\" stroke=\"#d32f2f\" stroke-width=\"1.5\"/><text x=\"{:.1}\" y=\"{:.1}\" fill=\"#d32f2f\">{}</text>",
            f.x(i.x - i.extent_x / 2.0),
            f.y(i.y + i.extent_y / 2.0),
            (i.extent_x * f.scale).max(2.0),
            (i.extent_y * f.scale).max(2.0),
            f.x(i.x + i.extent_x / 2.0) + 3.0,
            f.y(i.y + i.extent_y / 2.0),
            i.id
        );
    }
    for (x, y) in &e.coverage.coupling_lost {
        let _ = write!(
            s,
            "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"2\" fill=\"#ff9800\"><title>coupling lost</title></circle>",
            f.x(*x),
            f.y(*y)
        );
    }
    super::svg::decor(&mut s, &f, &m.plate);
    let _ = write!(
        s,
        "<text x=\"{MARGIN}\" y=\"{:.0}\">cells shaded by the fraction covered (pale: none, deep blue: all); red boxes: indications, numbered as in the table; orange: coupling lost</text></svg>",
        f.y(0.0) + 30.0
    );
    s
}

/// The sign-off block: operator and certification from the mission, a line to sign.
pub fn sign_off_html(m: &planner_mission::Mission) -> String {
    let r = &m.report;
    let f = |v: &Option<String>| v.as_deref().map(esc).unwrap_or_else(|| "&nbsp;".repeat(20));
    format!(
        "<h2>Sign-off</h2><table><tr><th>Operator</th><td>{}</td></tr><tr><th>Certification</th><td>{} level {} no. {}</td></tr>\
         <tr><th>Signature</th><td style=\"height:40px;width:320px\"></td></tr><tr><th>Date</th><td></td></tr></table>",
        f(&r.operator),
        f(&r.certification_scheme),
        f(&r.certification_level),
        f(&r.certification_number)
    )
}
