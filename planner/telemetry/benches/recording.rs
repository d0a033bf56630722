//! What recording `run.mcap` costs per control tick: the transforms, fused state, command and
//! drive status of a tick, the localizer's estimate, the encoders, and (every
//! `depth_image_every` ticks) the 848×480 depth image with its calibration, compressed with
//! zstd into the file. Run with `cargo bench -p planner --bench recording`; with
//! `--features ros2`, the same ticks published by the ROS 2 bridge too, with nobody listening
//! and with a subscriber taking every sample.

use criterion::{Criterion, criterion_group, criterion_main};
use planner_exec::telemetry::{Telemetry, Tick, Truth};
use planner_sdk::{
    DriveStatus, EdgeEstimate, EdgeSide, EncoderCounts, EstimateQuality, Intrinsics, Pose2,
};
use planner_telemetry::recording::Recording;
use std::path::Path;

const MISSION: &str = "
plate: {id: BENCH, length_mm: 2000, width_mm: 1000, thickness_mm: 12, material: steel}
pattern: {preset: receipt-grid}
start: {edge: south, offset_mm: 200, distance_to_edge_ahead_mm: 1400}
";

fn bench(c: &mut Criterion) {
    let m = planner_mission::load_str(MISSION, Path::new("bench.yaml")).expect("bench mission");
    let plan = planner_plan::plan(&m);
    let k = Intrinsics::D435_848X480;
    // A frame like the simulator's: a plate with noise, so that compression has work to do.
    let frame: Vec<u16> = (0..k.width * k.height)
        .map(|i| 500 + ((i * 2_654_435_761u32) >> 27) as u16 + (i / k.width) as u16)
        .collect();
    let e = EdgeEstimate {
        edge_side: EdgeSide::Right,
        parallel_distance: 0.2,
        skew: 0.001,
        perpendicular_distance: Some(1.4),
        quality: EstimateQuality::default(),
    };
    let dir = std::env::temp_dir().join(format!("planner-bench-rec-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (every, name) in [
        (1u32, "tick with a depth image"),
        (0, "tick without images"),
    ] {
        let mut rec = Recording::create(
            &dir.join("bench.mcap"),
            &plan,
            MISSION,
            &[],
            0,
            planner_telemetry::recording::Pace::AsFastAsPossible,
        )
        .unwrap();
        let ticks = run(c, name, &mut rec, every == 1, &frame, &k, &e);
        rec.close().unwrap();
        let size = std::fs::metadata(dir.join("bench.mcap")).unwrap().len();
        eprintln!(
            "{name}: {ticks} ticks, {:.1} MB, {:.0} kB per tick, {:.0} MB per minute at 10 Hz",
            size as f64 / 1e6,
            size as f64 / ticks as f64 / 1e3,
            size as f64 / ticks as f64 * 600.0 / 1e6
        );
    }
    let _ = std::fs::remove_dir_all(dir);
    #[cfg(feature = "ros2")]
    ros2(c, &plan, &frame, &k, &e);
}

/// Ticks `o` as the control loop does, for as long as criterion asks; returns how many.
fn run(
    c: &mut Criterion,
    name: &str,
    o: &mut dyn Telemetry,
    image: bool,
    frame: &[u16],
    k: &Intrinsics,
    e: &EdgeEstimate,
) -> u64 {
    let mut t = 0.0;
    let mut ticks = 0u64;
    c.bench_function(name, |b| {
        b.iter(|| {
            t += 0.1;
            ticks += 1;
            o.encoders(
                t,
                &EncoderCounts {
                    left: ticks as i64,
                    right: ticks as i64,
                },
            );
            if image {
                o.frame(t, frame, k);
            }
            o.estimate(t, 1, Some(e), None);
            o.tick(&Tick {
                t,
                leg: 1,
                kind: "scan",
                pose: Pose2::new(0.5, 0.2, 0.0),
                state: (0.2, 0.0, 1.4),
                localizing: true,
                measurement: Some(e),
                refused: None,
                cmd: (0.04, 0.04),
                drive: Some(&DriveStatus::Ready),
                truth: Some(Truth {
                    pose: Pose2::new(0.5, 0.2, 0.0),
                    edge: (0.2, 0.0),
                    clearance: 0.2,
                }),
            });
        })
    });
    ticks
}

/// The ROS 2 bridge's cost per tick, alone on its domain and with a subscriber taking the images.
#[cfg(feature = "ros2")]
fn ros2(
    c: &mut Criterion,
    plan: &planner_plan::plan::Plan,
    frame: &[u16],
    k: &Intrinsics,
    e: &EdgeEstimate,
) {
    use planner_telemetry::ros2::msg::{Image, Typed};
    use planner_telemetry::ros2::{Bridge, Plugins, Ros2Options};
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
    let domain = 180 + (std::process::id() % 40) as u16;
    let opts = Ros2Options {
        domain_id: domain,
        epoch_ns: 0,
    };
    let plugins = Plugins {
        localizer: "depth-edge",
        drive: "sim",
        probe: "sim-ut",
    };
    let switches = planner_exec::RunOptions::default();
    let mut bridge = Bridge::start(plan, &plugins, &opts, &switches).unwrap();
    run(
        c,
        "ROS 2 tick with a depth image, nobody listening",
        &mut bridge,
        true,
        frame,
        k,
        e,
    );
    let (quit, got) = (
        Arc::new(AtomicBool::new(false)),
        Arc::new(AtomicU64::new(0)),
    );
    let listener = {
        let (quit, got) = (quit.clone(), got.clone());
        std::thread::spawn(move || {
            use ros2_client::*;
            let ctx = Context::with_options(ContextOptions::new().domain_id(domain)).unwrap();
            let mut node = ctx
                .new_node(NodeName::new("/", "bench").unwrap(), NodeOptions::new())
                .unwrap();
            let qos = QosProfile::subscription_default()
                .reliability_reliable(qos::WhenFull::DEFAULT)
                .history(qos::History::KeepLast { depth: 2 });
            let t = node
                .create_topic(
                    &Name::parse("/camera/depth/image_rect_raw").unwrap(),
                    MessageTypeName::new(Image::TYPE.0, Image::TYPE.1),
                    &qos,
                )
                .unwrap();
            let sub = node.create_subscription::<Image>(&t, Some(qos)).unwrap();
            while !quit.load(Ordering::Relaxed) {
                while let Ok(Some(_)) = sub.take() {
                    got.fetch_add(1, Ordering::Relaxed);
                }
                std::thread::sleep(std::time::Duration::from_millis(1));
            }
        })
    };
    // Let discovery match the two before measuring.
    std::thread::sleep(std::time::Duration::from_secs(2));
    let ticks = run(
        c,
        "ROS 2 tick with a depth image, one subscriber",
        &mut bridge,
        true,
        frame,
        k,
        e,
    );
    std::thread::sleep(std::time::Duration::from_millis(500));
    quit.store(true, Ordering::Relaxed);
    listener.join().unwrap();
    eprintln!(
        "ROS 2: the subscriber took {} of {ticks} images (keep last 2; the rest superseded)",
        got.load(Ordering::Relaxed)
    );
    bridge.close().unwrap();
}

criterion_group!(benches, bench);
criterion_main!(benches);
