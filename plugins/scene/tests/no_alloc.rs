//! Steady state allocates nothing: once a renderer has made its fields and sized its buffers,
//! rendering further frames (every profile family, plates shaped or not, a new pose each frame)
//! makes no heap allocation. Checked with a counting global allocator, which this test binary
//! installs for itself.

use planner_scene::{Profile, Renderer, Scene, paper_plate, placements, profile, reference_mount};
use planner_sdk::{EdgeSide, Intrinsics};
mod counting;

#[test]
fn steady_state_rendering_does_not_allocate() {
    let flat = paper_plate();
    let shaped = Scene {
        edge_radius: 0.003,
        bow: 0.005,
        ..paper_plate()
    };
    let shots = placements(
        &flat,
        &reference_mount(),
        Intrinsics::D435_848X480,
        EdgeSide::Right,
        1,
        8,
    );
    let profiles = [
        profile::by_name("steel-240lux").unwrap(),
        profile::by_name("aluminium-218lux").unwrap(),
        profile::by_name("steel-240lux-per-pixel").unwrap(),
        Profile::EXACT,
    ];
    for p in &profiles {
        for scene in [&flat, &shaped] {
            let mut r = Renderer::new(7);
            let mut out = Vec::new();
            // Warm-up: the profile's fields and the buffers.
            r.render(scene, &shots[0].shot, p, &mut out);
            let before = counting::allocations();
            for s in &shots {
                r.render(scene, &s.shot, p, &mut out);
            }
            let made = counting::allocations() - before;
            assert_eq!(
                made,
                0,
                "{made} allocations rendering {} frames",
                shots.len()
            );
        }
    }
}
