//! The mission journal (`journal.log`): a run killed mid-mission (as a power cut would) leaves
//! every unit of work it finished recorded, a write torn by the cut is dropped rather than
//! misread, and `planner report` rebuilds the summary and report the run could not write.

use crate::common::{planner, root, scratch, spawn_mission, summary};
use std::io::Write;
use std::path::Path;
use std::time::{Duration, Instant};

/// The journal's entries of `event`.
fn entries(dir: &Path, event: &str) -> usize {
    std::fs::read_to_string(dir.join("journal.log"))
        .unwrap_or_default()
        .lines()
        .filter(|l| l.contains(&format!("\"event\":\"{event}\"")))
        .count()
}

fn append(path: &Path, bytes: &str) {
    let mut f = std::fs::OpenOptions::new().append(true).open(path).unwrap();
    f.write_all(bytes.as_bytes()).unwrap();
}

#[test]
fn a_killed_run_gets_its_summary_and_report_rebuilt_from_the_journal() {
    let out = scratch("journal", "killed");
    let mut child = spawn_mission(&root().join("missions/receipt-2x1-steel.yaml"), &out, &[]);
    // Killed (SIGKILL: nothing of the run's own shutdown runs) once it has taken two gauges.
    let t0 = Instant::now();
    while entries(&out, "gauge") < 2 {
        assert!(t0.elapsed().as_secs() < 300, "no gauges journaled");
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!out.join("summary.json").exists());
    // The cut also tore a write: half an entry at the end of the journal, half a row at the end
    // of scans.csv.
    let torn = "0badc0de {\"seq\":999,\"event\":\"leg-st";
    append(&out.join("journal.log"), torn);
    append(&out.join("scans.csv"), "301.20,9,2,1234.5,25");
    let scans_before = std::fs::read(out.join("scans.csv")).unwrap();
    let legs_ended = entries(&out, "leg-ended");
    let gauges_journaled = entries(&out, "gauge");

    let o = planner(&["report", out.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout);
    // The verdict's exit code: never "meets" (0) for an interrupted run.
    let code = o.status.code();
    assert!(
        matches!(code, Some(5 | 6)),
        "{code:?} {text}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        text.contains("rebuilt summary.json and report.html"),
        "{text}"
    );
    assert!(
        text.contains(&format!("a torn last line of {} bytes dropped", torn.len())),
        "{text}"
    );
    let s = summary(&out);
    assert_eq!(s["completed"], false);
    assert_eq!(s["stop"]["kind"], "interrupted", "{}", s["stop"]);
    assert!(
        s["stop"]["message"]
            .as_str()
            .unwrap()
            .contains("without stopping"),
        "{}",
        s["stop"]
    );
    assert_eq!(s["legs_done"], legs_ended);
    // A gauge's row is written before its journal entry: the kill may fall between the two.
    let rows = std::fs::read_to_string(out.join("gauges.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    assert_eq!(s["gauges"]["taken"], rows);
    assert!(rows == gauges_journaled || rows == gauges_journaled + 1);
    // Never a verdict the records do not support.
    assert_ne!(s["verdict"]["status"], "meets");
    let reasons = s["verdict"]["reasons"].to_string();
    assert!(reasons.contains("interrupted"), "{reasons}");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("interrupted"));
    assert!(out.join("evaluation.json").exists());
    // The records themselves are not touched: the torn row is still there, only not read.
    assert_eq!(std::fs::read(out.join("scans.csv")).unwrap(), scans_before);

    // Once rebuilt, the summary is the run's: a second report leaves it as it is.
    let before = std::fs::read(out.join("summary.json")).unwrap();
    let o = planner(&["report", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), code);
    assert!(!String::from_utf8_lossy(&o.stdout).contains("rebuilt"));
    assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), before);
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_finished_run_journals_every_leg_gauge_and_scan_segment_once() {
    let out = scratch("journal", "finished");
    let o = crate::common::run_mission(&root().join("missions/receipt-2x1-steel.yaml"), &out);
    assert!(crate::common::completed(&o));
    let s = summary(&out);
    let journal = std::fs::read_to_string(out.join("journal.log")).unwrap();
    let lines: Vec<&str> = journal.lines().collect();
    assert!(lines[0].contains("\"event\":\"session\""), "{}", lines[0]);
    assert!(lines.last().unwrap().contains("\"kind\":\"completed\""));
    assert_eq!(entries(&out, "leg-started"), s["legs_total"]);
    assert_eq!(entries(&out, "leg-ended"), s["legs_done"]);
    assert_eq!(entries(&out, "gauge"), s["gauges"]["taken"]);
    // The closed scan segments account for every scans.csv row, each once, in order.
    let mut next = 1u64;
    for l in lines
        .iter()
        .filter(|l| l.contains("\"event\":\"scan-closed\""))
    {
        let v: serde_json::Value = serde_json::from_str(l.split_once(' ').unwrap().1).unwrap();
        if let (Some(a), Some(b)) = (v["first_row"].as_u64(), v["last_row"].as_u64()) {
            assert_eq!(a, next, "{l}");
            next = b + 1;
        }
    }
    let rows = std::fs::read_to_string(out.join("scans.csv"))
        .unwrap()
        .lines()
        .count() as u64
        - 1;
    assert_eq!(next - 1, rows);
    let _ = std::fs::remove_dir_all(&out);
}
