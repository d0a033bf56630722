//! Real instruments' back ends against their wire-level simulators: the Cygnus thickness gauge
//! on a pseudo-terminal. A whole mission runs with each and gives the `sim-ut` probe's results
//! within the instrument's resolution; each of the instrument's faults stops a run safely, named.

use crate::common::{
    assert_safe_stop, completed, mission_file, root, run_mission, scratch, summary,
};
use std::collections::BTreeMap;
use std::path::Path;

/// A run's results.nde read back: the Setup, and a dataset of a group by id, with its shape.
struct Nde(hdf5_pure::File, serde_json::Value);

impl Nde {
    fn open(dir: &Path) -> Nde {
        let f = hdf5_pure::File::open(dir.join("results.nde")).expect("results.nde opens");
        let setup = f.dataset("Public/Setup").unwrap().read_string().unwrap();
        let setup: serde_json::Value = serde_json::from_str(&setup[0]).unwrap();
        let props = f.dataset("Properties").unwrap().read_string().unwrap();
        let props: serde_json::Value = serde_json::from_str(&props[0]).unwrap();
        assert_eq!(props["file"]["formatVersion"], "4.3.0");
        assert_eq!(setup["scenario"], "General Mapping");
        Nde(f, setup)
    }

    fn path(&self, group: usize, id: usize) -> String {
        self.1["groups"][group]["datasets"][id]["path"]
            .as_str()
            .unwrap()
            .trim_start_matches('/')
            .to_string()
    }

    fn f32s(&self, group: usize, id: usize) -> Vec<f32> {
        self.0
            .dataset(&self.path(group, id))
            .unwrap()
            .read_f32()
            .unwrap()
    }

    fn u8s(&self, group: usize, id: usize) -> Vec<u8> {
        self.0
            .dataset(&self.path(group, id))
            .unwrap()
            .read_u8()
            .unwrap()
    }

    /// The row-major cell of plate position (x, y), mm.
    fn cell(&self, x_mm: f64, y_mm: f64) -> usize {
        let d = &self.1["dataMappings"][0]["discreteGrid"]["dimensions"];
        let res = d[0]["resolution"].as_f64().unwrap();
        let nv = d[1]["quantity"].as_u64().unwrap() as usize;
        (x_mm / 1e3 / res).round() as usize * nv + (y_mm / 1e3 / res).round() as usize
    }
}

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
    // The .nde holds each gauge's thickness as a sound path time where the gauge was taken.
    let nde = Nde::open(&cygnus);
    let (time, status) = (nde.f32s(1, 0), nde.u8s(1, 1));
    assert_eq!(status.iter().filter(|s| **s == 1).count(), 12);
    for (_, g) in
        planner_records::read_rows::<planner_records::rows::GaugeRow>(&cygnus.join("gauges.csv"))
            .unwrap()
    {
        let c = nde.cell(g.x_mm.get(), g.y_mm.get());
        let t = g.thickness_mm.unwrap().get();
        assert_eq!(status[c], 1);
        assert!(
            (f64::from(time[c]) - 2.0 * t / 1e3 / 5920.0).abs() < 1e-12,
            "{}: {} s for {t} mm",
            g.id,
            time[c]
        );
    }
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

/// `planner probe check --json` of an example mission: its answer.
fn probe_check(mission: &str, readings: &str, dwell: &str) -> serde_json::Value {
    let m = root().join(format!("missions/{mission}.yaml"));
    let o = crate::common::planner(&[
        "probe",
        "check",
        m.to_str().unwrap(),
        "--readings",
        readings,
        "--dwell",
        dwell,
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// `planner probe check` opens the gauge alone, says what its packets say, takes readings
/// over the dwell at the wall clock's pace, and moves nothing; a missing device is named.
#[test]
fn probe_check_reports_the_gauge_and_takes_readings() {
    let v = probe_check("cygnus-gauges", "2", "1.6");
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

fn peak_mission() -> String {
    std::fs::read_to_string(root().join("missions/peak-line-scans.yaml")).unwrap()
}

/// The evaluation's indications: position, extents, depth (mm) and amplitude (%).
fn indications(dir: &Path) -> Vec<[f64; 6]> {
    let e: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("evaluation.json")).unwrap())
            .unwrap();
    e["indications"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| {
            [
                "x_mm",
                "y_mm",
                "extent_x_mm",
                "extent_y_mm",
                "depth_mm",
                "amplitude_percent",
            ]
            .map(|k| i[k].as_f64().unwrap())
        })
        .collect()
}

/// The receipt example scanned with the MicroPulse over TCP (its A-scans computed from the
/// simulated plate, digitised, sent as binary messages and gated by the back end) finds the
/// lamination the `sim-ut` probe finds, sized alike: within 5 mm in position and extent,
/// 0.1 mm in depth, 3 % in amplitude; the back wall's time gives the gauges.
#[test]
fn line_scans_with_the_micropulse_find_what_the_simulated_probe_finds() {
    // The line over the lamination and the edge lines; without follow-ups (a third of the
    // time) the lamination is sized along the line.
    let text = peak_mission()
        .replace(
            "  line_ratios: [0.25, 0.5, 0.75]\n",
            "  line_ratios: [0.5]\n",
        )
        .replace("  min_coverage_percent: 10\n", "")
        .replace("acceptance:\n", "acceptance:\n  follow_up: false\n");
    let block = text
        .split("probe:\n")
        .nth(1)
        .unwrap()
        .split("  # A flat")
        .next()
        .unwrap();
    let sim_ut = text.replace(block, "  plugin: sim-ut\n");
    let (peak, reference) = (
        scratch("instruments", "peak"),
        scratch("instruments", "peak-ref"),
    );
    let (mp, mr) = (
        mission_file("instruments", "peak", &text),
        mission_file("instruments", "peak-ref", &sim_ut),
    );
    let (a, b) = std::thread::scope(|s| {
        let a = s.spawn(|| run_mission(&mp, &peak));
        let b = s.spawn(|| run_mission(&mr, &reference));
        (a.join().unwrap(), b.join().unwrap())
    });
    assert!(completed(&a), "{}", String::from_utf8_lossy(&a.stderr));
    assert!(completed(&b), "{}", String::from_utf8_lossy(&b.stderr));
    let (got, want) = (indications(&peak), indications(&reference));
    assert_eq!(got.len(), want.len(), "{got:?} vs {want:?}");
    assert!(!got.is_empty());
    for (g, w) in got.iter().zip(&want) {
        for k in 0..4 {
            assert!((g[k] - w[k]).abs() < 5.0, "{g:?} vs {w:?}");
        }
        assert!(
            (g[4] - w[4]).abs() < 0.1 && (g[5] - w[5]).abs() < 3.0,
            "{g:?} vs {w:?}"
        );
    }
    let (s, r) = (summary(&peak), summary(&reference));
    assert_eq!(s["gauges"]["taken"], r["gauges"]["taken"]);
    // The follow-ups are laid around the indication as each probe sized it.
    let cover = |v: &serde_json::Value| v["coverage"]["achieved_percent"].as_f64().unwrap();
    assert!(
        (cover(&s) - cover(&r)).abs() < 0.1,
        "{} vs {}",
        cover(&s),
        cover(&r)
    );
    let mean = |v: &serde_json::Value| v["gauges"]["mean_thickness_mm"].as_f64().unwrap();
    assert!(
        (mean(&s) - mean(&r)).abs() < 0.05,
        "{} vs {}",
        mean(&s),
        mean(&r)
    );
    // Every sample timed the back wall where it was seen.
    let rows =
        planner_records::read_rows::<planner_records::rows::ScanRow>(&peak.join("scans.csv"))
            .unwrap();
    let timed = rows
        .iter()
        .filter(|(_, r)| r.thickness_mm.is_some())
        .count();
    assert!(timed * 10 > rows.len() * 9, "{timed} of {}", rows.len());
}

/// Each of the MicroPulse's faults stops the run safely, named in summary.json.
#[test]
fn each_micropulse_fault_stops_the_run_safely_named() {
    let cases = [
        ("disconnect_after_s", "closed the connection"),
        ("short_message_at_s", "a short message"),
        ("error_at_s", "answered error 'F'"),
        ("garbage_at_s", "malformed message"),
        ("silent_after_s", "no answer within"),
    ];
    std::thread::scope(|s| {
        for (fault, says) in cases {
            s.spawn(move || {
                let text = peak_mission().replace(
                    "    address: sim\n",
                    &format!("    address: sim\n    timeout_ms: 300\n    sim: {{{fault}: 60}}\n"),
                );
                let out = scratch("instruments", fault);
                let o = run_mission(&mission_file("instruments", fault, &text), &out);
                let s = assert_safe_stop(&o, &out, "plugin-fault", says);
                assert!(
                    s["stop"]["message"]
                        .as_str()
                        .unwrap()
                        .contains("MicroPulse at 127.0.0.1:"),
                    "{fault}: {}",
                    s["stop"]
                );
                let t = s["stop"]["time_s"].as_f64().unwrap();
                assert!((60.0..61.0).contains(&t), "{fault}: stopped at {t} s");
            });
        }
    });
}

/// Samples taken with the coupling lost hold no data: they are marked, cover nothing and size
/// nothing, so the run's coverage is short by them and says so.
#[test]
fn samples_without_coupling_are_marked_and_cover_nothing() {
    let text = peak_mission()
        .replace(
            "    address: sim\n",
            "    address: sim\n    sim: {coupling_lost_s: [100, 110]}\n",
        )
        .replace(
            "  line_ratios: [0.25, 0.5, 0.75]\n",
            "  line_ratios: [0.25]\n",
        )
        .replace(
            "  gauge_ratios: [0.25, 0.5, 0.75]\n",
            "  gauge_ratios: []\n",
        )
        .replace("  min_coverage_percent: 10\n", "");
    let out = scratch("instruments", "coupling");
    let o = run_mission(&mission_file("instruments", "coupling", &text), &out);
    assert!(completed(&o), "{}", String::from_utf8_lossy(&o.stderr));
    let rows = planner_records::read_rows::<planner_records::rows::ScanRow>(&out.join("scans.csv"))
        .unwrap();
    let lost: Vec<_> = rows.iter().filter(|(_, r)| r.coupling_lost).collect();
    assert!(
        lost.len() >= 90 && lost.len() <= 101,
        "{} samples without coupling",
        lost.len()
    );
    assert!(
        lost.iter()
            .all(|(_, r)| (99.5..=110.5).contains(&r.time_s.get()))
    );
    assert!(
        lost.iter()
            .all(|(_, r)| r.thickness_mm.is_none() && r.indication_depth_mm.is_none())
    );
    let e: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("evaluation.json")).unwrap())
            .unwrap();
    assert_eq!(
        e["indications"].as_array().unwrap().len(),
        0,
        "a lost back wall is not a flaw"
    );
    let reasons = e["verdict"]["reasons"].to_string();
    assert!(reasons.contains("coverage short"), "{reasons}");
    // In the .nde, the decoupled cells say so and hold no values; the others hold the
    // sample's back wall and thickness.
    let nde = Nde::open(&out);
    let (status, peak, time) = (nde.u8s(0, 4), nde.f32s(0, 2), nde.f32s(0, 3));
    for (_, r) in &rows {
        let c = nde.cell(r.x_mm.get(), r.y_mm.get());
        if r.coupling_lost {
            assert!(status[c] == 8 || status[c] == 1, "{c}: {}", status[c]);
        } else {
            assert_eq!(status[c], 1, "{c}");
        }
    }
    assert!(status.iter().filter(|s| **s == 8).count() >= 80);
    let data = status.iter().filter(|s| **s == 1).count();
    assert!(data > 500, "{data} cells with data");
    for c in (0..status.len()).filter(|c| status[*c] == 8) {
        assert_eq!((peak[c], time[c]), (0.0, 0.0), "{c}");
    }
    let timed = (0..status.len())
        .filter(|c| status[*c] == 1 && (f64::from(time[*c]) * 5920.0 / 2.0 - 0.012).abs() < 0.000_2)
        .count();
    assert!(
        timed * 10 > data * 9,
        "{timed} of {data} cells time a 12 mm back wall"
    );
}

/// `planner probe check` on the MicroPulse: the set-up sent, a gauge of A-scans, a few samples.
#[test]
fn probe_check_fires_the_micropulse() {
    let v = probe_check("peak-line-scans", "1", "0.2");
    assert_eq!(v["probe"], "peak");
    assert!(
        v["describe"]["set-up"]
            .as_str()
            .unwrap()
            .starts_with("3 commands sent"),
        "{v}"
    );
    assert!(
        (v["gauges"][0]["thickness_mm"].as_f64().unwrap() - 12.0).abs() < 0.15,
        "{v}"
    );
    let scans = v["scans"].as_array().unwrap();
    assert_eq!(scans.len(), 5);
    assert!(
        scans
            .iter()
            .all(|s| s["back_wall_percent"].as_f64().unwrap() > 90.0),
        "{v}"
    );
}
