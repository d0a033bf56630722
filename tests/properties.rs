//! Property tests over random valid plates and pattern parameters.

use planner_plan::pattern::{self, Axis};
use planner_plan::plan::Plan;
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
        // Strips up to 35 mm: what a 2.25 MHz, 50 mm element covers through 90 mm of steel.
        10.0f64..35.0,
        -250.0f64..0.0,
        pattern_text(),
    )
        .prop_map(
            |(length, wratio, thickness, probe_width, probe_y, pattern)| Case {
                length,
                width: (length * wratio).clamp(800.0, 6000.0),
                thickness,
                probe_width,
                probe_y,
                pattern,
            },
        )
}

fn mission(c: &Case, pattern: &str) -> planner_mission::Mission {
    let text = format!(
        "plate: {{id: P, length_mm: {:.1}, width_mm: {:.1}, thickness_mm: {:.1}, material: steel}}\n\
         pattern:\n{pattern}\n\
         probe: {{frequency_mhz: 2.25, element_mm: 50, footprint_width_mm: {:.1}, y_mm: {:.1}}}\n\
         start: {{edge: south, offset_mm: 250, distance_to_edge_ahead_mm: {:.1}}}\n",
        c.length.max(c.width),
        c.width.min(c.length),
        c.thickness,
        c.probe_width,
        c.probe_y,
        c.length.max(c.width) / 2.0
    );
    planner_mission::load_str(&text, Path::new("prop.yaml"))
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
        let plan = planner_plan::plan(&m);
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
        let (a, b) = (planner_plan::plan(&coarse), planner_plan::plan(&fine));
        // Halving the spacing from the centre keeps every line and adds one between each pair.
        prop_assert!(b.layout.lines.len() > a.layout.lines.len());
        prop_assert!(b.pattern_coverage.plate > a.pattern_coverage.plate);
        prop_assert!(b.coverage.plate >= a.coverage.plate - 1e-12);
    }
}

/// Sets `field` (dotted, `[]` for the first entry of a list) in a YAML document, making the
/// mappings on the way.
fn set(doc: &mut serde_yaml::Value, field: &str, v: f64) {
    let mut at = doc;
    let parts: Vec<&str> = field.split('.').collect();
    for (i, part) in parts.iter().enumerate() {
        let (key, list) = match part.strip_suffix("[]") {
            Some(k) => (k, true),
            None => (*part, false),
        };
        let map = at.as_mapping_mut().expect("a mapping on the way");
        let key = serde_yaml::Value::String(key.into());
        let last = i + 1 == parts.len();
        if last && !list {
            map.insert(key, serde_yaml::Value::from(v));
            return;
        }
        let next = map
            .entry(key)
            .or_insert_with(|| serde_yaml::Value::Mapping(Default::default()));
        at = if list {
            next.as_sequence_mut()
                .and_then(|s| s.first_mut())
                .expect("a list with an entry")
        } else {
            next
        };
    }
}

/// The example mission's text with a defect and an explicit reach, so that every bounded
/// field is there to be set.
fn example_doc() -> serde_yaml::Value {
    let root = &crate::common::root();
    let text = std::fs::read_to_string(root.join("missions/receipt-2x1-steel.yaml")).unwrap();
    serde_yaml::from_str(&text).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Any value outside a field's documented range, above or below, by any margin, is refused
    /// naming that field (whatever else it also breaks).
    #[test]
    fn every_value_outside_its_documented_range_is_refused_naming_its_field(
        which in 0..planner_mission::bounds::BOUNDS.len(),
        above in prop::bool::ANY,
        margin in prop_oneof![1e-3f64..1.0, 1.0f64..1e3, Just(1e300)],
    ) {
        let b = &planner_mission::bounds::BOUNDS[which];
        let span = (b.hi - b.lo).max(1.0);
        let v = if above { b.hi + margin * span } else { b.lo - margin * span };
        let mut doc = example_doc();
        set(&mut doc, b.field, v);
        let text = serde_yaml::to_string(&doc).unwrap();
        let e = planner_mission::load_str(&text, Path::new("bounds.yaml"));
        let items = match e {
            Err(planner_mission::MissionError::Invalid(d)) => d.items,
            Err(planner_mission::MissionError::Parse(d)) => d.items,
            other => panic!("{} = {v} accepted: {:?}", b.field, other.map(|m| m.name)),
        };
        let want = b.field.replace("[]", "[0]");
        prop_assert!(
            items.iter().any(|d| d.field == want && d.location.is_some()),
            "{} = {v}: {:?}", b.field, items.iter().map(|d| (&d.field, &d.message)).collect::<Vec<_>>()
        );
    }
}

/// A text with `edits` applied: each replaces the bytes at a position (as a share of the
/// length) with a short string, or cuts the text there.
fn mutate(text: &str, edits: &[(f64, Option<String>)]) -> String {
    let mut t = text.to_string();
    for (at, with) in edits {
        let mut i = ((t.len() as f64) * at) as usize;
        while !t.is_char_boundary(i) {
            i -= 1;
        }
        match with {
            Some(s) => {
                let mut end = (i + s.len().max(1)).min(t.len());
                while !t.is_char_boundary(end) {
                    end += 1;
                }
                t.replace_range(i..end, s);
            }
            None => t.truncate(i),
        }
    }
    t
}

fn edits() -> impl Strategy<Value = Vec<(f64, Option<String>)>> {
    prop::collection::vec(
        (
            0.0f64..1.0,
            prop::option::weighted(
                0.9,
                prop_oneof![
                    "[ -~]{0,12}",
                    Just("\u{feff}".to_string()),
                    Just(": [".to_string()),
                    Just("!!int 12.5".to_string()),
                    Just("1e308".to_string()),
                    Just("\n  - ".to_string()),
                ],
            ),
        ),
        1..6,
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// The mission parser and checks on damaged missions: an answer, never a panic.
    #[test]
    fn damaged_missions_are_answered_not_panicked_on(e in edits()) {
        let root = &crate::common::root();
        let text = std::fs::read_to_string(root.join("missions/receipt-2x1-steel.yaml")).unwrap();
        let t = mutate(&text, &e);
        if let Ok(m) = planner_mission::load_str(&t, Path::new("fuzz.yaml")) {
            // A damaged mission that still checks out must plan.
            let _ = planner_plan::plan(&m);
        }
    }

    /// The camera file reader on damaged camera files.
    #[test]
    fn damaged_camera_files_are_answered_not_panicked_on(e in edits()) {
        let text = "intrinsics: {width: 848, height: 480, fx: 426.0, fy: 426.0, ppx: 424.0, ppy: 240.0, depth_scale: 0.001}\nmount: {x: 0.05, y: 0.0, z: 0.3, pitch_deg: 30.0, roll_deg: 0.0, yaw_deg: 0.0}\n";
        let p = crate::common::base().join("fuzz-camera.yaml");
        std::fs::write(&p, mutate(text, &e)).unwrap();
        let _ = planner_mission::camera_file::load(&p);
    }

    /// The depth PNG reader on damaged PNGs (header, chunk lengths, data): an error, never a
    /// panic or an allocation beyond one camera frame.
    #[test]
    fn damaged_pngs_are_answered_not_panicked_on(
        flips in prop::collection::vec((0usize..400, any::<u8>()), 1..8),
        cut in prop::option::of(0usize..400),
    ) {
        let mut png = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut png, 16, 8);
            enc.set_color(png::ColorType::Grayscale);
            enc.set_depth(png::BitDepth::Sixteen);
            let data: Vec<u8> = (0..256u32).map(|i| (i * 37 % 251) as u8).collect();
            enc.write_header().unwrap().write_image_data(&data).unwrap();
        }
        for (at, b) in flips {
            let n = png.len();
            png[at % n] = b;
        }
        if let Some(c) = cut {
            png.truncate(c.min(png.len()));
        }
        let p = crate::common::base().join("fuzz.png");
        std::fs::write(&p, &png).unwrap();
        if let Ok(img) = planner_exec::depth_png::read_sized(&p, Some((16, 8))) {
            prop_assert_eq!(img.data.len(), 16 * 8);
        }
    }
}
