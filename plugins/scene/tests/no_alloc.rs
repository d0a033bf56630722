//! Steady state allocates nothing: once a renderer has made its fields and sized its buffers,
//! rendering further frames (every profile family, plates shaped or not, a new pose each frame)
//! makes no heap allocation. Checked with a counting global allocator, which this test binary
//! installs for itself.

use planner_scene::{Profile, Renderer, Scene, paper_plate, placements, profile, reference_mount};
use planner_sdk::{EdgeSide, Intrinsics};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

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
            let before = ALLOCATIONS.load(Ordering::Relaxed);
            for s in &shots {
                r.render(scene, &s.shot, p, &mut out);
            }
            let made = ALLOCATIONS.load(Ordering::Relaxed) - before;
            assert_eq!(
                made,
                0,
                "{made} allocations rendering {} frames",
                shots.len()
            );
        }
    }
}
