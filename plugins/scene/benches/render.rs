//! One 848×480 depth frame of the paper's static placement, per profile family: the cost a
//! simulated run pays ten times a second of mission time (one core; and the calibrated profile
//! on two threads, as the simulator renders); the regions the robust localizer asks for; and a
//! plate with rounded edges and a bow.

use criterion::{Criterion, criterion_group, criterion_main};
use planner_scene::{Renderer, paper_plate, placements, profile, reference_mount};
use planner_sdk::{EdgeSide, Intrinsics, Regions, Window};
use std::hint::black_box;

/// The paper's plate and eight placements on it.
fn paper_shots() -> (planner_scene::Scene, Vec<planner_scene::Placement>) {
    let scene = paper_plate();
    let shots = placements(
        &scene,
        &reference_mount(),
        Intrinsics::D435_848X480,
        EdgeSide::Right,
        1,
        8,
    );
    (scene, shots)
}

fn render(c: &mut Criterion) {
    let (scene, shots) = paper_shots();
    for (name, threads) in [
        ("steel-240lux", 1),
        ("steel-240lux-per-pixel", 1),
        ("exact", 1),
        // As the simulator renders where it has two cores.
        ("steel-240lux", 2),
    ] {
        let p = if name == "exact" {
            planner_scene::Profile::EXACT
        } else {
            profile::by_name(name).expect("known profile")
        };
        let mut r = Renderer::new(3).with_threads(threads);
        let mut out = Vec::new();
        let mut i = 0;
        let label = match threads {
            1 => format!("render 848x480 {name}"),
            n => format!("render 848x480 {name} on {n} threads"),
        };
        c.bench_function(&label, |b| {
            b.iter(|| {
                // The same mount, a new pose each frame, as a moving crawler's camera sees.
                let s = &shots[i % shots.len()];
                let mut shot = s.shot;
                shot.mount = reference_mount();
                r.render(&scene, &shot, &p, &mut out);
                i += 1;
                black_box(&out);
            })
        });
    }
}

/// The windows `depth-edge` asks for on the reference mount, the edge 0.2 m off on the right:
/// tracking it with the edge ahead 1.1 m off, and searching for the edge ahead.
fn localizer_regions(tracking: bool) -> Regions {
    let mut r = Regions::default();
    let window = |rows: std::ops::Range<u32>, cols| Window {
        rows,
        row_step: 1,
        cols,
    };
    r.push(Window {
        rows: 192..480,
        row_step: 6,
        cols: 4..844,
    });
    r.push(window(141..453, 448..848));
    r.push(if tracking {
        window(107..234, 183..666)
    } else {
        window(55..480, 0..848)
    });
    r
}

fn render_regions(c: &mut Criterion) {
    let (scene, shots) = paper_shots();
    let p = profile::by_name("steel-240lux").expect("known profile");
    for (what, tracking) in [("tracking", true), ("searching ahead", false)] {
        let regions = localizer_regions(tracking);
        let mut r = Renderer::new(3);
        let mut out = Vec::new();
        let mut i = 0;
        c.bench_function(
            &format!("render 848x480 steel-240lux, the localizer's regions {what}"),
            |b| {
                b.iter(|| {
                    let mut shot = shots[i % shots.len()].shot;
                    shot.mount = reference_mount();
                    r.render_in(&scene, &shot, &p, Some(&regions), &mut out);
                    i += 1;
                    black_box(&out);
                })
            },
        );
    }
}

/// The calibrated profile on a plate with an as-rolled edge (3 mm radius) and a 4 mm bow: every
/// pixel cast on its own, where a flat plate's rows are cast from the run where they meet it.
fn render_shaped(c: &mut Criterion) {
    let (mut scene, shots) = paper_shots();
    scene.edge_radius = 0.003;
    scene.bow = 0.004;
    let p = profile::by_name("steel-240lux").expect("known profile");
    let mut r = Renderer::new(3);
    let mut out = Vec::new();
    let mut i = 0;
    c.bench_function(
        "render 848x480 steel-240lux, rounded and bowed plate",
        |b| {
            b.iter(|| {
                let mut shot = shots[i % shots.len()].shot;
                shot.mount = reference_mount();
                r.render(&scene, &shot, &p, &mut out);
                i += 1;
                black_box(&out);
            })
        },
    );
}

criterion_group!(benches, render, render_regions, render_shaped);
criterion_main!(benches);
