//! `planner resume`: a run killed (SIGKILL, as a power cut) at pseudo-random instants, or twice,
//! goes on from the start of the leg it was in and ends as the uninterrupted run does: every
//! planned leg and gauge once, the interrupted leg's first pass marked superseded, no row torn
//! or doubled, the same verdict. And what it refuses, changing nothing.

use crate::common::{completed, planner, root, run_mission, scratch, spawn_mission, summary};
use planner_records::journal::{self, Event, current_rows};
use planner_records::rows::{GaugeRow, ScanRow, TrackRow};
use planner_records::{RunFile, RunFolder, read_rows};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::{Duration, Instant};

fn mission() -> PathBuf {
    root().join("missions/receipt-2x1-steel.yaml")
}

fn journal_entries(dir: &Path) -> usize {
    std::fs::read(dir.join("journal.log"))
        .map(|b| b.iter().filter(|&&c| c == b'\n').count())
        .unwrap_or(0)
}

/// Waits until the run writing `dir` has journaled `entries` entries, then `extra_ms` more,
/// and kills it.
fn kill_after(mut child: std::process::Child, dir: &Path, entries: usize, extra_ms: u64) {
    let t0 = Instant::now();
    while journal_entries(dir) < entries {
        assert!(
            t0.elapsed().as_secs() < 600,
            "the run never got to entry {entries}"
        );
        if child.try_wait().unwrap().is_some() {
            panic!("the run ended before entry {entries}");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(Duration::from_millis(extra_ms));
    child.kill().unwrap();
    child.wait().unwrap();
}

fn resume(dir: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["resume", dir.to_str().unwrap(), "--yes", "--quiet"];
    args.extend_from_slice(extra);
    planner(&args)
}

/// What an inspection comes to, compared across runs.
#[derive(Debug, PartialEq)]
struct Outcome {
    status: String,
    indications: u64,
    gauges: Vec<String>,
    legs: u64,
    follow_ups: u64,
}

fn outcome(dir: &Path) -> (Outcome, f64) {
    let s = summary(dir);
    let folder = RunFolder::at(dir);
    let mut gauges: Vec<String> = current_rows::<GaugeRow>(&folder, RunFile::Gauges)
        .unwrap()
        .into_iter()
        .map(|(_, g)| g.id)
        .collect();
    gauges.sort();
    (
        Outcome {
            status: s["verdict"]["status"].as_str().unwrap().into(),
            indications: s["indications"].as_u64().unwrap(),
            gauges,
            legs: s["legs_done"].as_u64().unwrap(),
            follow_ups: s["follow_up_legs"]["inserted"].as_u64().unwrap(),
        },
        s["coverage"]["achieved_percent"].as_f64().unwrap(),
    )
}

/// Scan samples kept per leg.
fn samples_per_leg(dir: &Path) -> BTreeMap<usize, usize> {
    let mut n = BTreeMap::new();
    for (_, s) in current_rows::<ScanRow>(&RunFolder::at(dir), RunFile::Scans).unwrap() {
        *n.entry(s.leg).or_default() += 1;
    }
    n
}

/// The records of a resumed run: every file whole (each row ends its line, each parses), the
/// ticks' times increasing with none twice, every leg ended once, each superseded span the
/// rows its interrupted leg wrote, and what is left of the scans each line's one pass.
fn assert_records_whole(dir: &Path, what: &str, reference: &BTreeMap<usize, usize>) {
    let folder = RunFolder::at(dir);
    for f in [RunFile::Track, RunFile::Scans, RunFile::Gauges] {
        let bytes = std::fs::read(folder.path(f)).unwrap();
        assert_eq!(bytes.last(), Some(&b'\n'), "{what}: {} ends torn", f.name());
    }
    let track = read_rows::<TrackRow>(&folder.path(RunFile::Track)).unwrap();
    assert!(
        track
            .windows(2)
            .all(|w| w[0].1.time_s.get() < w[1].1.time_s.get()),
        "{what}: track.csv times go back or repeat"
    );
    let read = journal::read(&folder.path(RunFile::Journal)).unwrap();
    assert_eq!(read.torn_bytes, 0, "{what}");
    let mut ended: BTreeMap<usize, usize> = BTreeMap::new();
    let mut resumed = 0;
    for e in &read.entries {
        match &e.event {
            Event::LegEnded { leg, .. } => *ended.entry(*leg).or_default() += 1,
            Event::Resumed { superseded, .. } => {
                resumed += 1;
                assert!(superseded.to.scans >= superseded.from.scans, "{what}");
            }
            _ => {}
        }
    }
    assert!(resumed >= 1, "{what}: no resumption journaled");
    assert!(
        ended.values().all(|&n| n == 1),
        "{what}: legs ended {ended:?}"
    );
    // Each leg's kept samples are one pass: as many as the uninterrupted run's (a first pass
    // kept beside the second would add its own), ever further from the first sample (the
    // crawler may settle back a few millimetres at a stop; a second pass starts again).
    for (leg, n) in samples_per_leg(dir) {
        let want = reference.get(&leg).copied().unwrap_or(0);
        assert!(
            n.abs_diff(want) <= (want / 30).max(3),
            "{what}: leg {leg} kept {n} samples, the uninterrupted run {want}"
        );
    }
    let scans = current_rows::<ScanRow>(&folder, RunFile::Scans).unwrap();
    let mut by_leg: BTreeMap<usize, Vec<(f64, f64)>> = BTreeMap::new();
    for (_, s) in &scans {
        by_leg
            .entry(s.leg)
            .or_default()
            .push((s.x_mm.get(), s.y_mm.get()));
    }
    for (leg, at) in by_leg {
        let d: Vec<f64> = at
            .iter()
            .map(|p| (p.0 - at[0].0).hypot(p.1 - at[0].1))
            .collect();
        assert!(
            d.windows(2).all(|w| w[1] > w[0] - 20.0),
            "{what}: leg {leg}'s kept samples are not one pass"
        );
    }
}

/// 25 instants with `PLANNER_RESUME_KILLS=25` (each is a run and a resumption: minutes); a
/// few by default.
fn kills() -> usize {
    std::env::var("PLANNER_RESUME_KILLS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(3)
}

#[test]
fn a_run_killed_anywhere_resumes_to_the_same_inspection() {
    let reference = scratch("resume", "reference");
    let o = run_mission(&mission(), &reference);
    assert!(completed(&o), "{}", String::from_utf8_lossy(&o.stderr));
    let (want, want_cover) = outcome(&reference);
    let per_leg = samples_per_leg(&reference);
    let total = journal_entries(&reference);
    // Instants spread over the mission, by journal entry and a few milliseconds more.
    let mut seed = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    let n = kills();
    let instants: Vec<(usize, usize, u64)> = (0..n)
        .map(|i| {
            let lo = 2 + (total - 4) * i / n;
            let hi = 2 + (total - 4) * (i + 1) / n;
            (i, lo + (next() as usize) % (hi - lo).max(1), next() % 40)
        })
        .collect();
    let check = |i: usize, at: usize, ms: u64| {
        let dir = scratch("resume", &format!("kill-{i}"));
        kill_after(spawn_mission(&mission(), &dir, &[]), &dir, at, ms);
        let o = resume(&dir, &[]);
        let what = format!("killed after journal entry {at} + {ms} ms");
        assert_eq!(
            o.status.code(),
            reference_code(&reference),
            "{what}: {}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
        let s = summary(&dir);
        assert_eq!(s["completed"], true, "{what}: {}", s["stop"]);
        let (got, cover) = outcome(&dir);
        assert_eq!(got, want, "{what}");
        assert!(
            (cover - want_cover).abs() < 0.5,
            "{what}: coverage {cover} % vs {want_cover} %"
        );
        assert_records_whole(&dir, &what, &per_leg);
        let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
        assert!(
            html.contains("Interrupted and resumed"),
            "{what}: the report does not say"
        );
        // A leg driven again has its first pass drawn apart on the plate map.
        let first_pass = journal::read(&dir.join("journal.log"))
            .unwrap()
            .entries
            .iter()
            .any(|e| match &e.event {
                Event::Resumed { superseded: s, .. } => s.to.track >= s.from.track + 2,
                _ => false,
            });
        assert_eq!(
            html.contains("fill=\"#ffcc80\"/><text"),
            first_pass,
            "{what}: the superseded pass on the map"
        );
        let _ = std::fs::remove_dir_all(&dir);
    };
    // Two at a time: each is one process, the machine has cores for two.
    for pair in instants.chunks(2) {
        std::thread::scope(|s| {
            for &(i, at, ms) in pair {
                let check = &check;
                s.spawn(move || check(i, at, ms));
            }
        });
    }

    // Twice in one run: killed, resumed, killed again in the second session, resumed.
    let dir = scratch("resume", "twice");
    kill_after(spawn_mission(&mission(), &dir, &[]), &dir, total / 4, 3);
    let at = journal_entries(&dir) + (total / 3);
    let second = std::process::Command::new(env!("CARGO_BIN_EXE_planner"))
        .args(["resume", dir.to_str().unwrap(), "--yes", "--quiet"])
        .current_dir(root())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    kill_after(second, &dir, at, 7);
    let o = resume(&dir, &[]);
    assert_eq!(
        o.status.code(),
        reference_code(&reference),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let (got, cover) = outcome(&dir);
    assert_eq!(got, want, "interrupted twice");
    assert!((cover - want_cover).abs() < 0.5);
    assert_records_whole(&dir, "interrupted twice", &per_leg);
    assert!(dir.join("run-2.mcap").exists() && dir.join("run-3.mcap").exists());
    // A later session's recording starts mid-mission: replay says so instead of driving the
    // plan from its first leg on another leg's data.
    let o = crate::common::planner(&["replay", dir.join("run-3.mcap").to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("a resumed session's recording"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&reference);
}

/// The verdict's exit code of the completed reference run.
fn reference_code(dir: &Path) -> Option<i32> {
    match summary(dir)["verdict"]["status"].as_str() {
        Some("meets") => Some(0),
        Some("does-not-meet") => Some(5),
        _ => Some(6),
    }
}

/// Every file of a folder and its bytes.
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    for e in walk(dir) {
        out.insert(
            e.strip_prefix(dir).unwrap().display().to_string(),
            std::fs::read(&e).unwrap(),
        );
    }
    out
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut v = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            v.extend(walk(&p));
        } else {
            v.push(p);
        }
    }
    v
}

#[test]
fn resume_refuses_what_it_cannot_stand_by_and_changes_nothing() {
    let dir = scratch("resume", "refusals");
    kill_after(spawn_mission(&mission(), &dir, &[]), &dir, 25, 0);
    let refused = |what: &str, extra: &[&str], says: &str| {
        let before = snapshot(&dir);
        let o = resume(&dir, extra);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_ne!(o.status.code(), Some(0), "{what}");
        assert!(err.contains(says), "{what}: {err}");
        assert_eq!(snapshot(&dir), before, "{what}: the folder changed");
    };
    // The mission edited after the run.
    let mission_path = dir.join("mission.yaml");
    let original = std::fs::read(&mission_path).unwrap();
    let mut edited = original.clone();
    edited.extend_from_slice(b"\n# edited\n");
    std::fs::write(&mission_path, &edited).unwrap();
    refused(
        "an edited mission",
        &[],
        "the mission was changed after the run",
    );
    std::fs::write(&mission_path, &original).unwrap();

    // A journal from another run of the same mission, further on than these records.
    let other = scratch("resume", "other");
    kill_after(spawn_mission(&mission(), &other, &[]), &other, 60, 0);
    let journal_path = dir.join("journal.log");
    let own = std::fs::read(&journal_path).unwrap();
    std::fs::copy(other.join("journal.log"), &journal_path).unwrap();
    refused("another run's journal", &[], "a journal from another run?");
    std::fs::write(&journal_path, &own).unwrap();
    let _ = std::fs::remove_dir_all(&other);

    // The crawler put down 80 mm off the mark: it re-localizes, disagrees and does not move.
    let preview =
        String::from_utf8_lossy(&resume(&dir, &["--sim-placed", "nan"]).stderr).into_owned();
    assert!(preview.contains("X_MM,Y_MM,HEADING_DEG"), "{preview}");
    let read = journal::read(&journal_path).unwrap();
    let resumption = planner_exec::resume::from_journal(
        &planner_plan::plan(&planner_mission::load(&mission_path).unwrap()),
        &read,
        (0.03, 0.05),
    )
    .unwrap();
    let p = resumption.from.pose;
    let off = format!(
        "{},{},{}",
        p.x * 1e3,
        p.y * 1e3 + 80.0,
        p.heading.to_degrees()
    );
    let o = resume(&dir, &["--sim-placed", &off]);
    assert_eq!(o.status.code(), Some(4));
    let s = summary(&dir);
    assert_eq!(s["stop"]["kind"], "not-where-placed", "{}", s["stop"]);
    assert!(
        s["stop"]["message"]
            .as_str()
            .unwrap()
            .contains("place the crawler at"),
        "{}",
        s["stop"]
    );
    // Nothing was driven in that session: the track's last estimated pose is where it stood.
    // Then, put down where asked, the run goes on and completes.
    let o = resume(&dir, &[]);
    assert!(completed(&o), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(summary(&dir)["completed"], true);
    assert!(
        dir.join("sessions").is_dir(),
        "the refused session's documents are kept"
    );
    // Completed: nothing to resume.
    refused("a completed run", &[], "there is nothing to resume");
    let _ = std::fs::remove_dir_all(&dir);
}
