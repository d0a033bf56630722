//! What recording `run.mcap` costs per control tick: the transforms, fused state, command and
//! drive status of a tick, the localizer's estimate, the encoders, and (every
//! `depth_image_every` ticks) the 848×480 depth image with its calibration, compressed with
//! zstd into the file. Run with `cargo bench -p planner --bench recording`.

use criterion::{Criterion, criterion_group, criterion_main};
use planner::exec::recording::Recording;
use planner::exec::telemetry::{Telemetry, Tick};
use planner_sdk::{EdgeEstimate, EdgeSide, EncoderCounts, EstimateQuality, Intrinsics, Pose2};
use std::path::Path;

const MISSION: &str = "
plate: {id: BENCH, length_mm: 2000, width_mm: 1000, thickness_mm: 12, material: steel}
pattern: {preset: receipt-grid}
start: {edge: south, offset_mm: 200, distance_to_edge_ahead_mm: 1400}
";

fn bench(c: &mut Criterion) {
    let m = planner::mission::load_str(MISSION, Path::new("bench.yaml")).expect("bench mission");
    let plan = planner::plan(&m);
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
        let mut rec = Recording::create(&dir.join("bench.mcap"), &plan, MISSION, &[]).unwrap();
        let mut t = 0.0;
        let mut ticks = 0u64;
        c.bench_function(name, |b| {
            b.iter(|| {
                t += 0.1;
                ticks += 1;
                rec.encoders(
                    t,
                    &EncoderCounts {
                        left: ticks as i64,
                        right: ticks as i64,
                    },
                );
                if every == 1 {
                    rec.frame(t, &frame, &k);
                }
                rec.estimate(t, 1, Some(&e), None);
                rec.tick(&Tick {
                    t,
                    leg: 1,
                    pose: Pose2::new(0.5, 0.2, 0.0),
                    state: (0.2, 0.0, 1.4),
                    cmd: (0.04, 0.04),
                    drive: "ready",
                    truth: Some(Pose2::new(0.5, 0.2, 0.0)),
                });
            })
        });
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
}

criterion_group!(benches, bench);
criterion_main!(benches);
