//! `planner localize --bag` on a recording made by the Intel SDK itself (software device and
//! recorder, frames rendered by `planner render` with their truth): the played-back frames give
//! exactly the estimates the PNGs give, within the accuracy targets of the static protocol, with
//! the camera's edge bleed calibrated on other frames (`calibrated.yaml`, as in the field).
//! Built only with the `realsense` feature; `PLANNER_REALSENSE_FIXTURE` names the fixture
//! folder (`.ci/realsense` makes it).

mod common;
use common::{assert_safe_stop, mission_file, planner, root, run_mission, scratch};

use serde_json::Value;
use std::path::{Path, PathBuf};

fn fixture() -> PathBuf {
    PathBuf::from(std::env::var("PLANNER_REALSENSE_FIXTURE").expect(
        "PLANNER_REALSENSE_FIXTURE names the folder with fixture.bag, calibrated.yaml, truth.jsonl",
    ))
}

fn localize(extra: &[&str]) -> Vec<Value> {
    let dir = fixture();
    let camera = dir.join("calibrated.yaml");
    let mut args = vec![
        "localize",
        "--camera",
        camera.to_str().unwrap(),
        "--thickness-mm",
        "12",
        "--edge",
        "right",
        "--independent",
        "--json",
    ];
    args.extend_from_slice(extra);
    let o = planner(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .collect()
}

fn truth(dir: &Path) -> Vec<Value> {
    std::fs::read_to_string(dir.join("truth.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn localize_on_the_recording_matches_the_frames_and_the_truth() {
    let dir = fixture();
    let bag = dir.join("fixture.bag");
    let from_bag = localize(&["--bag", bag.to_str().unwrap()]);
    let from_png = localize(&[dir.to_str().unwrap()]);
    let truth = truth(&dir);
    assert_eq!(from_bag.len(), truth.len(), "one line per recorded frame");
    assert_eq!(from_png.len(), truth.len());
    let (mut e_par, mut e_skew) = (0.0, 0.0);
    for (i, ((b, p), t)) in from_bag.iter().zip(&from_png).zip(&truth).enumerate() {
        assert_eq!(b["frame"], format!("fixture.bag#{}", i + 1));
        // The SDK hands back the very pixels, so the localizer agrees to the last digit.
        for k in [
            "parallel_distance_mm",
            "skew_deg",
            "perpendicular_distance_mm",
            "edge_points",
        ] {
            assert_eq!(b[k], p[k], "frame {}: {k}", i + 1);
        }
        let d = b["parallel_distance_mm"].as_f64().expect("an estimate")
            - t["parallel_distance_mm"].as_f64().unwrap();
        let s = b["skew_deg"].as_f64().unwrap() - t["skew_deg"].as_f64().unwrap();
        e_par += d * d;
        e_skew += s * s;
    }
    let n = truth.len() as f64;
    let (rmse_par, rmse_skew) = ((e_par / n).sqrt(), (e_skew / n).sqrt());
    // Issue 3's targets: 2 mm and 0.1° RMSE on the static protocol.
    assert!(rmse_par <= 2.0, "parallel RMSE {rmse_par:.2} mm");
    assert!(rmse_skew <= 0.1, "skew RMSE {rmse_skew:.3}°");
}

#[test]
fn a_run_whose_camera_stops_mid_mission_stops_safely_with_the_reason() {
    // The recording's 20 frames stand for a camera that is then gone.
    let text = std::fs::read_to_string(root().join("missions/receipt-2x1-steel.yaml")).unwrap();
    let bag = fixture().join("fixture.bag");
    let text = text.replace(
        "  config: {mode: robust}\n",
        &format!(
            "  config: {{mode: robust}}\n  source: {{realsense: {{file: {}}}}}\n",
            bag.display()
        ),
    );
    let mission = mission_file("rs", "camera-gone", &text);
    let out = scratch("rs", "camera-gone");
    let s = assert_safe_stop(
        &run_mission(&mission, &out),
        &out,
        "plugin-fault",
        "fixture.bag ended after frame 20",
    );
    assert_eq!(s["stop"]["part"], "frame-source");
    // The simulator's truth is not reported against a real camera's frames.
    assert!(s["truth"].is_null(), "{}", s["truth"]);
    let track = std::fs::read_to_string(out.join("track.csv")).unwrap();
    assert!(
        track.lines().count() > 10,
        "the ticks before the stop are kept"
    );
}
