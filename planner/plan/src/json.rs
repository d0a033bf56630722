//! The plan as JSON (`planner plan --json`): millimetres and degrees, unit in every name.
//! The README documents each field; `format` names the version of this shape.

use crate::legs::Flag;
use crate::pattern::{Axis, Zone};
use crate::plan::Plan;
use planner_sdk::math::{Point2, to_mm};
use planner_sdk::{Guidance, StopCondition};
use serde_json::{Value, json};

/// Version of the JSON shape.
pub const FORMAT: &str = "planner-plan/1";

fn point(p: Point2) -> Value {
    json!({"x_mm": round(to_mm(p.x)), "y_mm": round(to_mm(p.y))})
}

/// Millimetres to 0.1 mm, so files diff cleanly.
fn round(v: f64) -> f64 {
    (v * 10.0).round() / 10.0
}

fn percent(f: f64) -> f64 {
    (f * 1e5).round() / 1e3
}

fn zone(z: Zone) -> Value {
    match z {
        Zone::Body => json!({"zone": "body"}),
        Zone::Edge(e) => json!({"zone": "edge", "edge": e.name()}),
    }
}

fn guidance(g: &Guidance) -> Value {
    match g {
        Guidance::ParallelEdge {
            edge,
            side,
            offset,
            raster_start,
        } => json!({"by": "parallel-edge", "edge": edge.name(), "side": side.name(),
                    "offset_mm": round(to_mm(*offset)), "raster_start_mm": round(to_mm(*raster_start))}),
        Guidance::Odometry { dead_reckoned } => {
            json!({"by": "odometry", "dead_reckoned_mm": round(to_mm(*dead_reckoned))})
        }
    }
}

fn stop(s: &StopCondition) -> Value {
    match s {
        StopCondition::EdgeAhead { edge, distance } => {
            json!({"by": "edge-ahead", "edge": edge.name(), "distance_mm": round(to_mm(*distance))})
        }
        StopCondition::Odometry { distance } => {
            json!({"by": "odometry", "distance_mm": round(to_mm(*distance))})
        }
    }
}

fn flag(f: &Flag) -> Value {
    let mut v = serde_json::to_value(f).unwrap_or(Value::Null);
    if let Value::Object(o) = &mut v {
        o.insert("message".into(), Value::String(f.message()));
    }
    v
}

/// `plan.json`'s text: the plan as pretty-printed JSON with a final line end (what a run
/// folder holds and its journal's plan digest is taken of).
pub fn to_text(plan: &Plan) -> String {
    serde_json::to_string_pretty(&to_json(plan)).expect("a JSON value always prints") + "\n"
}

/// The plan as a JSON value.
pub fn to_json(plan: &Plan) -> Value {
    let m = &plan.mission;
    let g = &plan.geometry;
    let mut leg_of = vec![Value::Null; plan.layout.gauges.len()];
    for leg in &plan.legs {
        for s in &leg.gauges {
            leg_of[s.gauge] = json!(leg.number);
        }
    }
    let pattern = serde_json::to_value(&m.pattern.pattern).unwrap_or(Value::Null);
    json!({
        "format": FORMAT,
        "mission": m.name,
        "plate": {
            "id": m.plate.id, "length_mm": to_mm(m.plate.length), "width_mm": to_mm(m.plate.width),
            "thickness_mm": to_mm(m.plate.thickness), "material": m.plate.material.name(),
            "grade": m.plate.grade, "heat_number": m.plate.heat_number,
        },
        "pattern": {"preset": pattern.get("preset"), "edge_band_mm": round(to_mm(m.pattern.edge_band))},
        "geometry": {
            "reach_left_mm": round(to_mm(g.reach_left)), "reach_right_mm": round(to_mm(g.reach_right)),
            "stop_distance_mm": round(to_mm(g.stop_distance)), "ring_inset_mm": round(to_mm(g.ring)),
            "pivot_room_mm": round(to_mm(g.pivot_room)), "edge_ahead_visible_to_mm": round(to_mm(g.furthest_ahead)),
        },
        "start": {
            "x_mm": round(to_mm(m.start.pose.x)), "y_mm": round(to_mm(m.start.pose.y)),
            "heading_deg": (m.start.pose.heading.to_degrees() * 100.0).round() / 100.0,
            "edge": m.start.edge.name(), "offset_mm": round(to_mm(m.start.offset)),
        },
        "lines": plan.layout.lines.iter().map(|l| {
            let mut v = json!({
                "id": l.id + 1, "axis": match l.axis { Axis::X => "x", Axis::Y => "y" },
                "position_mm": round(to_mm(l.position)), "from_mm": round(to_mm(l.from)), "to_mm": round(to_mm(l.to)),
            });
            if let (Value::Object(o), Value::Object(z)) = (&mut v, zone(l.zone)) { o.extend(z); }
            v
        }).collect::<Vec<_>>(),
        "gauges": plan.layout.gauges.iter().map(|gauge| json!({
            "id": format!("G{}", gauge.id + 1), "x_mm": round(to_mm(gauge.x)), "y_mm": round(to_mm(gauge.y)),
            "row": gauge.row, "col": gauge.col, "leg": leg_of[gauge.id],
        })).collect::<Vec<_>>(),
        "legs": plan.legs.iter().map(|l| json!({
            "number": l.number,
            "kind": l.kind,
            "line": l.line.map(|i| i + 1),
            "zone": l.zone.map(zone),
            "travel": l.travel.name(),
            "guidance": guidance(&l.guidance),
            "stop": stop(&l.stop),
            "from": point(l.from),
            "to": point(l.to),
            "length_mm": round(to_mm(l.length())),
            "turn_before_deg": l.turn_before_deg,
            "duration_s": (l.duration * 10.0).round() / 10.0,
            "probe_on": l.probe_on,
            "gauges": l.gauges.iter().map(|s| {
                let gauge = &plan.layout.gauges[s.gauge];
                json!({"id": format!("G{}", s.gauge + 1), "x_mm": round(to_mm(gauge.x)), "y_mm": round(to_mm(gauge.y)), "at_mm": round(to_mm(s.along))})
            }).collect::<Vec<_>>(),
            "covered_mm": l.covered.map(|(a, b)| json!([round(to_mm(a)), round(to_mm(b))])),
            "feasible": l.flags.is_empty(),
            "flags": l.flags.iter().map(flag).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "coverage": {
            "plate_percent": percent(plan.coverage.plate),
            "pattern_plate_percent": percent(plan.pattern_coverage.plate),
            "min_required_percent": m.pattern.min_coverage.map(percent),
            "edge_band_mm": round(to_mm(plan.coverage.band_width)),
            "edge_bands": plan.coverage.bands.iter().map(|b| json!({"edge": b.edge.name(), "percent": percent(b.fraction)})).collect::<Vec<_>>(),
        },
        "sequence": {
            "baseline_transit_s": (plan.sequence.baseline_transit_s * 10.0).round() / 10.0,
            "optimized_transit_s": (plan.sequence.optimized_transit_s * 10.0).round() / 10.0,
            "saving_s": ((plan.sequence.baseline_transit_s - plan.sequence.optimized_transit_s) * 10.0).round() / 10.0,
        },
        "totals": {
            "scan_legs": plan.totals.scan_legs, "gauge_legs": plan.totals.gauge_legs,
            "transit_legs": plan.totals.transit_legs, "scan_length_mm": round(to_mm(plan.totals.scan_length)),
            "transit_length_mm": round(to_mm(plan.totals.transit_length)), "turns": plan.totals.turns,
            "gauges": plan.totals.gauges, "duration_s": (plan.totals.duration * 10.0).round() / 10.0,
        },
        "feasible": plan.feasible(),
        "problems": plan.problems.iter().map(|p| {
            let mut v = serde_json::to_value(p).unwrap_or(Value::Null);
            if let Value::Object(o) = &mut v { o.insert("message".into(), Value::String(p.message())); }
            v
        }).collect::<Vec<_>>(),
    })
}
