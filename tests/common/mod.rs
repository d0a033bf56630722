//! What the integration tests share: the workspace root, the `planner` binary run from it, and
//! fresh scratch paths. Each test file uses a part of it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};

/// The workspace root (missions are named relative to it).
pub fn root() -> PathBuf {
    // The binary's package is planner/cli; the workspace is two folders up.
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .nth(2)
        .unwrap()
        .to_path_buf()
}

/// Runs `planner` with `args` from the workspace root.
pub fn planner(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_planner"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("planner runs")
}

/// What this test process writes goes under one folder, `planner-tests-PID` in the temporary
/// folder. The first call removes those of test processes that have ended: scratch no longer
/// piles up run after run, and the last run's stays to be looked at after a failure.
pub fn base() -> PathBuf {
    static SWEPT: std::sync::Once = std::sync::Once::new();
    let tmp = std::env::temp_dir();
    SWEPT.call_once(|| sweep(&tmp));
    let d = tmp.join(format!("planner-tests-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("the tests' scratch folder");
    d
}

/// Removes the scratch folders of test processes no longer running (known by /proc: where
/// there is none, nothing is removed).
fn sweep(tmp: &Path) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Ok(entries) = std::fs::read_dir(tmp) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(pid) = name
            .to_str()
            .and_then(|n| n.strip_prefix("planner-tests-"))
            .and_then(|p| p.parse::<u32>().ok())
        else {
            continue;
        };
        if pid != std::process::id() && !Path::new("/proc").join(pid.to_string()).exists() {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}

/// A fresh path for this test process, named after `group` and `name` (removed if it exists).
/// It is removed again when the thread that asked for it ends, unless that thread panicked: a
/// passing test leaves nothing behind (whole runs are hundreds of MB each, and the suite must fit
/// a machine with little disk), a failing one leaves what it wrote to be looked at.
pub fn scratch(group: &str, name: &str) -> PathBuf {
    let d = base().join(format!("{group}-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    kept_while_failing(&d);
    d
}

/// What one thread asked `scratch` for, and whether that thread panicked.
#[derive(Default)]
struct Made {
    paths: std::cell::RefCell<Vec<PathBuf>>,
    panicked: std::cell::Cell<bool>,
}

impl Drop for Made {
    fn drop(&mut self) {
        if self.panicked.get() {
            return;
        }
        for p in self.paths.take() {
            if p.is_dir() {
                let _ = std::fs::remove_dir_all(&p);
            } else {
                let _ = std::fs::remove_file(&p);
            }
        }
    }
}

thread_local! {
    static MADE: Made = Made::default();
}

/// Registers `path` for removal when this thread ends well. The test harness runs each test on
/// a thread of its own and joins it; a panic anywhere on the thread (an assertion, an unwrap)
/// marks it failed first, and keeps all it asked for.
fn kept_while_failing(path: &Path) {
    static HOOKED: std::sync::Once = std::sync::Once::new();
    HOOKED.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let _ = MADE.try_with(|m| m.panicked.set(true));
            previous(info)
        }));
    });
    let _ = MADE.try_with(|m| m.paths.borrow_mut().push(path.to_path_buf()));
}

/// `planner run MISSION --out OUT --quiet`.
pub fn run_mission(mission: &Path, out: &Path) -> Output {
    planner(&[
        "run",
        mission.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ])
}

/// `planner run MISSION --out OUT --quiet EXTRA…` started in the background, its output
/// discarded: for tests that signal, kill or watch a run while it drives.
pub fn spawn_mission(mission: &Path, out: &Path, extra: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_planner"))
        .args([
            "run",
            mission.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ])
        .args(extra)
        .current_dir(root())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

/// Whether `planner run` completed the mission, whatever the plate's verdict: exit 0 (meets),
/// 5 (does not meet) or 6 (not evaluated).
pub fn completed(o: &Output) -> bool {
    matches!(o.status.code(), Some(0 | 5 | 6))
}

/// A run folder's `summary.json`.
pub fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary.json"))
        .expect("JSON")
}

/// Writes a mission variant to a temporary file named after `group` and `name`.
pub fn mission_file(group: &str, name: &str, text: &str) -> PathBuf {
    let p = base().join(format!("{group}-{name}.yaml"));
    std::fs::write(&p, text).unwrap();
    p
}

/// Checks that a run ended as a safe, recorded stop of `kind` whose message contains
/// `message`: exit status 4, the stop in `summary.json` and `log.txt`, the crawler never off the
/// plate (when the simulator knows), and the ticks before the stop kept in `track.csv`. Returns
/// the summary for the test's own checks.
pub fn assert_safe_stop(o: &Output, out: &Path, kind: &str, message: &str) -> serde_json::Value {
    assert_eq!(
        o.status.code(),
        Some(4),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let s = summary(out);
    assert_eq!(s["completed"], false);
    assert_eq!(s["stop"]["kind"], kind, "{}", s["stop"]);
    let m = s["stop"]["message"].as_str().unwrap();
    assert!(m.contains(message), "stop message {m:?} lacks {message:?}");
    if !s["truth"].is_null() {
        assert_eq!(s["truth"]["left_plate"], false, "{}", s["truth"]);
    }
    let log = std::fs::read_to_string(out.join("log.txt")).unwrap();
    assert!(log.contains(&format!("STOP ({kind})")), "{log}");
    let track = std::fs::read_to_string(out.join("track.csv")).unwrap();
    let header = track.lines().next().unwrap_or_default();
    assert!(header.starts_with("time_s,"), "track.csv header: {header}");
    s
}
