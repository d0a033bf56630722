//! Missions driven through the Scorpion 2 CAN back end on `interface: sim` (the driver on an
//! in-memory bus, simulated CiA 402 drives or a frame-map crawler moving the simulator's
//! crawler): complete runs, drive faults injected mid-leg, and `planner drive check`.

use crate::common::{assert_safe_stop, mission_file, planner, root, run_mission, scratch, summary};

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Output;

fn out_dir(name: &str) -> PathBuf {
    scratch("can", name)
}

fn run(mission: &Path, name: &str) -> (Output, PathBuf) {
    let out = out_dir(name);
    (run_mission(mission, &out), out)
}

/// An example mission with `sim:` settings added to its drive config.
fn with_sim(mission: &str, name: &str, sim: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join("missions").join(mission)).unwrap();
    let at = text.find("    interface: sim\n").expect("interface line");
    let text = format!("{}    sim: {sim}\n{}", &text[..at], &text[at..]);
    mission_file("can", name, &text)
}

fn assert_completed(mission: &str) {
    let (o, out) = run(&root().join("missions").join(mission), mission);
    assert!(
        crate::common::completed(&o),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let s = summary(&out);
    assert_eq!(s["completed"], true, "{}", s["stop"]);
    assert_eq!(s["legs_done"], s["legs_total"]);
    assert_eq!(
        s["gauges"]["taken"], s["gauges"]["planned"],
        "{}",
        s["gauges"]
    );
    let t = &s["truth"];
    assert_eq!(t["left_plate"], false);
    assert!(
        t["min_clearance_mm"].as_f64().unwrap() >= 20.0,
        "{}",
        t["min_clearance_mm"]
    );
    assert!(
        t["cross_track_error_mm"]["mean_abs"].as_f64().unwrap() <= 3.0,
        "{}",
        t["cross_track_error_mm"]
    );
    // A whole run's folder is hundreds of megabytes (its recording): not left behind.
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn the_cia402_example_mission_runs_to_completion_over_the_can_driver() {
    assert_completed("scorpion2-cia402.yaml");
}

#[test]
fn the_frame_map_example_mission_runs_to_completion_over_the_can_driver() {
    assert_completed("scorpion2-frame-map.yaml");
}

/// Runs `mission` with a fault injected and checks it ends mid-leg as a safe, recorded stop
/// of the CAN driver.
fn assert_drive_fault(mission: &Path, name: &str, message: &str) -> Value {
    let (o, out) = run(mission, name);
    let s = assert_safe_stop(&o, &out, "drive-fault", message);
    let m = s["stop"]["message"].as_str().unwrap();
    assert!(m.starts_with("scorpion2-can: "), "{m}");
    assert!(s["stop"]["leg"].is_u64(), "stopped mid-leg: {}", s["stop"]);
    // What was recorded up to the fault is kept.
    let track = std::fs::read_to_string(out.join("track.csv")).unwrap();
    assert!(
        track.lines().count() > 100,
        "{} track rows",
        track.lines().count()
    );
    s
}

#[test]
fn an_emergency_mid_leg_stops_the_mission_safely_with_the_fault_in_the_summary() {
    let m = with_sim(
        "scorpion2-cia402.yaml",
        "emcy",
        "{fault: {after_s: 45, kind: emergency, node: 2, code: 0x7121}}",
    );
    let s = assert_drive_fault(
        &m,
        "emcy",
        "node 2 (right) emergency 0x7121 (motor blocked)",
    );
    let t = s["stop"]["time_s"].as_f64().unwrap();
    assert!((45.0..46.0).contains(&t), "stopped at {t} s");
}

#[test]
fn a_drive_going_quiet_mid_leg_stops_the_mission_safely() {
    let m = with_sim(
        "scorpion2-cia402.yaml",
        "quiet",
        "{fault: {after_s: 30, kind: quiet, node: 1}}",
    );
    assert_drive_fault(&m, "quiet", "node 1 (left) went quiet");
}

#[test]
fn bus_off_mid_leg_stops_the_frame_map_crawler_safely() {
    let m = with_sim(
        "scorpion2-frame-map.yaml",
        "busoff",
        "{fault: {after_s: 30, kind: bus-off}}",
    );
    assert_drive_fault(&m, "busoff", "bus-off");
}

#[test]
fn drive_check_brings_the_drives_up_and_spins_only_when_asked() {
    let o = planner(&["drive", "check", "missions/scorpion2-cia402.yaml"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        text.contains("node 1 (left)") && text.contains("operation enabled"),
        "{text}"
    );
    assert!(!text.contains("after 2 s"), "nothing spun: {text}");
    let o = planner(&[
        "drive",
        "check",
        "missions/scorpion2-frame-map.yaml",
        "--spin",
        "50",
        "--for",
        "1",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).expect("JSON");
    assert_eq!(v["result"], "ok");
    let counts = &v["encoder_counts"];
    let expected = counts["expected"].as_f64().unwrap();
    assert!((expected - 271.6).abs() < 0.1, "{counts}");
    for side in ["left", "right"] {
        let c = counts[side].as_f64().unwrap();
        assert!((c - expected).abs() < 0.1 * expected, "{side}: {counts}");
    }
}

#[test]
fn drive_check_reports_a_drive_fault_and_talks_only_to_can_drives() {
    // A drive that faults right after bring-up.
    let m = with_sim(
        "scorpion2-cia402.yaml",
        "check-fault",
        "{fault: {after_s: 0, kind: emergency, node: 1}}",
    );
    let o = planner(&[
        "drive",
        "check",
        m.to_str().unwrap(),
        "--spin",
        "20",
        "--for",
        "0.5",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("node 1 (left) emergency 0x2310"), "{err}");
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.contains("node states at the failure"), "{table}");
    // --reset goes through the fault-reset path of the bring-up on healthy drives too.
    let o = planner(&[
        "drive",
        "check",
        "missions/scorpion2-cia402.yaml",
        "--reset",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = planner(&["drive", "check", "missions/receipt-2x1-steel.yaml"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("drive.plugin is sim"),
        "{err}"
    );
}
