//! `planner render`, `planner calibrate` on one set of rendered placements and `planner localize
//! --json` on another: the output parses per CONVENTIONS and matches the truth; bad frames, bad
//! camera files and weak calibration evidence get clear messages.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn planner(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_planner"))
        .args(args)
        .output()
        .expect("planner runs")
}

fn dir(name: &str) -> PathBuf {
    let d = crate::common::scratch("localize", name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn render(out: &Path, extra: &[&str]) {
    let mut args = vec!["render", "--out", out.to_str().unwrap()];
    if !extra.contains(&"--count") {
        args.extend(["--count", "8"]);
    }
    args.extend_from_slice(extra);
    let o = planner(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn lines(o: &Output) -> Vec<Value> {
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("not JSON: {l}: {e}")))
        .collect()
}

/// Renders 20 placements on `side` (seed 5), calibrates the camera on them and returns the
/// calibrated camera file's path.
fn calibrated(side: &str) -> PathBuf {
    let d = dir(&format!("cal-{side}"));
    render(&d, &["--count", "20", "--seed", "5", "--edge", side]);
    let out = d.join("calibrated.yaml");
    let o = planner(&[
        "calibrate",
        "--camera",
        d.join("camera.yaml").to_str().unwrap(),
        "--thickness-mm",
        "12",
        "--edge",
        side,
        "--truth",
        d.join("truth.jsonl").to_str().unwrap(),
        d.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(said.contains(&format!("{side} edge, 20 frames")), "{said}");
    out
}

#[test]
fn calibration_refuses_weak_or_mismatched_evidence() {
    let d = dir("cal-weak");
    render(&d, &["--count", "3"]);
    let cal = |truth: &Path, side: &str| {
        planner(&[
            "calibrate",
            "--camera",
            d.join("camera.yaml").to_str().unwrap(),
            "--thickness-mm",
            "12",
            "--edge",
            side,
            "--truth",
            truth.to_str().unwrap(),
            d.to_str().unwrap(),
            "--out",
            d.join("out.yaml").to_str().unwrap(),
        ])
    };
    let o = cal(&d.join("truth.jsonl"), "right");
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("only 3 frames gave an edge"), "{e}");
    // A truth 60 mm off (another placement's tape reading) is named, not averaged in.
    let d2 = dir("cal-off");
    render(&d2, &["--count", "8"]);
    let shifted: String = std::fs::read_to_string(d2.join("truth.jsonl"))
        .unwrap()
        .lines()
        .map(|l| {
            let mut v: Value = serde_json::from_str(l).unwrap();
            let p = v["parallel_distance_mm"].as_f64().unwrap();
            v["parallel_distance_mm"] = (p + 60.0).into();
            v.to_string() + "\n"
        })
        .collect();
    let bad = d2.join("bad.jsonl");
    std::fs::write(&bad, shifted).unwrap();
    let o = planner(&[
        "calibrate",
        "--camera",
        d2.join("camera.yaml").to_str().unwrap(),
        "--thickness-mm",
        "12",
        "--edge",
        "right",
        "--truth",
        bad.to_str().unwrap(),
        d2.to_str().unwrap(),
        "--out",
        d2.join("out.yaml").to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("calibration refused"), "{e}");
    assert!(
        !d2.join("out.yaml").exists(),
        "nothing written on a refusal"
    );
}

#[test]
fn json_lines_match_the_rendered_truth() {
    // Twenty placements: the skew's RMSE over fewer is as much the edge's jitter as the
    // localizer (over the first eight of these, 0.13° on the right).
    for (side, extra) in [
        ("right", vec!["--count", "20"]),
        ("left", vec!["--count", "20", "--edge", "left"]),
    ] {
        let d = dir(side);
        render(&d, &extra);
        let cam = calibrated(side);
        let o = planner(&[
            "localize",
            "--camera",
            cam.to_str().unwrap(),
            "--thickness-mm",
            "12",
            "--edge",
            side,
            "--json",
            d.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let got = lines(&o);
        let truth: Vec<Value> = std::fs::read_to_string(d.join("truth.jsonl"))
            .unwrap()
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(got.len(), 20);
        let mut skew_ss = 0.0;
        for (g, t) in got.iter().zip(&truth) {
            assert_eq!(g["frame"], t["frame"]);
            assert!(g.get("refused").is_none(), "{side}: refused {g}");
            let dp = g["parallel_distance_mm"].as_f64().unwrap()
                - t["parallel_distance_mm"].as_f64().unwrap();
            let ds = g["skew_deg"].as_f64().unwrap() - t["skew_deg"].as_f64().unwrap();
            assert!(
                dp.abs() < 2.0,
                "{side} {}: parallel off by {dp:.2} mm",
                g["frame"]
            );
            // The edge's jitter leaves a frame's skew a tenth of a degree or so out; over the
            // frames it must stay within the target.
            assert!(
                ds.abs() < 0.3,
                "{side} {}: skew off by {ds:.3}°",
                g["frame"]
            );
            skew_ss += ds * ds;
            // 1.4 m ahead one image row spans about 16 mm of plate, so a single frame's edge
            // ahead is quantised that coarsely; never more than the 20 mm limit.
            if let Some(p) = g["perpendicular_distance_mm"].as_f64() {
                let dd = p - t["perpendicular_distance_mm"].as_f64().unwrap();
                assert!(
                    dd.abs() < 20.0,
                    "{side} {}: edge ahead off by {dd:.1} mm",
                    g["frame"]
                );
            }
            assert!(g["edge_points"].as_u64().unwrap() >= 40);
            assert!(g["quality"]["line_residual_mm"].is_number());
        }
        let skew_rmse = (skew_ss / 20.0).sqrt();
        assert!(skew_rmse <= 0.12, "{side}: skew RMSE {skew_rmse:.3}°");
    }
}

#[test]
fn aluminium_frames_are_refused_with_a_reason() {
    let d = dir("alu");
    render(&d, &["--profile", "aluminium-218lux"]);
    let cam = d.join("camera.yaml");
    let o = planner(&[
        "localize",
        "--camera",
        cam.to_str().unwrap(),
        "--thickness-mm",
        "12",
        "--edge",
        "right",
        "--json",
        d.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    for g in lines(&o) {
        assert!(g["parallel_distance_mm"].is_null(), "{g}");
        assert!(!g["refused"].as_str().unwrap().is_empty());
    }
}

#[test]
fn bad_frames_are_refused_by_name_and_the_others_go_on() {
    let d = dir("bad");
    render(&d, &[]);
    let good = d.join("frame-000.png");
    std::fs::write(d.join("garbage.png"), b"not a png").unwrap();
    let bytes = std::fs::read(&good).unwrap();
    std::fs::write(d.join("truncated.png"), &bytes[..bytes.len() / 3]).unwrap();
    // An 8-bit RGB frame: the wrong format.
    let mut rgb = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut rgb, 4, 4);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.write_header()
            .unwrap()
            .write_image_data(&[0u8; 48])
            .unwrap();
    }
    std::fs::write(d.join("rgb.png"), rgb).unwrap();
    // A 16-bit frame of the wrong size.
    let mut small = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut small, 8, 8);
        enc.set_color(png::ColorType::Grayscale);
        enc.set_depth(png::BitDepth::Sixteen);
        enc.write_header()
            .unwrap()
            .write_image_data(&[0u8; 128])
            .unwrap();
    }
    // The same frame's header rewritten to declare 65535 × 65535: refused from the header,
    // before a byte is decoded (it once took 8 GiB to find out).
    std::fs::write(d.join("huge.png"), declared_size(&small, 65535, 65535)).unwrap();
    std::fs::write(d.join("small.png"), small).unwrap();
    let cam = d.join("camera.yaml");
    let args = |names: &[&str]| {
        let mut v = vec![
            "localize".to_string(),
            "--camera".into(),
            cam.display().to_string(),
            "--thickness-mm".into(),
            "12".into(),
            "--edge".into(),
            "right".into(),
            "--json".into(),
        ];
        v.extend(names.iter().map(|n| d.join(n).display().to_string()));
        v
    };
    let a = args(&[
        "garbage.png",
        "truncated.png",
        "rgb.png",
        "small.png",
        "frame-000.png",
        "missing.png",
        "huge.png",
    ]);
    let o = Command::new(env!("CARGO_BIN_EXE_planner"))
        .args(&a)
        .output()
        .unwrap();
    // Unreadable frames are an error of the input: exit 1, with the count.
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("7 frame(s): 1 localized, 0 refused, 6 unreadable"),
        "{err}"
    );
    let got = lines(&o);
    assert_eq!(got.len(), 7);
    let reason = |i: usize| got[i]["refused"].as_str().unwrap_or("").to_string();
    assert!(
        reason(0).contains("garbage.png") && reason(0).contains("not a readable PNG"),
        "{}",
        reason(0)
    );
    assert!(reason(1).contains("truncated.png"), "{}", reason(1));
    assert!(
        reason(2).contains("rgb.png") && reason(2).contains("16-bit single-channel"),
        "{}",
        reason(2)
    );
    assert!(
        reason(3).contains("small.png") && reason(3).contains("8×8"),
        "{}",
        reason(3)
    );
    assert!(
        got[4].get("refused").is_none(),
        "the good frame goes on: {}",
        got[4]
    );
    assert!(reason(5).contains("missing.png"), "{}", reason(5));
    assert!(
        reason(6).contains("huge.png") && reason(6).contains("frame is 65535×65535"),
        "{}",
        reason(6)
    );
}

/// `png` with its IHDR's width and height replaced (and the chunk's CRC made again).
fn declared_size(png: &[u8], width: u32, height: u32) -> Vec<u8> {
    let mut out = png.to_vec();
    // Signature (8), length (4), "IHDR" (4), then width and height; the CRC covers type + data.
    out[16..20].copy_from_slice(&width.to_be_bytes());
    out[20..24].copy_from_slice(&height.to_be_bytes());
    let crc = crc32(&out[12..29]);
    out[29..33].copy_from_slice(&crc.to_be_bytes());
    out
}

fn crc32(bytes: &[u8]) -> u32 {
    let mut c = 0xffff_ffffu32;
    for &b in bytes {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xedb8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

#[test]
fn impossible_camera_files_name_the_field() {
    let d = dir("cam");
    render(&d, &["--count", "1"]);
    let frame = d.join("frame-000.png");
    for (text, field) in [
        (
            "intrinsics: {width: 848, height: 480, fx: 0, fy: 426, ppx: 424, ppy: 240, depth_scale: 0.001}\nmount: {x: 0.05, y: 0, z: 0.3, pitch_deg: 30}\n",
            "intrinsics.fx",
        ),
        (
            "intrinsics: {width: 848, height: 480, fx: .nan, fy: 426, ppx: 424, ppy: 240, depth_scale: 0.001}\nmount: {x: 0.05, y: 0, z: 0.3, pitch_deg: 30}\n",
            "intrinsics.fx = NaN",
        ),
        (
            "intrinsics: {width: 848, height: 480, fx: 426, fy: 426, ppx: 1000, ppy: 240, depth_scale: 0.001}\nmount: {x: 0.05, y: 0, z: 0.3, pitch_deg: 30}\n",
            "intrinsics.ppx",
        ),
        (
            "intrinsics: {width: 848, height: 480, fx: 426, fy: 426, ppx: 424, ppy: 240}\n",
            "missing field `mount`",
        ),
        (
            "intrinsics: {width: 848, fx: 426, fy: 426, ppx: 424, ppy: 240}\nmount: {x: 0.05, y: 0, z: 0.3, pitch_deg: 30}\n",
            "missing field `height`",
        ),
    ] {
        let cam = d.join("cam.yaml");
        std::fs::write(&cam, text).unwrap();
        let o = planner(&[
            "localize",
            "--camera",
            cam.to_str().unwrap(),
            "--thickness-mm",
            "12",
            "--edge",
            "right",
            frame.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(1), "{text}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(
            e.contains("cam.yaml:") && e.contains(field),
            "expected {field:?} in: {e}"
        );
    }
    let o = planner(&[
        "localize",
        "--camera",
        d.join("camera.yaml").to_str().unwrap(),
        "--thickness-mm",
        "NaN",
        "--edge",
        "right",
        frame.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--thickness-mm"));
}
