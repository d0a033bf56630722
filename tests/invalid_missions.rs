//! Table-driven invalid missions: every file in `tests/invalid/` states, in its first comment
//! lines, the field, the line and a piece of the message `planner validate` must report.
//!
//! ```text
//! # expect-field: control.set_speed_mm_s     (empty for errors serde reports on its own)
//! # expect-line: 17
//! # expect-text: must be a positive number of mm/s
//! ```

use std::path::Path;
use std::process::Command;

struct Expect {
    field: String,
    line: usize,
    text: String,
}

fn expectations(text: &str, file: &Path) -> Expect {
    let get = |key: &str| {
        text.lines()
            .find_map(|l| l.strip_prefix(&format!("# {key}:")))
            .map(|v| v.trim().to_string())
            .unwrap_or_else(|| panic!("{}: no `# {key}:` line", file.display()))
    };
    Expect {
        field: get("expect-field"),
        line: get("expect-line").parse().expect("expect-line is a number"),
        text: get("expect-text"),
    }
}

#[test]
fn each_invalid_mission_is_rejected_naming_field_and_line() {
    let root = &crate::common::root();
    let dir = root.join("tests/invalid");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "yaml"))
        .collect();
    files.sort();
    assert!(files.len() >= 15, "the table has {} cases", files.len());
    for file in files {
        let rel = file
            .strip_prefix(root)
            .unwrap()
            .to_str()
            .unwrap()
            .to_string();
        let e = expectations(&std::fs::read_to_string(&file).unwrap(), &file);
        for sub in ["validate", "plan"] {
            let out = Command::new(env!("CARGO_BIN_EXE_planner"))
                .args([sub, &rel])
                .current_dir(root)
                .output()
                .unwrap();
            assert_eq!(
                out.status.code(),
                Some(1),
                "{rel}: `planner {sub}` must fail with exit 1"
            );
            assert!(
                out.stdout.is_empty(),
                "{rel}: nothing planned or printed on stdout"
            );
            let stderr = String::from_utf8_lossy(&out.stderr);
            let prefix = format!("{rel}:{}:", e.line);
            let hit = stderr.lines().any(|l| {
                l.contains(&prefix)
                    && l.contains(&e.text)
                    && (e.field.is_empty() || l.contains(&format!(": {}", e.field)))
            });
            assert!(
                hit,
                "{rel}: expected a line with `{prefix}`, field `{}` and `{}`; got:\n{stderr}",
                e.field, e.text
            );
        }
    }
}

/// The example mission with `from` replaced by `to` (once, and it must be there).
fn edited(from: &str, to: &str) -> String {
    let root = &crate::common::root();
    let text = std::fs::read_to_string(root.join("missions/receipt-2x1-steel.yaml")).unwrap();
    assert!(text.contains(from), "{from}");
    text.replacen(from, to, 1)
}

fn validate(name: &str, text: &str) -> (Option<i32>, String) {
    let path = crate::common::base().join(format!("bounds-{name}.yaml"));
    std::fs::write(&path, text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_planner"))
        .args(["validate", path.to_str().unwrap()])
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

/// Each value that once panicked, allocated terabytes, planned for ever or was accepted though
/// no crawler can do it, refused with its field, line and the range allowed.
#[test]
fn implausible_numbers_are_refused_with_their_line_and_range() {
    let cases = [
        (
            "footprint_width_mm: 30",
            "footprint_width_mm: 1e-308",
            ":55:",
            "probe.footprint_width_mm = 1e-308: must lie in [1, 500] mm",
        ),
        (
            "  min_coverage_percent: 10",
            "  gauges: {counts: [100000, 100000]}",
            ":22:",
            "places 10000000000 gauges: at most 10000",
        ),
        (
            "  min_coverage_percent: 10",
            "  gauges: {spacing_mm: 0.001}",
            ":22:",
            "pattern.gauges.spacing_mm = 0.001: must lie in [10, 50000] mm",
        ),
        (
            "  complete_loss_percent: 95",
            "  complete_loss_percent: 95\n  group_within_mm: 5000",
            ":84:",
            "acceptance.group_within_mm = 5000: must lie in [0, 1000] mm",
        ),
        (
            "length_mm: 2000",
            "length_mm: 1e308",
            ":10:",
            "plate.length_mm = 1e308: must lie in [100, 50000] mm",
        ),
        (
            "gauge_dwell_s: 3",
            "gauge_dwell_s: 1e308",
            ":60:",
            "probe.gauge_dwell_s = 1e308: must lie in [0, 60] seconds",
        ),
        (
            "rate_hz: 10",
            "rate_hz: 1e-300",
            ":66:",
            "control.rate_hz = 1e-300: must lie in [1, 200] Hz",
        ),
        (
            "set_speed_mm_s: 40",
            "set_speed_mm_s: 0.001",
            ":64:",
            "control.set_speed_mm_s = 0.001: must lie in [1, 2000] mm/s",
        ),
        (
            "config: {mode: robust}",
            "config: {mode: robust}\n  reach_mm: 0.001",
            ":45:",
            "localization.reach_mm = 0.001: must lie in [50, 10000] mm",
        ),
        (
            "stop_after_refused_frames: 15",
            "stop_after_refused_frames: 4294967295",
            ":71:",
            "must be at most 100 frames",
        ),
        (
            "kp_mm_s_per_deg: 15",
            "kp_mm_s_per_deg: 0",
            ":65:",
            "cannot hold a line: a 5 % motor mismatch at 40 mm/s would leave an unbounded drift",
        ),
        (
            "kp_mm_s_per_deg: 15",
            "kp_mm_s_per_deg: 60",
            ":65:",
            "too high for a 200 mm track at 10 Hz",
        ),
        (
            "name: receipt-2x1-steel",
            "name: ../../x",
            ":5:",
            "name = \"../../x\": must be a plain file name",
        ),
        (
            "width: 848, height: 480",
            "width: 100000, height: 100000",
            ":33:",
            "crawler.camera.intrinsics.width = 100000: must be at most 4096 pixels",
        ),
        (
            "  id: P-2024-0117",
            "  id: true",
            ":9:",
            "plate.id: expected text, found the boolean true: write it in quotes",
        ),
        (
            "  thickness_mm: 12",
            "  thickness_mm: !!int 12.5",
            ":12:",
            "YAML tags (`!!int`, `!name`) are not used",
        ),
    ];
    let deep = format!(
        "config: {{mode: robust, x: {}{}}}",
        "[".repeat(100_000),
        "]".repeat(100_000)
    );
    let cases = cases.into_iter().chain([(
        "config: {mode: robust}",
        deep.as_str(),
        ":44:",
        "nested deeper than 64 levels",
    )]);
    for (i, (from, to, line, text)) in cases.enumerate() {
        let (code, err) = validate(&format!("case{i}"), &edited(from, to));
        assert_eq!(code, Some(1), "{to}: {err}");
        assert!(err.contains(line) && err.contains(text), "{to}:\n{err}");
    }
    // All at once: every problem in one report, in file order.
    let mut all = edited("length_mm: 2000", "length_mm: 1e308");
    for (from, to) in [
        ("gauge_dwell_s: 3", "gauge_dwell_s: 1e308"),
        ("rate_hz: 10", "rate_hz: 1e-300"),
    ] {
        all = all.replacen(from, to, 1);
    }
    let (code, err) = validate("all", &all);
    assert_eq!(code, Some(1));
    let at = |s: &str| err.find(s).unwrap_or_else(|| panic!("{s} missing:\n{err}"));
    assert!(at("plate.length_mm") < at("probe.gauge_dwell_s"));
    assert!(at("probe.gauge_dwell_s") < at("control.rate_hz"));
}

/// A file saved with a UTF-8 byte-order mark is the same mission.
#[test]
fn a_byte_order_mark_is_skipped() {
    let (code, err) = validate("bom", &format!("\u{feff}{}", edited("seed: 1", "seed: 1")));
    assert_eq!(code, Some(0), "{err}");
}
