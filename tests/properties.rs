//! Property tests over random valid plates and pattern parameters.

use planner::pattern::{self, Axis};
use planner::plan::Plan;
use planner_sdk::LegKind;
use proptest::prelude::*;
use std::path::Path;

#[derive(Debug, Clone)]
struct Case {
    length: f64,
    width: f64,
    thickness: f64,
    probe_width: f64,
    probe_y: f64,
    pattern: String,
}

fn pattern_text() -> impl Strategy<Value = String> {
    prop_oneof![
        (prop::collection::btree_set(5u32..95, 1..5), 20.0f64..120.0, prop::collection::btree_set(5u32..95, 0..4))
            .prop_map(|(lines, edge, gauges)| {
                let r = |s: &std::collections::BTreeSet<u32>| {
                    s.iter().map(|v| format!("{}", *v as f64 / 100.0)).collect::<Vec<_>>().join(", ")
                };
                format!(
                    "  preset: receipt-grid\n  line_ratios: [{}]\n  edge_offset_mm: {edge:.1}\n  gauge_ratios: [{}]",
                    r(&lines),
                    r(&gauges)
                )
            }),
        (100.0f64..225.0, prop::bool::ANY, 25.0f64..50.0).prop_map(|(s, centre, e)| format!(
            "  preset: astm-a435-grid\n  spacing_mm: {s:.1}\n  origin: {}\n  edge_path_offset_mm: {e:.1}",
            if centre { "centre" } else { "corner" }
        )),
        (40.0f64..100.0).prop_map(|s| format!("  preset: astm-a435-transverse\n  spacing_mm: {s:.1}")),
        (30.0f64..75.0).prop_map(|s| format!("  preset: astm-a435-longitudinal\n  spacing_mm: {s:.1}")),
        (100.0f64..600.0, prop::bool::ANY).prop_map(|(s, long)| format!(
            "  preset: en10160\n  body_spacing_mm: {s:.1}\n  body_direction: {}",
            if long { "longitudinal" } else { "transverse" }
        )),
    ]
}

fn case() -> impl Strategy<Value = Case> {
    (
        1000.0f64..8000.0,
        0.2f64..1.0,
        13.0f64..90.0,
        10.0f64..45.0,
        -250.0f64..0.0,
        pattern_text(),
    )
        .prop_map(
            |(length, wratio, thickness, probe_width, probe_y, pattern)| Case {
                length,
                width: (length * wratio).max(800.0),
                thickness,
                probe_width,
                probe_y,
                pattern,
            },
        )
}

fn mission(c: &Case, pattern: &str) -> planner::Mission {
    let text = format!(
        "plate: {{id: P, length_mm: {:.1}, width_mm: {:.1}, thickness_mm: {:.1}, material: steel}}\n\
         pattern:\n{pattern}\n\
         probe: {{footprint_width_mm: {:.1}, y_mm: {:.1}}}\n\
         start: {{edge: south, offset_mm: 250, distance_to_edge_ahead_mm: {:.1}}}\n",
        c.length.max(c.width),
        c.width.min(c.length),
        c.thickness,
        c.probe_width,
        c.probe_y,
        c.length.max(c.width) / 2.0
    );
    planner::mission::load_str(&text, Path::new("prop.yaml"))
        .unwrap_or_else(|e| panic!("{e}\n{text}"))
}

fn scan_lines_driven(plan: &Plan) -> Vec<usize> {
    let mut v: Vec<usize> = plan
        .legs
        .iter()
        .filter(|l| l.kind == LegKind::Scan)
        .filter_map(|l| l.line)
        .collect();
    v.sort();
    v
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn lines_gauges_and_legs_respect_the_plate(c in case()) {
        let m = mission(&c, &c.pattern);
        let (l, w) = (m.plate.length, m.plate.width);
        let half = m.probe.footprint_width / 2.0 - 1e-9;
        let layout = pattern::lay_out(&m);
        for line in &layout.lines {
            let across = if line.axis == Axis::X { w } else { l };
            let along = if line.axis == Axis::X { l } else { w };
            prop_assert!(line.position >= half && line.position <= across - half, "{line:?}");
            prop_assert!(line.from >= half && line.to <= along - half && line.from < line.to);
        }
        for g in &layout.gauges {
            prop_assert!(g.x >= half && g.x <= l - half && g.y >= half && g.y <= w - half);
        }
        let plan = planner::plan(&m);
        // Every scan line is driven by exactly one scan leg.
        prop_assert_eq!(scan_lines_driven(&plan), (0..layout.lines.len()).collect::<Vec<_>>());
        // Every drivable leg keeps the footprint the safety clearance from every edge.
        let (hl, hw) = (m.crawler.footprint_length / 2.0, m.crawler.footprint_width / 2.0);
        let clear = m.safety.min_edge_clearance - 1e-9;
        for leg in plan.legs.iter().filter(|x| x.flags.is_empty() && x.kind != LegKind::Transit) {
            for p in [leg.from, leg.to] {
                let (ax, ay) = if leg.travel.along_x() { (hl, hw) } else { (hw, hl) };
                prop_assert!(p.x - ax >= clear && l - p.x - ax >= clear, "leg {} at {p:?}", leg.number);
                prop_assert!(p.y - ay >= clear && w - p.y - ay >= clear, "leg {} at {p:?}", leg.number);
            }
        }
        for f in std::iter::once(plan.coverage.plate)
            .chain(plan.coverage.bands.iter().map(|b| b.fraction))
            .chain(std::iter::once(plan.pattern_coverage.plate))
        {
            prop_assert!((0.0..=1.0 + 1e-12).contains(&f), "coverage {f}");
        }
        prop_assert!(plan.coverage.plate <= plan.pattern_coverage.plate + 1e-12);
        prop_assert!(plan.sequence.optimized_transit_s <= plan.sequence.baseline_transit_s + 1e-9);
    }

    #[test]
    fn coverage_grows_when_the_grid_spacing_shrinks(c in case(), s in 120.0f64..225.0) {
        let coarse = mission(&c, &format!("  preset: astm-a435-grid\n  spacing_mm: {s:.1}"));
        let fine = mission(&c, &format!("  preset: astm-a435-grid\n  spacing_mm: {:.2}", s / 2.0));
        let (a, b) = (planner::plan(&coarse), planner::plan(&fine));
        // Halving the spacing from the centre keeps every line and adds one between each pair.
        prop_assert!(b.layout.lines.len() > a.layout.lines.len());
        prop_assert!(b.pattern_coverage.plate > a.pattern_coverage.plate);
        prop_assert!(b.coverage.plate >= a.coverage.plate - 1e-12);
    }
}
