//! `run.mcap`: what a run records for Foxglove, read back with the `mcap` crate. Identical
//! simulated runs give identical bytes; a run killed mid-way leaves a file readable up to its
//! last chunk.

use crate::common::{mission_file, planner, root, run_mission, scratch, summary};

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn out_dir(name: &str) -> PathBuf {
    scratch("mcap", name)
}

/// The example mission stopped at 20 s (frames go blank), recording every frame.
fn short_mission(name: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join("missions/receipt-2x1-steel.yaml")).unwrap();
    let text = text
        .replace("  seed: 1\n", "  seed: 1\n  blank_frames_after_s: 20\n")
        .replace("  depth_image_every: 10\n", "  depth_image_every: 1\n");
    mission_file("mcap", name, &text)
}

fn run(mission: &Path, out: &Path) {
    let o = run_mission(mission, out);
    assert_eq!(
        o.status.code(),
        Some(4),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Messages per topic, read linearly (as a reader of a cut file would).
fn topics(bytes: &[u8]) -> (BTreeMap<String, usize>, Option<String>) {
    let mut n = BTreeMap::new();
    let stream = mcap::MessageStream::new_with_options(
        bytes,
        enumset::enum_set!(mcap::read::Options::IgnoreEndMagic),
    )
    .expect("starts like an MCAP file");
    for m in stream {
        match m {
            Ok(m) => *n.entry(m.channel.topic.clone()).or_insert(0) += 1,
            Err(e) => return (n, Some(e.to_string())),
        }
    }
    (n, None)
}

#[test]
fn identical_simulated_runs_record_identical_files_with_every_channel() {
    let m = short_mission("twice");
    let (a, b) = (out_dir("a"), out_dir("b"));
    run(&m, &a);
    run(&m, &b);
    let fa = std::fs::read(a.join("run.mcap")).unwrap();
    let fb = std::fs::read(b.join("run.mcap")).unwrap();
    assert!(fa.len() > 1_000_000, "{} bytes", fa.len());
    assert!(
        fa == fb,
        "same seed, same bytes ({} vs {} bytes)",
        fa.len(),
        fb.len()
    );

    let (n, err) = topics(&fa);
    assert!(err.is_none(), "{err:?}");
    for t in [
        "/tf",
        "/tf_static",
        "/camera/depth/image_rect_raw",
        "/camera/depth/camera_info",
        "/edge/estimate",
        "/fusion/state",
        "/cmd/wheels",
        "/drive/status",
        "/mission/leg",
        "/plan",
        "/rosout",
    ] {
        assert!(
            n.get(t).copied().unwrap_or(0) > 0,
            "no messages on {t}: {n:?}"
        );
    }
    // One transform set, one fused state and one command per control tick, as track.csv.
    let ticks = std::fs::read_to_string(a.join("track.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    assert_eq!(n["/tf"], ticks);
    assert_eq!(n["/fusion/state"], ticks);
    assert_eq!(
        n["/camera/depth/image_rect_raw"],
        n["/camera/depth/camera_info"]
    );
    // Well-known schemas where one fits, JSON Schema for the rest; and the metadata.
    let summary = mcap::Summary::read(&fa)
        .unwrap()
        .expect("a finished file has a summary");
    let schema_of = |topic: &str| {
        let c = summary
            .channels
            .values()
            .find(|c| c.topic == topic)
            .unwrap();
        let s = c.schema.as_ref().unwrap();
        (
            s.name.clone(),
            s.encoding.clone(),
            c.message_encoding.clone(),
        )
    };
    assert_eq!(schema_of("/tf").0, "foxglove.FrameTransforms");
    assert_eq!(
        schema_of("/camera/depth/image_rect_raw").0,
        "foxglove.RawImage"
    );
    assert_eq!(
        schema_of("/camera/depth/camera_info").0,
        "foxglove.CameraCalibration"
    );
    assert_eq!(schema_of("/plan").0, "foxglove.SceneUpdate");
    assert_eq!(schema_of("/edge/points").0, "foxglove.PointCloud");
    assert_eq!(
        schema_of("/edge/estimate"),
        (
            "planner.EdgeEstimate".into(),
            "jsonschema".into(),
            "json".into()
        )
    );
    assert!(!summary.metadata_indexes.is_empty(), "metadata written");
    let needle = b"name: receipt-2x1-steel";
    assert!(
        fa.windows(needle.len()).any(|w| w == needle),
        "the mission text is in the metadata"
    );
    // An image is the localizer's frame: 848×480, 16UC1.
    let stream = mcap::MessageStream::new(&fa).unwrap();
    let img = stream
        .filter_map(Result::ok)
        .find(|m| m.channel.topic == "/camera/depth/image_rect_raw")
        .unwrap();
    assert!(img.data.len() > 848 * 480 * 2, "{} bytes", img.data.len());
    assert!(img.data.windows(5).any(|w| w == b"16UC1"));
    // Time is the run's clock from its start: a simulated run's is the mission's
    // `simulation.start_utc` (default 2026-01-01T00:00:00Z, 1767225600 s), the first tick one
    // control period after it.
    assert_eq!(img.log_time, 1_767_225_600_000_000_000 + 100_000_000);
    // The edge points are where the edge is: 200 mm to the crawler's right at the start.
    use prost::Message as _;
    let cloud = mcap::MessageStream::new(&fa)
        .unwrap()
        .filter_map(Result::ok)
        .find(|m| m.channel.topic == "/edge/points")
        .map(|m| foxglove::messages::PointCloud::decode(&m.data[..]).unwrap())
        .unwrap();
    assert_eq!(cloud.frame_id, "base_link");
    let ys: Vec<f32> = cloud
        .data
        .chunks_exact(12)
        .map(|p| f32::from_le_bytes(p[4..8].try_into().unwrap()))
        .collect();
    assert!(ys.len() > 100, "{} edge points", ys.len());
    let mean = ys.iter().sum::<f32>() / ys.len() as f32;
    assert!((mean + 0.2).abs() < 0.01, "edge points at y = {mean} m");
}

#[test]
fn frames_rendered_only_where_the_localizer_reads_give_the_run_of_whole_frames() {
    // Recording every image, every frame is made whole; recording none, only the first (no
    // intrinsics yet to make regions for) is.
    let whole = short_mission("whole");
    let text = std::fs::read_to_string(&whole)
        .unwrap()
        .replace("  depth_image_every: 1\n", "  depth_image_every: 0\n");
    let part = mission_file("mcap", "part", &text);
    let (a, b) = (out_dir("whole"), out_dir("part"));
    run(&whole, &a);
    run(&part, &b);
    let (sa, sb) = (summary(&a), summary(&b));
    let total = sa["frames"]["total"].as_u64().unwrap();
    assert!(total > 150, "{total} frames");
    let log = |d: &Path| std::fs::read_to_string(d.join("log.txt")).unwrap();
    let said = |n: u64| format!("frames: {total} taken, {n} of them asked for only the pixels");
    assert!(log(&a).contains(&said(0)), "{}", log(&a));
    assert!(log(&b).contains(&said(total - 1)), "{}", log(&b));
    let track = |d: &Path| std::fs::read_to_string(d.join("track.csv")).unwrap();
    assert!(
        track(&a) == track(&b),
        "the tracks differ: the localizer read a pixel its regions left out"
    );
    for k in ["localized", "refused", "total"] {
        assert_eq!(sa["frames"][k], sb["frames"][k], "{k}");
    }
}

#[test]
fn a_run_killed_mid_way_leaves_a_file_readable_to_its_last_chunk() {
    let m = root().join("missions/receipt-2x1-steel.yaml");
    let out = out_dir("killed");
    let mut child = crate::common::spawn_mission(&m, &out, &[]);
    // Wait until a few chunks are on disk, then pull the plug (SIGKILL: nothing is flushed).
    let file = out.join("run.mcap");
    let start = std::time::Instant::now();
    while std::fs::metadata(&file).map_or(0, |m| m.len()) < 4 << 20 {
        assert!(
            start.elapsed().as_secs() < 120,
            "the run wrote no recording"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it was killed"
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let bytes = std::fs::read(&file).unwrap();
    assert!(mcap::Summary::read(&bytes).is_err() || mcap::Summary::read(&bytes).unwrap().is_none());
    let (n, err) = topics(&bytes);
    let total: usize = n.values().sum();
    assert!(err.is_some(), "the cut file ends mid-record");
    assert!(total > 100, "{total} messages read before the cut: {n:?}");
    assert!(n.get("/tf").copied().unwrap_or(0) > 50, "{n:?}");
    assert!(n.contains_key("/plan"), "{n:?}");
}

/// `planner replay --json` of `mcap` with the paper's raster instead of the recorded setting,
/// into `out/paper`.
fn replay_as_the_paper(out: &Path, mcap: &Path) -> serde_json::Value {
    let cfg = out.join("paper.yaml");
    std::fs::write(&cfg, "mode: paper\n").unwrap();
    let o = planner(&[
        "replay",
        mcap.to_str().unwrap(),
        "--localization-config",
        cfg.to_str().unwrap(),
        "--out",
        out.join("paper").to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn replay_reproduces_every_estimate_and_command_and_shows_what_another_setting_would_do() {
    let m = short_mission("replay");
    let out = out_dir("replay");
    run(&m, &out);
    let mcap = out.join("run.mcap");
    let o = planner(&["replay", mcap.to_str().unwrap(), "--json"]);
    assert!(
        crate::common::completed(&o),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["identical"], true, "{}", v);
    assert!(
        v["estimates"]["count"].as_u64().unwrap() > 150,
        "{}",
        v["estimates"]["count"]
    );
    assert_eq!(v["estimates"]["count"], v["commands"]["count"]);
    // The replayed run stops where the recorded one did, for the same reason.
    let s = summary(&out);
    assert_eq!(v["stop"]["kind"], s["stop"]["kind"]);

    // The paper's raster on the same frames: other estimates, other commands.
    let p = replay_as_the_paper(&out, &mcap);
    assert_eq!(p["identical"], false);
    assert!(
        p["estimates"]["ticks_differing"].as_u64().unwrap() > 100,
        "{}",
        p["estimates"]["ticks_differing"]
    );
    let d = &p["estimates"]["differences"][0];
    assert!(
        d["recorded"].is_number() && d["replayed"].is_number(),
        "{d}"
    );

    // localize --mcap reads the same frames, each against the edge its leg followed (the
    // recording says, leg by leg: no --edge).
    let cam = out.join("camera.yaml");
    std::fs::write(
        &cam,
        "intrinsics: {width: 848, height: 480, fx: 426, fy: 426, ppx: 424, ppy: 240, depth_scale: 0.001}\nmount: {x: 0.05, y: 0, z: 0.3, pitch_deg: 30, roll_deg: 0, yaw_deg: 0}\n",
    )
    .unwrap();
    let o = planner(&[
        "localize",
        "--camera",
        cam.to_str().unwrap(),
        "--thickness-mm",
        "12",
        "--json",
        "--mcap",
        mcap.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let lines: Vec<serde_json::Value> = String::from_utf8(o.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert!(lines.len() > 150);
    let refused = lines.iter().filter(|l| l["refused"].is_string()).count();
    assert!(
        refused * 10 < lines.len(),
        "{refused} of {} frames refused",
        lines.len()
    );
    assert_eq!(lines[0]["frame"], "run.mcap#1");
    assert!((lines[0]["parallel_distance_mm"].as_f64().unwrap() - 200.0).abs() < 3.0);
}

/// The example records one depth image in ten: replay localizes those ticks again and gives
/// the others their recorded estimates, so the fusion and the controller still run on every
/// tick and reproduce every command; another localizer setting changes only what it can.
#[test]
fn replay_of_one_image_in_ten_recomputes_those_ticks_and_reproduces_every_command() {
    let text = std::fs::read_to_string(root().join("missions/receipt-2x1-steel.yaml"))
        .unwrap()
        .replace("  seed: 1\n", "  seed: 1\n  blank_frames_after_s: 20\n");
    assert!(text.contains("depth_image_every: 10"));
    let m = mission_file("mcap", "sparse", &text);
    let out = out_dir("sparse");
    run(&m, &out);
    let mcap = out.join("run.mcap");
    let o = planner(&["replay", mcap.to_str().unwrap(), "--json"]);
    assert!(
        crate::common::completed(&o),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["identical"], true, "{v}");
    assert_eq!(v["rounded"], false);
    let ticks = v["localizing_ticks"].as_u64().unwrap();
    let recomputed = v["recomputed_ticks_s"].as_array().unwrap();
    let n = recomputed.len() as u64;
    assert!(ticks > 150, "{ticks}");
    assert!(n * 10 >= ticks && n * 10 < ticks + 10, "{n} of {ticks}");
    assert_eq!(v["estimates"]["count"].as_u64(), Some(n));
    assert_eq!(v["as_recorded_ticks"].as_u64(), Some(ticks - n));
    assert!(v["commands"]["count"].as_u64().unwrap() >= ticks);
    let s = summary(&out);
    assert_eq!(v["stop"]["kind"], s["stop"]["kind"]);

    // The paper's raster re-computes the ticks with an image: its differences are there, and
    // the commands follow them.
    let p = replay_as_the_paper(&out, &mcap);
    let at: Vec<f64> = recomputed.iter().map(|t| t.as_f64().unwrap()).collect();
    let diffs = p["estimates"]["differences"].as_array().unwrap();
    assert!(diffs.len() > 10, "{p}");
    for d in diffs {
        let t = d["time_s"].as_f64().unwrap();
        assert!(
            at.iter().any(|a| (a - t).abs() < 1e-6),
            "a difference at {t} s, a tick replayed as recorded"
        );
    }
    assert!(p["commands"]["ticks_differing"].as_u64().unwrap() > 10);
}

#[test]
fn the_live_view_serves_the_run_on_the_foxglove_websocket_protocol() {
    use tungstenite::Message;
    use tungstenite::client::IntoClientRequest;
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let out = out_dir("live");
    let addr = format!("127.0.0.1:{port}");
    let mission = root().join("missions/receipt-2x1-steel.yaml");
    let mut child = crate::common::spawn_mission(&mission, &out, &["--live", &addr]);
    let start = std::time::Instant::now();
    let mut request = format!("ws://{addr}").into_client_request().unwrap();
    request
        .headers_mut()
        .insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
    let (mut ws, response) = loop {
        match tungstenite::connect(request.clone()) {
            Ok(c) => break c,
            Err(_) if start.elapsed().as_secs() < 30 => {
                std::thread::sleep(std::time::Duration::from_millis(100))
            }
            Err(e) => {
                let _ = child.kill();
                panic!("no live server on {addr}: {e}");
            }
        }
    };
    assert_eq!(
        response.headers()["Sec-WebSocket-Protocol"]
            .to_str()
            .unwrap(),
        "foxglove.sdk.v1"
    );
    // Channels are advertised; subscribe to the fused state and the plan.
    let mut ids: BTreeMap<String, u64> = BTreeMap::new();
    while !(ids.contains_key("/fusion/state") && ids.contains_key("/plan")) {
        assert!(
            start.elapsed().as_secs() < 60,
            "channels advertised: {ids:?}"
        );
        if let Message::Text(t) = ws.read().unwrap() {
            let v: serde_json::Value = serde_json::from_str(&t).unwrap();
            if v["op"] == "advertise" {
                for c in v["channels"].as_array().unwrap() {
                    ids.insert(
                        c["topic"].as_str().unwrap().into(),
                        c["id"].as_u64().unwrap(),
                    );
                }
            }
        }
    }
    let sub = serde_json::json!({"op": "subscribe", "subscriptions": [
        {"id": 1, "channelId": ids["/fusion/state"]},
        {"id": 2, "channelId": ids["/plan"]},
    ]});
    ws.send(Message::Text(sub.to_string().into())).unwrap();
    let (mut state, mut plan) = (None, false);
    while state.is_none() || !plan {
        assert!(start.elapsed().as_secs() < 90, "no messages received");
        if let Message::Binary(b) = ws.read().unwrap() {
            assert_eq!(b[0], 1, "a message data frame");
            let sub = u32::from_le_bytes(b[1..5].try_into().unwrap());
            let payload = &b[13..];
            match sub {
                1 => state = Some(serde_json::from_slice::<serde_json::Value>(payload).unwrap()),
                2 => plan = !payload.is_empty(),
                _ => {}
            }
        }
    }
    let s = state.unwrap();
    assert!(s["edge_mm"].as_f64().unwrap() > 100.0, "{s}");
    let _ = ws.close(None);
    child.kill().unwrap();
    child.wait().unwrap();
}
