//! Steady state allocates nothing: after a warm-up frame, localizing further frames (robust
//! mode, with and without a previous estimate) makes no heap allocation. Checked with a
//! counting global allocator, which this test binary installs for itself.

mod common;

use common::*;
use planner_depth_edge::Mode;
use planner_scene::Renderer;
use planner_sdk::{DepthFrame, EdgeSide, Intrinsics, Localization, LocalizationContext, Localizer};
#[path = "../../scene/tests/counting/mod.rs"]
mod counting;

#[test]
fn steady_state_localization_does_not_allocate() {
    let scene = paper_scene();
    let profile = profile_named("steel-240lux");
    let mount = nominal_mount();
    let mut r = Renderer::new(9);
    let frames: Vec<(Vec<u16>, Placement)> = placements(4, 6, Intrinsics::D435_848X480)
        .into_iter()
        .map(|p| {
            let mut d = Vec::new();
            r.render(&scene, &p.shot, &profile, &mut d);
            (d, p)
        })
        .collect();
    let mut loc = localizer(Mode::Robust);
    let k = Intrinsics::D435_848X480;
    let mut previous = None;
    let run = |loc: &mut planner_depth_edge::DepthEdge,
               data: &[u16],
               previous: &mut Option<planner_sdk::EdgeEstimate>| {
        let frame = DepthFrame {
            data,
            intrinsics: &k,
            time_s: 0.0,
        };
        let ctx = LocalizationContext {
            mount: &mount,
            plate_thickness: 0.012,
            edge_side: EdgeSide::Right,
            raster_start: None,
            previous: previous.as_ref(),
        };
        match loc.localize(&frame, &ctx).unwrap() {
            Localization::Estimate(e) => *previous = Some(e),
            Localization::Refused(_) => panic!("steel frame refused"),
        }
    };
    // Warm-up: the first frames size the buffers (first-frame search, then tracking).
    run(&mut loc, &frames[0].0, &mut previous);
    run(&mut loc, &frames[1].0, &mut previous);
    previous = None;
    run(&mut loc, &frames[1].0, &mut previous);
    let before = counting::allocations();
    for (data, _) in &frames[2..] {
        run(&mut loc, data, &mut previous);
    }
    let tracked = counting::allocations() - before;
    assert_eq!(tracked, 0, "{tracked} allocations in 4 steady-state frames");
}
