//! Localization speed on one frame, robust and paper modes, 848×480 and 1280×720.
//! Run with `cargo bench -p planner-depth-edge`.

use criterion::{Criterion, criterion_group, criterion_main};
use planner_depth_edge::{Config, DepthEdge, Mode};
use planner_scene::{Renderer, Scene, Shot, profile};
use planner_sdk::math::Point3;
use planner_sdk::{
    CameraMount, DepthFrame, EdgeSide, Intrinsics, Localization, LocalizationContext, Localizer,
    Pose2,
};
use std::hint::black_box;

const D435_1280X720: Intrinsics = Intrinsics {
    width: 1280,
    height: 720,
    fx: 640.0,
    fy: 640.0,
    ppx: 640.0,
    ppy: 360.0,
    depth_scale: 0.001,
};

fn bench(c: &mut Criterion) {
    let mount = CameraMount {
        position: Point3::new(0.05, 0.0, 0.30),
        yaw: 0.0,
        pitch: 30f64.to_radians(),
        roll: 0.0,
    };
    let scene = Scene::flat(2.0, 1.0, 0.012);
    let p = profile::by_name("steel-240lux").unwrap();
    for k in [Intrinsics::D435_848X480, D435_1280X720] {
        let shot = Shot {
            pose: Pose2::new(0.6, 0.2, 0.01),
            mount,
            intrinsics: k,
        };
        let mut data = Vec::new();
        Renderer::new(3).render(&scene, &shot, &p, &mut data);
        for mode in [Mode::Robust, Mode::Paper] {
            let mut loc = DepthEdge::new(Config {
                mode,
                ..Config::default()
            });
            let frame = DepthFrame {
                data: &data,
                intrinsics: &k,
                time_s: 0.0,
            };
            let first = LocalizationContext {
                mount: &mount,
                plate_thickness: 0.012,
                edge_side: EdgeSide::Right,
                raster_start: None,
                previous: None,
            };
            let Localization::Estimate(prev) = loc.localize(&frame, &first).unwrap() else {
                panic!("bench frame refused")
            };
            let tracking = LocalizationContext {
                previous: Some(&prev),
                ..first
            };
            let name = format!("{mode:?} {}x{}", k.width, k.height).to_lowercase();
            c.bench_function(&format!("{name} tracking"), |b| {
                b.iter(|| {
                    loc.localize(black_box(&frame), black_box(&tracking))
                        .unwrap()
                })
            });
            c.bench_function(&format!("{name} first frame"), |b| {
                b.iter(|| loc.localize(black_box(&frame), black_box(&first)).unwrap())
            });
        }
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30);
    targets = bench
}
criterion_main!(benches);
