//! `planner run` end to end in simulation: the whole example mission, then the fault cases
//! (frames going blank mid-leg, a drive that stops answering, polished aluminium), each a safe
//! stop with everything recorded so far kept.

use crate::common::{
    assert_safe_stop, mission_file, planner, root, run_mission as run, scratch, summary,
};
use planner_exec::clock::SimClock;

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn out_dir(name: &str) -> PathBuf {
    scratch("run", name)
}

fn csv_rows(path: &Path) -> Vec<Vec<String>> {
    // The records' own reader: quoted fields (a refusal's reason) and rows of unequal length
    // (an error) as the format has them.
    planner_records::read_rows::<Vec<String>>(path)
        .unwrap()
        .into_iter()
        .map(|(_, row)| row)
        .collect()
}

/// The example mission with `simulation` settings replaced.
fn variant(name: &str, simulation: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join("missions/receipt-2x1-steel.yaml")).unwrap();
    let cut = text.find("\nsimulation:").unwrap();
    mission_file(
        "run",
        name,
        &format!("{}\nsimulation:\n{simulation}", &text[..cut]),
    )
}

#[test]
fn the_example_mission_runs_end_to_end_and_reports() {
    let out = out_dir("e2e");
    let o = run(&root().join("missions/receipt-2x1-steel.yaml"), &out);
    // Completed; the exit code is the verdict's: its plate has a rejectable indication (5).
    let s = summary(&out);
    let e = planner_records::EvaluationDoc::read(&out.join("evaluation.json")).unwrap();
    assert_eq!(
        (
            o.status.code(),
            e.verdict.status.as_str(),
            s["verdict"]["status"].as_str()
        ),
        (Some(5), "does-not-meet", Some("does-not-meet")),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // The terminal summary: a few lines, the verdict first.
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.starts_with("receipt-2x1-steel: DOES NOT MEET EN 10160 S1/E1"),
        "{text}"
    );
    assert!(text.lines().count() <= 16, "{text}");
    assert_eq!(s["indications"].as_u64(), Some(e.indications.len() as u64));
    let plan: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
    // Every planned scan leg driven.
    assert_eq!(s["completed"], true, "{}", s["stop"]);
    assert_eq!(s["legs_done"], s["legs_total"]);
    assert_eq!(s["scan_legs_done"], plan["totals"]["scan_legs"]);
    // Never off the plate, never inside the clearance (true footprint, 20 mm minimum).
    let t = &s["truth"];
    assert_eq!(t["left_plate"], false);
    assert!(
        t["min_clearance_mm"].as_f64().unwrap() >= 20.0,
        "min clearance {}",
        t["min_clearance_mm"]
    );
    // Accuracy against truth (seeded): mean |cross-track error| within 3 mm, with margin.
    assert!(
        t["cross_track_error_mm"]["mean_abs"].as_f64().unwrap() <= 0.7 * 3.0,
        "{}",
        t["cross_track_error_mm"]
    );
    assert!(t["edge_estimate_error_mm"]["rmse"].as_f64().unwrap() <= 2.0);
    // Gauges recorded at the planned points within 10 mm (true probe position).
    let gauges = csv_rows(&out.join("gauges.csv"));
    assert_eq!(gauges.len(), 15);
    for g in &gauges {
        let f = |i: usize| g[i].parse::<f64>().unwrap();
        let (px, py, tx, ty) = (f(6), f(7), f(8), f(9));
        assert!(
            (px - tx).hypot(py - ty) <= 10.0,
            "gauge {} taken {:.1} mm from its planned point",
            g[0],
            (px - tx).hypot(py - ty)
        );
        assert!((f(3) - 12.0).abs() < 0.3, "thickness {}", g[3]);
    }
    // The lamination under the middle line is found.
    assert!(s["indications"].as_u64().unwrap() > 0);
    let scans = csv_rows(&out.join("scans.csv"));
    assert!(
        scans.iter().any(|r| r[6] == "6.00"),
        "an indication at 6 mm depth"
    );
    // Coverage achieved close to planned, plus what the follow-up squares around the two flaws
    // add (about 1 % of this plate).
    let (a, p) = (
        s["coverage"]["achieved_percent"].as_f64().unwrap(),
        s["coverage"]["planned_percent"].as_f64().unwrap(),
    );
    assert!(a > 0.95 * p && a < 1.15 * p, "achieved {a} vs planned {p}");
    // The report files exist and parse.
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.starts_with("<!doctype html>") && html.contains("<svg") && html.contains("G15"));
    // `planner plan`'s estimate of the recording holds for the run (one image in ten), over the
    // run's own length (the follow-ups around the flaws lengthen it past the plan's).
    let m = planner_mission::load(&root().join("missions/receipt-2x1-steel.yaml")).unwrap();
    let estimate = planner_telemetry::recording::estimated_bytes(
        s["run_time_s"].as_f64().unwrap(),
        m.control.rate_hz,
        m.recording.depth_image_every,
    );
    let size = std::fs::metadata(out.join("run.mcap")).unwrap().len() as f64;
    assert!(
        (size / estimate - 1.0).abs() < 0.25,
        "run.mcap {size} bytes, estimated {estimate}"
    );
    // The record an inspector signs comes first; a simulated run says so.
    let record = html.find("Inspection record").unwrap();
    assert!(html.find("The run").unwrap() > record);
    for want in [
        "SIMULATED RUN (camera, drive, probe simulated)",
        "simulated flaw detector (planner sim-ut)",
        "reference 42 dB, scanning 48 dB",
        "tolerance −0.30/+1.00 mm: every reading within",
        "<td>west edge zone</td><td>0</td>",
        "positions in mm from the datum corner",
        "@page{size:A4",
    ] {
        assert!(html.contains(want), "report.html lacks {want:?}");
    }
    // `planner pdf` never writes over a file, and names a printer that fails.
    std::fs::write(out.join("report.pdf"), "kept").unwrap();
    let o = planner(&["pdf", out.to_str().unwrap()]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(
        std::fs::read_to_string(out.join("report.pdf")).unwrap(),
        "kept"
    );
    std::fs::remove_file(out.join("report.pdf")).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_planner"))
        .args(["pdf", out.to_str().unwrap()])
        .env("PLANNER_CHROMIUM", "/bin/false")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("/bin/false could not print"), "{err}");
    assert!(!out.join("report.pdf").exists());
    let track = csv_rows(&out.join("track.csv"));
    assert!(track.len() > 1000);
    assert!(
        track.iter().all(|r| r.len() == 21),
        "every track row has 21 columns"
    );
    assert!(
        std::fs::read_to_string(out.join("log.txt"))
            .unwrap()
            .contains("end: completed")
    );
}

#[test]
fn frames_going_blank_mid_leg_stop_the_crawler_and_keep_the_data() {
    let m = variant("blank", "  seed: 1\n  blank_frames_after_s: 60\n");
    let out = out_dir("blank");
    let s = assert_safe_stop(
        &run(&m, &out),
        &out,
        "localization-lost",
        "consecutive frames refused",
    );
    assert_eq!(s["stop"]["part"], "localizer");
    let t = s["stop"]["time_s"].as_f64().unwrap();
    assert!((60.0..64.0).contains(&t), "stopped at {t} s");
    // What was recorded before the stop is all there.
    let track = csv_rows(&out.join("track.csv"));
    // 60 s at 10 Hz, less the ticks spent standing at gauges (not tracked).
    assert!(track.len() >= 400, "{} track rows", track.len());
    assert!(!csv_rows(&out.join("gauges.csv")).is_empty());
    assert!(
        std::fs::read_to_string(out.join("report.html"))
            .unwrap()
            .contains("localization-lost")
    );
}

#[test]
fn a_drive_that_stops_answering_is_a_safe_stop() {
    let m = variant("silent", "  seed: 1\n  drive_silent_after_s: 45\n");
    let out = out_dir("silent");
    let s = assert_safe_stop(&run(&m, &out), &out, "drive-fault", "stopped answering");
    assert_eq!(s["stop"]["part"], "drive");
    let t = s["stop"]["time_s"].as_f64().unwrap();
    assert!((45.0..47.0).contains(&t), "stopped at {t} s");
}

#[test]
fn polished_aluminium_is_refused_rather_than_driven_blind() {
    let m = variant("alu", "  seed: 1\n  profile: aluminium-218lux\n");
    let out = out_dir("alu");
    let s = assert_safe_stop(&run(&m, &out), &out, "localization-lost", "refused");
    assert_eq!(s["legs_done"], 0);
    assert_eq!(s["frames"]["localized"], 0);
    assert_eq!(s["frames"]["refused"], s["frames"]["total"]);
}

#[test]
fn the_e_stop_path_halts_the_run() {
    use std::sync::atomic::Ordering;
    let opts = planner_exec::RunOptions::default();
    let flag = opts.estop.clone();
    // Press the e-stop once the crawler has driven 100 mm.
    let (r, _, _, _, out) = run_with("estop", &mut SimClock::default(), &opts, &mut |p| {
        if p.driven > 0.1 {
            flag.store(true, Ordering::Relaxed);
        }
    });
    assert_eq!(r.stop.kind, "e-stop");
    assert_eq!(r.legs_done, 0);
    assert!(r.path.len() > 10, "the track up to the stop is kept");
    assert!(
        std::fs::read_to_string(out.join("log.txt"))
            .unwrap()
            .contains("STOP (e-stop)")
    );
}

/// An observer that keeps the mission's phases and counts ticks.
#[derive(Default)]
struct Phases(std::rc::Rc<std::cell::RefCell<(Vec<&'static str>, usize)>>);

impl planner_exec::telemetry::Telemetry for Phases {
    fn name(&self) -> String {
        "phases".into()
    }
    fn tick(&mut self, _: &planner_exec::telemetry::Tick<'_>) {
        self.0.borrow_mut().1 += 1;
    }
    fn mission(&mut self, _: f64, s: &planner_exec::telemetry::MissionState<'_>) {
        let mut p = self.0.borrow_mut();
        if p.0.last() != Some(&s.phase.as_str()) {
            p.0.push(s.phase.as_str());
        }
    }
    fn close(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// Runs the example mission on `clock` with `opts`, `progress` watching, and an observer of
/// its phases.
fn run_with(
    name: &str,
    clock: &mut dyn planner_exec::clock::Clock,
    opts: &planner_exec::RunOptions,
    progress: &mut dyn FnMut(&planner_exec::Progress),
) -> (
    planner_exec::RunResult,
    planner_sdk::DriveStatus,
    Vec<&'static str>,
    usize,
    std::path::PathBuf,
) {
    use planner_exec::{backends, records::Recorder};
    let m = planner_mission::load(&root().join("missions/receipt-2x1-steel.yaml")).unwrap();
    let plan = planner_plan::plan(&m);
    let out = out_dir(name);
    let mut rec = Recorder::create(&out).unwrap();
    let phases = Phases::default();
    let seen = phases.0.clone();
    rec.observe(Box::new(phases));
    let mut b = backends::build(&m).unwrap();
    let r = planner_exec::run(&plan, &mut b, &mut rec, clock, opts, progress);
    rec.close_observers(r.stop.time_s).unwrap();
    let (p, ticks) = seen.borrow().clone();
    let drive = b
        .drive
        .call("status", std::time::Duration::from_secs(5), |d| d.status())
        .unwrap();
    (r, drive, p, ticks, out)
}

#[test]
fn a_stop_command_brakes_the_crawler_rather_than_quick_stopping_it() {
    use std::sync::atomic::Ordering;
    let opts = planner_exec::RunOptions::default();
    let flag = opts.stop.clone();
    let (r, drive, phases, ticks, out) =
        run_with("stop-command", &mut SimClock::default(), &opts, &mut |p| {
            if p.driven > 0.1 {
                flag.store(true, Ordering::Relaxed);
            }
        });
    assert_eq!(r.stop.kind, "stop-command", "{:?}", r.stop);
    assert_eq!(r.legs_done, 0);
    assert!(
        ticks > 10 && r.path.len() == ticks,
        "the track up to the stop is kept"
    );
    // The drive was told to stop on its ramps, not e-stopped: it is still enabled.
    assert_eq!(drive, planner_sdk::DriveStatus::Ready);
    assert_eq!(phases, ["running", "stopped"]);
    let log = std::fs::read_to_string(out.join("log.txt")).unwrap();
    assert!(log.contains("STOP (stop-command) on leg 1"), "{log}");
}

#[test]
fn a_run_told_to_wait_for_start_keeps_the_drive_disabled_until_then() {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, Ordering};
    // Stopped while waiting: nothing was enabled, nothing moved.
    let opts = planner_exec::RunOptions {
        start: Some(Arc::new(AtomicBool::new(false))),
        ..Default::default()
    };
    let stop = opts.stop.clone();
    let stopper = std::thread::spawn(move || {
        std::thread::sleep(std::time::Duration::from_millis(300));
        stop.store(true, Ordering::Relaxed);
    });
    let (r, drive, phases, ticks, out) =
        run_with("wait-stopped", &mut SimClock::default(), &opts, &mut |_| {});
    stopper.join().unwrap();
    assert_eq!(r.stop.kind, "stop-command");
    assert_eq!((ticks, r.frames, r.legs_done), (0, 0, 0));
    assert_eq!(drive, planner_sdk::DriveStatus::Stopped, "never enabled");
    assert_eq!(phases, ["waiting", "stopped"]);
    assert!(
        std::fs::read_to_string(out.join("log.txt"))
            .unwrap()
            .contains("waiting for a start command")
    );

    // Started from another thread, on the wall clock: the run goes from its first tick, and its
    // mission time counts from the start command, not from when it began waiting.
    let start = Arc::new(AtomicBool::new(false));
    let opts = planner_exec::RunOptions {
        start: Some(start.clone()),
        ..Default::default()
    };
    let starter = std::thread::spawn(move || {
        std::thread::sleep(std::time::Duration::from_millis(200));
        start.store(true, Ordering::Relaxed);
    });
    let estop = opts.estop.clone();
    let mut clock = planner_exec::clock::WallClock::default();
    let (r, _, phases, ticks, out) = run_with("wait-started", &mut clock, &opts, &mut |p| {
        if p.driven > 0.05 {
            estop.store(true, Ordering::Relaxed);
        }
    });
    starter.join().unwrap();
    assert_eq!(r.stop.kind, "e-stop");
    assert!(ticks > 5);
    assert_eq!(phases, ["waiting", "running", "stopped"]);
    assert!(r.waited_s >= 0.2, "waited {} s", r.waited_s);
    let track = std::fs::read_to_string(out.join("track.csv")).unwrap();
    let stamps: Vec<f64> = track
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(stamps[0] > r.waited_s, "first tick at {} s", stamps[0]);
    // The stop is stamped on the run's clock, which began with the wait.
    assert!(
        (r.waited_s + r.run_time_s - r.stop.time_s).abs() < 1e-9,
        "waited {} s + ran {} s, stopped at {} s",
        r.waited_s,
        r.run_time_s,
        r.stop.time_s
    );
}

#[test]
fn an_indication_gets_a_follow_up_scan_that_finds_its_boundary() {
    // A578 §7.3 on the example plate: a square rastered around the lamination at (1200, 500) mm
    // right after the leg that found it.
    let text = std::fs::read_to_string(root().join("missions/receipt-2x1-steel.yaml")).unwrap();
    let text = text.replace(
        "  complete_loss_percent: 95\n",
        "  complete_loss_percent: 95\n  follow_up: true\n",
    );
    assert!(text.contains("follow_up: true"));
    let m = mission_file("run", "followup", &text);
    let out = out_dir("followup");
    let o = run(&m, &out);
    assert!(
        crate::common::completed(&o),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let s = summary(&out);
    let inserted = s["follow_up_legs"]["inserted"].as_u64().unwrap();
    assert!(inserted >= 6, "{inserted} follow-up legs");
    assert_eq!(s["follow_up_legs"]["driven"], inserted);
    let log = std::fs::read_to_string(out.join("log.txt")).unwrap();
    assert!(log.contains("follow-up scan queued") && log.contains("(scan, follow-up)"));
    // Scanned right after the leg that found it, the rest of the mission re-planned after it:
    // every planned scan line and gauge still done, and the crawler never off the plate.
    let queued = log.find("follow-up scan queued").unwrap();
    let first_follow = log.find("(scan, follow-up)").unwrap();
    assert!(
        log[queued..first_follow].matches("] leg ").count() <= 1,
        "the follow-up comes right after the leg that found it"
    );
    assert!(log.contains("legs re-planned after them"));
    assert_eq!(s["completed"], true);
    assert_eq!(s["scan_legs_done"], s["scan_legs_total"]);
    assert_eq!(s["gauges"]["taken"], 15);
    assert_eq!(s["legs_done"], s["legs_total"]);
    assert_eq!(s["truth"]["left_plate"], false);
    // The boundary: crossed by several raster lines, the 40 mm lamination's extent across the
    // lines is measured by the 6 dB drop (within the beam's blur of a flaw this near its 35 mm
    // size), not one strip's 30 mm; its area (outline, or equivalent reflector: it is barely
    // larger than the beam) rejects it at S1 as the true 1257 mm² does.
    let e = planner_records::EvaluationDoc::read(&out.join("evaluation.json")).unwrap();
    let lam = e
        .indications
        .iter()
        .find(|i| (i.x_mm - 1200.0).abs() < 20.0 && (i.y_mm - 500.0).abs() < 20.0)
        .unwrap_or_else(|| panic!("{:?}", e.indications));
    assert!(lam.extent_y_mm > 35.0 && lam.extent_y_mm < 60.0, "{lam:?}");
    assert!(lam.area_mm2 > 1000.0 && lam.area_mm2 < 2500.0, "{lam:?}");
    // report.json carries the same evaluation, read back as typed as evaluation.json.
    let r = planner_records::ReportDoc::read(&out.join("report.json")).unwrap();
    assert_eq!(r.evaluation, e);
    assert_eq!(r.format, planner_records::REPORT_FORMAT);
    assert_eq!(
        r.plate.measured_min_thickness_mm,
        e.thickness.as_ref().map(|t| t.min_mm)
    );
    assert!(
        std::fs::read_to_string(out.join("report.html"))
            .unwrap()
            .contains("Follow-up scans")
    );
}

#[test]
fn ctrl_c_and_sigterm_stop_the_run_and_keep_the_records() {
    // SIGTERM is what systemd, docker and supervisors send; SIGHUP a closed terminal.
    for (signal, name) in [("-INT", "SIGINT"), ("-TERM", "SIGTERM"), ("-HUP", "SIGHUP")] {
        let out = out_dir(&format!("signal{signal}"));
        let mut child = crate::common::spawn_mission(
            &root().join("missions/receipt-2x1-steel.yaml"),
            &out,
            &[],
        );
        // Wait until it is driving (3 s of ticks in the track), then send the signal.
        let track = out.join("track.csv");
        let t0 = std::time::Instant::now();
        while std::fs::read_to_string(&track).map_or(0, |t| t.lines().count()) < 31 {
            assert!(t0.elapsed().as_secs() < 60, "the run never started");
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        let kill = Command::new("kill")
            .args([signal, &child.id().to_string()])
            .status()
            .unwrap();
        assert!(kill.success());
        let status = child.wait().unwrap();
        assert_eq!(status.code(), Some(4), "{name}");
        let s = summary(&out);
        assert_eq!(s["stop"]["kind"], "e-stop", "{name}");
        assert!(
            s["stop"]["message"].as_str().unwrap().contains(name),
            "{name}: {}",
            s["stop"]["message"]
        );
        assert!(csv_rows(&track).len() >= 30);
        assert!(out.join("report.html").exists() && out.join("evaluation.json").exists());
        assert!(
            !out.join("run.lock").exists(),
            "{name}: the lock is released"
        );
        // The recording is closed whole: its summary section reads.
        let bytes = std::fs::read(out.join("run.mcap")).unwrap();
        let m = mcap::Summary::read(&bytes)
            .unwrap()
            .expect("a summary section");
        assert!(m.stats.is_some_and(|st| st.message_count > 0), "{name}");
    }
}

#[test]
fn a_missing_realsense_recording_is_named_before_anything_starts() {
    let text = std::fs::read_to_string(root().join("missions/receipt-2x1-steel.yaml")).unwrap();
    let text = text.replace(
        "  config: {mode: robust}\n",
        "  config: {mode: robust}\n  source: {realsense: {file: recordings/missing.bag}}\n",
    );
    let dir = out_dir("rs-missing-mission");
    std::fs::create_dir_all(&dir).unwrap();
    let m = dir.join("m.yaml");
    std::fs::write(&m, text).unwrap();
    let out = out_dir("rs-missing");
    let o = run(&m, &out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("localization.source") && err.contains("recordings/missing.bag"),
        "{err}"
    );
    assert!(!out.join("summary.json").exists(), "nothing ran");
}

#[test]
fn a_stopped_run_is_never_accepted_on_its_partial_scan() {
    // Stopped at 20 s, before any flaw is reached: the part scanned is clean.
    let m = variant("partial", "  seed: 1\n  blank_frames_after_s: 20\n");
    let out = out_dir("partial");
    let o = run(&m, &out);
    assert_eq!(
        o.status.code(),
        Some(4),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let e = planner_records::EvaluationDoc::read(&out.join("evaluation.json")).unwrap();
    assert_eq!(e.verdict.status, "not-evaluated");
    let v = e.verdict.text.as_str();
    assert!(
        v.starts_with(
            "Not evaluated against EN 10160 S1/E1: the inspection stopped before its end"
        ),
        "{v}"
    );
    // Re-evaluating the folder against another requirement keeps it unevaluated.
    let before = files_of(&out);
    let report = |args: &[&str]| {
        let mut all = vec!["report", out.to_str().unwrap()];
        all.extend_from_slice(args);
        let o = planner(&all);
        // A stopped run is not evaluated, whatever it is held to: exit 6.
        assert_eq!(
            o.status.code(),
            Some(6),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let a578 = ["--standard", "a578", "--level", "C"];
    let text = report(&a578);
    assert!(
        text.contains("NOT EVALUATED against ASTM A578 level C"),
        "{text}"
    );
    assert!(text.contains("written: revision 2"), "{text}");
    // Never an edit of the run: a revision beside it, whole, keeping the inspection's date.
    assert_eq!(files_of(&out), before);
    let rev = out.join("revisions/2");
    let r = planner_records::ReportDoc::read(&rev.join("report.json")).unwrap();
    assert_eq!(r.revision.number, 2);
    assert_eq!(r.date_utc, summary(&out)["started_utc"].as_str().unwrap());
    assert_eq!(r.evaluation.required, "ASTM A578 level C");
    assert_eq!(
        planner_records::EvaluationDoc::read(&rev.join("evaluation.json")).unwrap(),
        r.evaluation
    );
    let html = std::fs::read_to_string(rev.join("report.html")).unwrap();
    assert!(html.contains("Evaluation revision 2") && html.contains("<svg"));
    let revision = files_of(&rev);
    // The same evaluation twice: nothing new, the earlier revision named.
    let text = report(&a578);
    assert!(text.contains("nothing written: revision 2"), "{text}");
    assert_eq!(files_of(&rev), revision);
    assert!(!out.join("revisions/3").exists());
    // Against the mission's own requirement: the run's own findings, revision 1.
    let text = report(&[]);
    assert!(text.contains("nothing written: revision 1"), "{text}");
    assert_eq!(files_of(&out), before);
}

#[cfg(not(feature = "ros2"))]
#[test]
fn ros2_in_a_build_without_it_says_how_to_get_it_and_drives_nothing() {
    let out = out_dir("no-ros2");
    let o = crate::common::planner(&[
        "run",
        "missions/receipt-2x1-steel.yaml",
        "--ros2",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("built without ROS 2 support") && err.contains("--features ros2"),
        "{err}"
    );
    assert!(!out.exists(), "no run folder for a run that never started");
}

/// Every real-time run stopped at its first gauge: the dwell ran inside one tick's stopwatch,
/// so a 3 s dwell was a 3 s tick against a 500 ms watchdog. On the wall clock, the last part of
/// a scan leg with three gauges 100 mm apart, each with its 3 s dwell, is driven to its end.
#[test]
fn a_real_time_leg_passes_three_gauges_with_a_3_s_dwell() {
    use planner_exec::{backends, records::Recorder};
    let text = std::fs::read_to_string(root().join("missions/receipt-2x1-steel.yaml"))
        .unwrap()
        .replace(
            "gauge_ratios: [0.25, 0.5, 0.75]",
            "gauge_ratios: [0.7, 0.75, 0.8]",
        )
        .replace("set_speed_mm_s: 40", "set_speed_mm_s: 100");
    let m = planner_mission::load(&mission_file("run", "real-time-gauges", &text)).unwrap();
    assert_eq!(m.probe.gauge_dwell, 3.0);
    let mut plan = planner_plan::plan(&m);
    let mut leg = plan
        .legs
        .iter()
        .find(|l| l.gauges.len() == 3 && l.travel == planner_sdk::Travel::East)
        .cloned()
        .expect("an eastward leg through three gauges");
    leg.number = 1;
    leg.turn_before_deg = 0.0;
    // Set down 100 mm before the first gauge, on the leg's line.
    let x0 = leg.gauges[0].along - 0.1;
    plan.mission.start.pose = planner_sdk::Pose2::new(x0, leg.from.y, 0.0);
    plan.mission.start.travel = planner_sdk::Travel::East;
    plan.legs = vec![leg];
    let out = out_dir("real-time-gauges");
    let mut rec = Recorder::create(&out).unwrap();
    let mut b = backends::build(&plan.mission).unwrap();
    let mut clock = planner_exec::clock::WallClock::default();
    let r = planner_exec::run(
        &plan,
        &mut b,
        &mut rec,
        &mut clock,
        &Default::default(),
        &mut |_| {},
    );
    assert_eq!(r.stop.kind, "completed", "{:?}", r.stop);
    assert_eq!(r.gauges.len(), 3);
    // Each reading comes after its full dwell, on the wall clock.
    let times: Vec<f64> = r.gauges.iter().map(|g| g.time_s).collect();
    for w in times.windows(2) {
        assert!(w[1] - w[0] >= 3.0 + 0.9, "{times:?}");
    }
    assert!(r.wall_time_s >= 9.0, "{} s", r.wall_time_s);
}

/// The clearance rule took the centre's distance less half the footprint, ignoring heading:
/// set down 150 mm from the edge at 10° towards it, the centre rule saw 40 mm clear while the
/// leading corner was 17 mm from the edge. The corners are what is checked now, on every seed;
/// the same start square to the edge is not stopped.
#[test]
fn a_crawler_set_down_askew_is_stopped_by_its_corners_on_every_seed() {
    let text = std::fs::read_to_string(root().join("missions/receipt-2x1-steel.yaml")).unwrap();
    for seed in 1..=3 {
        for (skew, fault) in [(-10.0, ""), (0.0, "  drive_silent_after_s: 3\n")] {
            let t = text
                .replace("  offset_mm: 200", "  offset_mm: 150")
                .replace(
                    "  distance_to_edge_ahead_mm: 1400",
                    &format!("  distance_to_edge_ahead_mm: 1400\n  skew_deg: {skew}"),
                )
                .replace("  seed: 1\n", &format!("  seed: {seed}\n{fault}"));
            let name = format!("askew-{seed}-{skew}");
            let m = mission_file("run", &name, &t);
            let out = out_dir(&name);
            let o = run(&m, &out);
            if skew != 0.0 {
                let s = assert_safe_stop(&o, &out, "clearance", "at the crawler's nearest corner");
                assert_eq!(s["stop"]["leg"], 1);
                // The tick the rule tripped on is recorded, with the crawler still on the plate.
                let rows = csv_rows(&out.join("track.csv"));
                let last = rows.last().expect("the stopping tick's row");
                let clearance: f64 = last.last().unwrap().parse().unwrap();
                assert!(clearance > 0.0, "true clearance {clearance} mm");
                assert_eq!(&last[13], "0.0", "no command after the stop: {last:?}");
            } else {
                // Square to the edge, 40 mm clear: it drives until the drive falls silent.
                assert_safe_stop(&o, &out, "drive-fault", "stopped answering");
            }
        }
    }
}

/// What a probe was told, in order.
#[derive(Clone, Default)]
struct Calls(std::sync::Arc<std::sync::Mutex<Vec<&'static str>>>);

/// A probe that reads sound plate and writes down every call.
struct Listening(Calls);

impl planner_sdk::Probe for Listening {
    fn name(&self) -> &str {
        "listening"
    }
    fn start(&mut self) -> Result<(), planner_sdk::PluginError> {
        self.0.0.lock().unwrap().push("up");
        Ok(())
    }
    fn stop(&mut self) -> Result<(), planner_sdk::PluginError> {
        self.0.0.lock().unwrap().push("down");
        Ok(())
    }
    fn start_scan(&mut self) -> Result<(), planner_sdk::PluginError> {
        self.0.0.lock().unwrap().push("start");
        Ok(())
    }
    fn stop_scan(&mut self) -> Result<(), planner_sdk::PluginError> {
        self.0.0.lock().unwrap().push("stop");
        Ok(())
    }
    fn sample(&mut self) -> Result<planner_sdk::ScanSample, planner_sdk::PluginError> {
        self.0.0.lock().unwrap().push("sample");
        Ok(planner_sdk::ScanSample::new(1.0, None))
    }
    fn gauge(&mut self) -> Result<planner_sdk::GaugeReading, planner_sdk::PluginError> {
        self.0.0.lock().unwrap().push("gauge");
        Ok(planner_sdk::GaugeReading::single(0.012))
    }
}

/// The executor never told the probe when a line scan began or ended: an instrument that
/// records a scan file per line needs both. Over a scan leg the probe hears start_scan, its
/// samples, stop_scan before each gauge's dwell and start_scan again after, and a last
/// stop_scan; nothing is sampled outside a scan, no gauge is taken inside one. Like every back
/// end it is started before anything else it hears and stopped after.
#[test]
fn the_probe_is_told_where_each_line_scan_starts_and_stops() {
    use planner_exec::{backends, records::Recorder};
    let m = planner_mission::load(&root().join("missions/receipt-2x1-steel.yaml")).unwrap();
    let mut plan = planner_plan::plan(&m);
    let mut leg = plan
        .legs
        .iter()
        .find(|l| l.kind == planner_sdk::LegKind::Scan && l.travel == planner_sdk::Travel::East)
        .cloned()
        .expect("an eastward scan leg");
    leg.number = 1;
    leg.turn_before_deg = 0.0;
    plan.mission.start.pose = planner_sdk::Pose2::new(leg.from.x, leg.from.y, 0.0);
    plan.mission.start.travel = planner_sdk::Travel::East;
    let gauges = leg.gauges.len();
    plan.legs = vec![leg];
    let out = out_dir("scan-calls");
    let mut rec = Recorder::create(&out).unwrap();
    let mut b = backends::build(&plan.mission).unwrap();
    let calls = Calls::default();
    let heard = calls.clone();
    b.probe = backends::on_thread(
        "probe",
        move || -> Box<dyn planner_sdk::Probe> { Box::new(Listening(heard)) },
        |p| p.name(),
    );
    let r = planner_exec::run(
        &plan,
        &mut b,
        &mut rec,
        &mut SimClock::default(),
        &Default::default(),
        &mut |_| {},
    );
    assert_eq!(r.stop.kind, "completed", "{:?}", r.stop);
    let mut calls = calls.0.lock().unwrap().clone();
    assert_eq!(
        calls.first(),
        Some(&"up"),
        "started first: {:?}",
        &calls[..3]
    );
    assert_eq!(calls.last(), Some(&"down"), "stopped last");
    calls.retain(|c| *c != "up" && *c != "down");
    let count = |c: &str| calls.iter().filter(|x| **x == c).count();
    assert_eq!(count("gauge"), gauges);
    assert_eq!(count("start"), count("stop"));
    assert!(
        count("start") >= 1 && count("sample") > 100,
        "{}",
        calls.len()
    );
    let mut open = false;
    for c in &calls {
        match *c {
            "start" => {
                assert!(!open, "a scan started twice");
                open = true;
            }
            "stop" => {
                assert!(open, "a scan stopped that was not started");
                open = false;
            }
            "sample" => assert!(open, "a sample outside a scan"),
            _ => assert!(!open, "a gauge taken while scanning"),
        }
    }
    assert!(!open, "the last scan was closed");
}

/// A point configured beyond the footprint (a cable boom reaching 200 mm to the right) is kept
/// clear of the edges like the corners: set down 200 mm from the south edge, the boom is over it.
#[test]
fn a_configured_outline_point_is_kept_clear_like_the_corners() {
    let text = std::fs::read_to_string(root().join("missions/receipt-2x1-steel.yaml")).unwrap();
    let t = text.replacen(
        "  max_speed_mm_s: 100\n",
        "  max_speed_mm_s: 100\n  outline_mm: [[0, -200]]\n",
        1,
    );
    assert_ne!(t, text);
    let m = mission_file("run", "boom", &t);
    let out = out_dir("boom");
    let o = run(&m, &out);
    assert_safe_stop(&o, &out, "clearance", "from the south edge");
    // Out of any crawler's reach, it is refused with its line.
    let t = text.replacen(
        "  max_speed_mm_s: 100\n",
        "  max_speed_mm_s: 100\n  outline_mm: [[0, -20000]]\n",
        1,
    );
    let m = mission_file("run", "boom-far", &t);
    let o = crate::common::planner(&["validate", m.to_str().unwrap()]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("crawler.outline_mm[0][1] = -20000"), "{e}");
}

/// Every file of a folder, by name, with its bytes.
fn files_of(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read(&p).unwrap())
        })
        .collect()
}

#[test]
fn a_run_folder_is_written_once() {
    let m = variant("once", "  seed: 1\n  blank_frames_after_s: 5\n");
    let out = out_dir("once");
    assert_eq!(run(&m, &out).status.code(), Some(4));
    let before = files_of(&out);
    assert!(before.contains_key("summary.json") && before.contains_key("run.mcap"));
    assert!(
        !before.contains_key("run.lock"),
        "the lock goes with the run"
    );
    // A second run onto it is refused, naming it, and changes nothing.
    let o = run(&m, &out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(out.to_str().unwrap()) && err.contains("--force"),
        "{err}"
    );
    assert_eq!(files_of(&out), before);
    // --force moves the old one aside, whole, and runs into a new one.
    let o = planner(&[
        "run",
        m.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--force",
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(4));
    let aside = out.with_file_name(format!(
        "{}.replaced-1",
        out.file_name().unwrap().to_string_lossy()
    ));
    assert!(String::from_utf8_lossy(&o.stderr).contains(aside.to_str().unwrap()));
    assert_eq!(files_of(&aside), before);
    assert!(out.join("summary.json").exists());
    let _ = std::fs::remove_dir_all(&aside);
}

#[test]
fn a_run_cut_off_is_reevaluated_as_not_evaluated_and_a_running_one_not_at_all() {
    let m = variant("cut-off", "  seed: 1\n  blank_frames_after_s: 5\n");
    let out = out_dir("cut-off");
    assert_eq!(run(&m, &out).status.code(), Some(4));
    let written = summary(&out);
    // As a power cut just before the summary leaves it: no summary, and the lock of a process
    // that is gone. The journal rebuilds it, agreeing with the one the run wrote.
    std::fs::remove_file(out.join("summary.json")).unwrap();
    std::fs::write(out.join("run.lock"), "4294967 planner run\n").unwrap();
    let o = planner(&["report", out.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(6),
        "{text}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(text.contains("rebuilt summary.json"), "{text}");
    let rebuilt = summary(&out);
    for k in [
        "completed",
        "legs_done",
        "legs_total",
        "scan_legs_done",
        "gauges",
        "frames",
    ] {
        assert_eq!(rebuilt[k], written[k], "{k}");
    }
    for k in ["kind", "message", "leg", "part"] {
        assert_eq!(rebuilt["stop"][k], written["stop"][k], "stop {k}");
    }
    assert_eq!(rebuilt["verdict"]["status"], "not-evaluated");
    // With its summary back, the run is re-evaluated into a revision as any other.
    let o = planner(&["report", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(6));
    assert!(
        out.join("revisions").exists()
            || String::from_utf8_lossy(&o.stdout).contains("nothing written")
    );
    // A folder a live process holds is not evaluated under it.
    std::fs::write(
        out.join("run.lock"),
        format!("{} planner run\n", std::process::id()),
    )
    .unwrap();
    let o = planner(&["report", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("a run is writing this folder"), "{err}");
    assert!(!out.join("revisions/3").exists());
}

#[test]
fn the_report_gives_positions_from_the_plates_marked_datum() {
    let text = std::fs::read_to_string(root().join("missions/receipt-2x1-steel.yaml")).unwrap();
    let text = text.replace(
        "  heat_number: H-58213\n",
        "  heat_number: H-58213\n  datum_corner: north-east\n",
    );
    let cut = text.find("\nsimulation:").unwrap();
    let m = mission_file(
        "run",
        "datum",
        &format!(
            "{}\nsimulation:\n  seed: 1\n  blank_frames_after_s: 70\n",
            &text[..cut]
        ),
    );
    let out = out_dir("datum");
    assert_eq!(run(&m, &out).status.code(), Some(4));
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(
        html.contains("from the datum corner marked on the plate (north-east"),
        "datum row"
    );
    // G9 is planned at plate (1500, 500) mm: 500 mm from the north-east corner along the
    // length and 500 mm along the width; the files for machines keep the plate frame.
    assert!(
        html.contains("<td>G9</td><td>500.0</td><td>500.0</td>"),
        "G9 from the datum"
    );
    let gauges = std::fs::read_to_string(out.join("gauges.csv")).unwrap();
    assert!(
        gauges
            .lines()
            .any(|l| l.starts_with("G9,") && l.contains(",1500.0,500.0,")),
        "{gauges}"
    );
}

#[test]
fn a_full_disk_stops_the_run_naming_the_file_and_tears_no_document() {
    let dir = out_dir("full-disk");
    std::fs::create_dir_all(&dir).unwrap();
    // CI runs as root and mounts a 3 MB file system to fill; a user's machine may not let a
    // test mount one, and then there is no full disk to make.
    let mounted = Command::new("mount")
        .args([
            "-t",
            "tmpfs",
            "-o",
            "size=3m",
            "tmpfs",
            dir.to_str().unwrap(),
        ])
        .status()
        .is_ok_and(|s| s.success());
    if !mounted {
        eprintln!("skipped: cannot mount a tmpfs here (CI, as root, can)");
        return;
    }
    let out = dir.join("run");
    let o = run(&root().join("missions/receipt-2x1-steel.yaml"), &out);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    let names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    let documents: Vec<(String, Vec<u8>)> = ["summary.json", "evaluation.json", "report.json"]
        .iter()
        .filter_map(|f| std::fs::read(out.join(f)).ok().map(|b| (f.to_string(), b)))
        .collect();
    let journal = planner_records::journal::read(&out.join("journal.log"));
    let scans = std::fs::read_to_string(out.join("scans.csv")).unwrap_or_default();
    // Space freed (the file system made larger), the run goes on where it stopped and completes.
    let grown = Command::new("mount")
        .args(["-o", "remount,size=512m", dir.to_str().unwrap()])
        .status()
        .is_ok_and(|s| s.success());
    let resumed = grown.then(|| planner(&["resume", out.to_str().unwrap(), "--yes", "--quiet"]));
    let resumed_summary = std::fs::read_to_string(out.join("summary.json")).unwrap_or_default();
    let _ = Command::new("umount").arg(&dir).status();
    if let Some(r) = resumed {
        assert!(
            matches!(r.status.code(), Some(0 | 5 | 6)),
            "resumed after the disk was freed: {}",
            String::from_utf8_lossy(&r.stderr)
        );
        let s: Value = serde_json::from_str(&resumed_summary).unwrap();
        assert_eq!(s["completed"], true, "{}", s["stop"]);
    }
    assert_eq!(o.status.code(), Some(4), "{err}");
    assert!(err.contains("No space left on device"), "{err}");
    // Said before the start: the disk cannot hold the mission.
    assert!(err.contains("MB free on the disk of"), "{err}");
    // The journal reads (a torn last entry dropped), and every scan row it counts is there.
    let journal = journal.expect("the journal reads");
    let counted = journal
        .entries
        .iter()
        .filter_map(|e| match &e.event {
            planner_records::journal::Event::LegEnded { rows, .. } => Some(rows.scans),
            _ => None,
        })
        .max()
        .unwrap_or(0);
    assert!(
        scans.lines().count() as u64 > counted,
        "{counted} rows counted"
    );
    assert!(
        err.contains("track.csv") || err.contains("run.mcap") || err.contains("scans.csv"),
        "the file is named: {err}"
    );
    // A document is whole or absent, and no scratch file is left behind.
    for (name, bytes) in documents {
        assert!(
            serde_json::from_slice::<Value>(&bytes).is_ok(),
            "{name} is torn: {} bytes",
            bytes.len()
        );
    }
    assert!(!names.iter().any(|n| n.ends_with(".partial")), "{names:?}");
}
