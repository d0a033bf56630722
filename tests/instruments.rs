//! Real instruments' back ends against their wire-level simulators: the Cygnus thickness gauge
//! on a pseudo-terminal. A whole mission runs with each and gives the `sim-ut` probe's results
//! within the instrument's resolution; each of the instrument's faults stops a run safely, named.

use crate::common::{
    assert_safe_stop, completed, mission_file, root, run_mission, scratch, summary,
};
use std::collections::BTreeMap;
use std::path::Path;

fn cygnus_mission() -> String {
    std::fs::read_to_string(root().join("missions/cygnus-gauges.yaml")).unwrap()
}

/// `gauges.csv` by gauge id: thickness, mm (none when rejected), readings, the rejection.
fn gauges(dir: &Path) -> BTreeMap<String, (Option<f64>, Option<u32>, String)> {
    planner_records::read_rows::<planner_records::rows::GaugeRow>(&dir.join("gauges.csv"))
        .unwrap()
        .into_iter()
        .map(|(_, g)| {
            (
                g.id,
                (
                    g.thickness_mm.map(|t| t.get()),
                    g.readings,
                    g.rejected.unwrap_or_default(),
                ),
            )
        })
        .collect()
}

/// The survey with the gauge on its pseudo-terminal reads what the simulator's own probe
/// reads, gauge for gauge, within the gauge's display resolution (0.05 mm at 6400 m/s) and the
/// plate's noise; every gauge is the median of the dwell's 12 readings (3 s at 4 a second),
/// and the lamination under G7 reads at its depth.
#[test]
fn a_gauge_survey_with_the_cygnus_reads_what_the_simulated_probe_reads() {
    let text = cygnus_mission();
    let cygnus = scratch("instruments", "cygnus");
    let o = run_mission(&mission_file("instruments", "cygnus", &text), &cygnus);
    assert!(completed(&o), "{}", String::from_utf8_lossy(&o.stderr));
    let config = "  plugin: cygnus\n  config:\n    port: sim\n    # A dwell of 3 s gives 12 readings: at least 6 valid, within 0.3 mm of each other.\n    min_readings: 6\n    max_spread_mm: 0.3\n";
    assert!(text.contains(config));
    let sim_ut = text.replace(config, "  plugin: sim-ut\n");
    let reference = scratch("instruments", "sim-ut");
    let o = run_mission(&mission_file("instruments", "sim-ut", &sim_ut), &reference);
    assert!(completed(&o), "{}", String::from_utf8_lossy(&o.stderr));

    let (got, want) = (gauges(&cygnus), gauges(&reference));
    assert_eq!(got.len(), 12);
    assert_eq!(
        got.keys().collect::<Vec<_>>(),
        want.keys().collect::<Vec<_>>()
    );
    for (id, (t, n, why)) in &got {
        let t = t.unwrap_or_else(|| panic!("{id} rejected: {why}"));
        let w = want[id].0.unwrap();
        assert!(
            (t - w).abs() < 0.1,
            "{id}: {t} mm by the gauge, {w} mm by sim-ut"
        );
        assert_eq!(*n, Some(12), "{id}");
    }
    assert!((got["G7"].0.unwrap() - 6.0).abs() < 0.1, "{:?}", got["G7"]);
    let s = summary(&cygnus);
    assert_eq!(s["gauges"]["taken"], 12, "{}", s["gauges"]);
}

/// A gauge whose dwell gets no valid reading (coupling lost) is recorded as not measured, with
/// why, and the run goes on; the verdict does not claim the thickness there.
#[test]
fn a_gauge_without_readings_is_recorded_as_not_measured_and_the_run_goes_on() {
    // G8, the first gauge, is taken from about 47 s to 50 s.
    let text = cygnus_mission().replace(
        "    port: sim\n",
        "    port: sim\n    sim: {no_readings_s: [40, 52], garbage_every: 3, imperial: true}\n",
    );
    let out = scratch("instruments", "no-readings");
    let o = run_mission(&mission_file("instruments", "no-readings", &text), &out);
    assert!(completed(&o), "{}", String::from_utf8_lossy(&o.stderr));
    let g = gauges(&out);
    let (t, _, why) = &g["G8"];
    assert!(t.is_none(), "{:?}", g["G8"]);
    assert!(
        why.contains("0 valid readings") && why.contains("without a reading"),
        "{why}"
    );
    // The others read through the line noise, in inches.
    let read = g.values().filter(|v| v.0.is_some()).count();
    assert_eq!(read, 11, "{g:?}");
    let e: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("evaluation.json")).unwrap())
            .unwrap();
    let reasons = e["verdict"]["reasons"].to_string();
    assert!(reasons.contains("gauge G8 was not measured"), "{reasons}");
    assert_ne!(e["verdict"]["status"], "meets");
    let log = std::fs::read_to_string(out.join("log.txt")).unwrap();
    assert!(log.contains("gauge G8 not measured"), "{log}");
    assert_eq!(summary(&out)["gauges"]["taken"], 11);
}

/// The gauge's line falling silent stops the run safely, the fault named.
#[test]
fn a_silent_gauge_line_stops_the_run_safely() {
    let text = cygnus_mission().replace(
        "    port: sim\n",
        "    port: sim\n    sim: {silent_after_s: 30}\n",
    );
    let out = scratch("instruments", "silent");
    let o = run_mission(&mission_file("instruments", "silent", &text), &out);
    let s = assert_safe_stop(&o, &out, "plugin-fault", "silent");
    let t = s["stop"]["time_s"].as_f64().unwrap();
    assert!((30.75..=31.5).contains(&t), "stopped at {t} s");
    assert!(s["stop"]["message"].as_str().unwrap().contains("/dev/pts/"));
}

/// A spot gauge cannot take line scans: the receipt example with the Cygnus is refused before
/// anything moves.
#[test]
fn a_mission_that_scans_lines_is_refused_with_a_spot_gauge_before_moving() {
    let text = std::fs::read_to_string(root().join("missions/receipt-2x1-steel.yaml"))
        .unwrap()
        .replace(
            "  plugin: sim-ut\n",
            "  plugin: cygnus\n  config: {port: sim}\n",
        );
    let out = scratch("instruments", "scans");
    let o = run_mission(&mission_file("instruments", "scans", &text), &out);
    let s = assert_safe_stop(&o, &out, "plugin-fault", "takes no line scans");
    assert_eq!(s["legs_done"], 0, "{s}");
    let track = std::fs::read_to_string(out.join("track.csv")).unwrap();
    assert_eq!(track.lines().count(), 1, "nothing driven: {track}");
}

/// `planner probe check` opens the gauge alone, says what its packets say, takes readings
/// over the dwell at the wall clock's pace, and moves nothing; a missing device is named.
#[test]
fn probe_check_reports_the_gauge_and_takes_readings() {
    let m = root().join("missions/cygnus-gauges.yaml");
    let o = crate::common::planner(&[
        "probe",
        "check",
        m.to_str().unwrap(),
        "--readings",
        "2",
        "--dwell",
        "1.6",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["probe"], "cygnus");
    assert!(
        v["describe"]["device"]
            .as_str()
            .unwrap()
            .starts_with("/dev/pts/"),
        "{v}"
    );
    assert!(
        v["describe"]["gauge"]
            .as_str()
            .unwrap()
            .contains("Mark 2+, high resolution, mm"),
        "{v}"
    );
    let g = v["gauges"].as_array().unwrap();
    assert_eq!(g.len(), 2);
    for r in g {
        assert!(
            (r["thickness_mm"].as_f64().unwrap() - 12.0).abs() < 0.1,
            "{r}"
        );
        assert!(r["readings"].as_u64().unwrap() >= 6, "{r}");
    }
    assert_eq!(
        v["scans"].as_array().unwrap().len(),
        0,
        "a gauge takes no line scans"
    );

    let text = cygnus_mission().replace("    port: sim\n", "    port: /dev/ttyNOPE7\n");
    let m = mission_file("instruments", "no-port", &text);
    let o = crate::common::planner(&["probe", "check", m.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("/dev/ttyNOPE7"),
        "{err}"
    );
}
