//! Runs the real `planner` binary on the example missions: validate, plan (table, JSON, SVG),
//! schema; asserts exit codes and the numbers in the output.

use crate::common::{planner, root};

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Output;

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn plan_json(mission: &str, extra: &[&str]) -> (Output, Value) {
    let dir = tempdir(mission);
    let json = dir.join("plan.json");
    let mut args = vec!["plan", mission, "--json", json.to_str().unwrap(), "--quiet"];
    args.extend_from_slice(extra);
    let out = planner(&args);
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("plan.json written"))
            .expect("valid JSON");
    (out, v)
}

fn tempdir(name: &str) -> PathBuf {
    let d = crate::common::base().join(format!(
        "plan-{}",
        Path::new(name).file_stem().unwrap().to_string_lossy()
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}

const GOOD: &[&str] = &[
    "missions/receipt-2x1-steel.yaml",
    "missions/astm-a435-6x2-grid.yaml",
    "missions/en10160-12x3.yaml",
    "missions/cygnus-gauges.yaml",
];

#[test]
fn every_example_mission_validates() {
    for m in GOOD
        .iter()
        .chain(&["missions/infeasible-beyond-reach.yaml"])
    {
        let out = planner(&["validate", m]);
        assert!(out.status.success(), "{m}: {}", text(&out.stderr));
        assert!(text(&out.stdout).contains("valid mission"), "{m}");
    }
}

#[test]
fn feasible_examples_plan_with_exit_zero_and_meet_their_coverage() {
    for m in GOOD {
        let (out, v) = plan_json(m, &[]);
        assert!(out.status.success(), "{m}: {}", text(&out.stderr));
        assert_eq!(v["format"], "planner-plan/1");
        assert_eq!(v["feasible"], true, "{m}: {}", v["problems"]);
        let cov = v["coverage"]["plate_percent"].as_f64().unwrap();
        // A gauge survey scans nothing.
        let scans = !m.contains("cygnus-gauges");
        assert!((cov > 0.0 || !scans) && cov <= 100.0, "{m}: {cov}");
        if let Some(min) = v["coverage"]["min_required_percent"].as_f64() {
            assert!(cov >= min, "{m}: {cov} < {min}");
        }
        // Every scan line of the pattern is driven by exactly one scan leg.
        let lines = v["lines"].as_array().unwrap().len();
        let mut driven: Vec<u64> = v["legs"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|l| l["kind"] == "scan")
            .map(|l| l["line"].as_u64().unwrap())
            .collect();
        driven.sort();
        assert_eq!(driven, (1..=lines as u64).collect::<Vec<_>>(), "{m}");
        // Every gauge is taken on some leg.
        for g in v["gauges"].as_array().unwrap() {
            assert!(g["leg"].is_u64(), "{m}: gauge {} not on a leg", g["id"]);
        }
        // Sequencing never does worse than the pattern's own order.
        let s = &v["sequence"];
        assert!(s["optimized_transit_s"].as_f64() <= s["baseline_transit_s"].as_f64());
    }
}

#[test]
fn paper_mission_plan_has_the_expected_legs() {
    let (_, v) = plan_json("missions/receipt-2x1-steel.yaml", &[]);
    // Five lines (edge lines at 50 and 950 mm, body lines at 250, 500, 750 mm), three gauges each.
    assert_eq!(v["totals"]["scan_legs"], 5);
    assert_eq!(v["totals"]["gauges"], 15);
    // The crawler starts 200 mm from the south edge, 1400 mm from the east edge ahead.
    assert_eq!(v["start"]["x_mm"], 600.0);
    assert_eq!(v["start"]["y_mm"], 200.0);
    let legs = v["legs"].as_array().unwrap();
    // Its first move follows the south edge on its right at the start offset.
    assert_eq!(legs[0]["kind"], "transit");
    assert_eq!(legs[0]["guidance"]["edge"], "south");
    assert_eq!(legs[0]["guidance"]["side"], "right");
    assert_eq!(legs[0]["guidance"]["offset_mm"], 200.0);
    // Each scan leg stops at the ring distance from the edge ahead, seen by the camera.
    for l in legs.iter().filter(|l| l["kind"] == "scan") {
        assert_eq!(l["stop"]["by"], "edge-ahead");
        assert_eq!(l["stop"]["distance_mm"], v["geometry"]["ring_inset_mm"]);
        assert_eq!(l["probe_on"], true);
        assert_eq!(l["gauges"].as_array().unwrap().len(), 3);
    }
    // 5 strips of 30 mm, each covered from 230 to 1770 mm: 5 × 30 × 1540 / 2 000 000 = 11.55 %.
    assert_eq!(v["coverage"]["plate_percent"], 11.55);
}

#[test]
fn infeasible_mission_says_why_and_exits_3_unless_allowed() {
    let m = "missions/infeasible-beyond-reach.yaml";
    let (out, v) = plan_json(m, &[]);
    assert_eq!(out.status.code(), Some(3), "{}", text(&out.stderr));
    assert!(text(&out.stderr).contains("not feasible"));
    assert_eq!(v["feasible"], false);
    let flagged: Vec<&Value> = v["legs"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|l| l["feasible"] == false)
        .collect();
    assert_eq!(flagged.len(), 1);
    let flag = &flagged[0]["flags"][0];
    assert_eq!(flag["flag"], "offset-beyond-reach");
    assert!(flag["offset_mm"].as_f64().unwrap() > flag["reach_mm"].as_f64().unwrap());
    assert!(flag["message"].as_str().unwrap().contains("beyond reach"));
    let (out, _) = plan_json(m, &["--allow-infeasible"]);
    assert!(out.status.success());
}

#[test]
fn table_names_legs_coverage_and_time() {
    let out = planner(&["plan", "missions/receipt-2x1-steel.yaml"]);
    assert!(out.status.success());
    let t = text(&out.stdout);
    for needle in [
        "leg",
        "transit",
        "scan",
        "Coverage 11.6 % of the plate",
        "Edge bands",
        "Expected duration",
        "Plan is feasible.",
        "Recording (run.mcap): about 114 MB for the mission (one depth image in 10",
    ] {
        assert!(t.contains(needle), "missing {needle:?} in\n{t}");
    }
    // A mission without a `recording:` section records one depth image in ten, not every one.
    let text = std::fs::read_to_string(root().join("missions/en10160-12x3.yaml")).unwrap();
    assert!(!text.contains("recording:"));
    let m = planner_mission::load(&root().join("missions/en10160-12x3.yaml")).unwrap();
    assert_eq!(m.recording.depth_image_every, 10);
}

#[test]
fn svg_map_has_plate_legs_gauges_scale_and_legend() {
    let dir = tempdir("svg");
    let svg = dir.join("plan.svg");
    let out = planner(&[
        "plan",
        "missions/receipt-2x1-steel.yaml",
        "--svg",
        svg.to_str().unwrap(),
        "-q",
    ]);
    assert!(out.status.success());
    let s = std::fs::read_to_string(&svg).unwrap();
    assert!(s.starts_with("<svg"));
    assert!(s.trim_end().ends_with("</svg>"));
    assert_eq!(s.matches("<title>G").count(), 15, "one cross per gauge");
    assert_eq!(s.matches("<title>leg ").count(), 11, "one line per leg");
    for needle in [
        "marker-end=\"url(#arrow)\"",
        "250 mm",
        "edge band (100 mm)",
        "start pose",
    ] {
        assert!(s.contains(needle), "missing {needle}");
    }
}

#[test]
fn json_to_stdout_is_only_json() {
    let out = planner(&["plan", "missions/receipt-2x1-steel.yaml", "--json", "-"]);
    assert!(out.status.success());
    let v: Value = serde_json::from_slice(&out.stdout).expect("stdout is one JSON document");
    assert_eq!(v["mission"], "receipt-2x1-steel");
}

#[test]
fn committed_schema_is_current() {
    let out = planner(&["schema"]);
    assert!(out.status.success());
    let committed = std::fs::read_to_string(root().join("missions/mission.schema.json")).unwrap();
    assert_eq!(
        text(&out.stdout),
        committed,
        "missions/mission.schema.json is stale: run `cargo run -p planner -- schema > missions/mission.schema.json`"
    );
    let v: Value = serde_json::from_str(&committed).unwrap();
    assert!(v["properties"]["plate"].is_object());
}

#[test]
fn missing_file_is_a_clear_error() {
    let out = planner(&["plan", "missions/no-such-mission.yaml"]);
    assert_eq!(out.status.code(), Some(1));
    let e = text(&out.stderr);
    assert!(
        e.contains("missions/no-such-mission.yaml") && e.contains("cannot read"),
        "{e}"
    );
}
