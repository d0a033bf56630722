//! The paper's static protocol on rendered frames (seeded, deterministic): the robust mode's
//! accuracy targets asserted with a margin, refusal where the frame cannot be trusted, and the
//! paper mode's figures beside the robust mode's on the same frames.

mod common;

use common::*;
use planner_depth_edge::Mode;
use planner_scene::{Renderer, Scene, Shot, profile, truth};
use planner_sdk::{EdgeSide, Intrinsics, Localization, PlateEdge, Pose2, Travel};

const SEEDS: [u64; 3] = [1, 2, 3];

/// Targets for the robust mode on the calibrated steel profile at 240 lux (the paper measured
/// 3.7 mm / 0.10° with its algorithm on real hardware): parallel ≤ 1 mm, skew ≤ 0.1°, edge ahead
/// ≤ 10 mm. The parallel distance with a margin; the skew's target over the three seeds' 60
/// frames (measured 0.094°), each seed's 20 within 0.12° (0.086–0.104°: see `stereo.rs`).
#[test]
fn robust_mode_meets_the_targets_on_steel_at_240_lux() {
    let p = profile_named("steel-240lux");
    let mut skews = Vec::new();
    for seed in SEEDS {
        let e = protocol(&p, Mode::Robust, seed);
        assert_eq!(e.refused, 0, "seed {seed}: every steel frame is usable");
        assert!(
            rmse(&e.parallel) * 1e3 <= 0.9,
            "seed {seed}: parallel {:.2} mm",
            rmse(&e.parallel) * 1e3
        );
        assert!(
            rmse(&e.skew).to_degrees() <= 0.12,
            "seed {seed}: skew {:.3}°",
            rmse(&e.skew).to_degrees()
        );
        skews.extend_from_slice(&e.skew);
        // 1.4 m off, a bow of the plate too slight to be found where it was seen could move the
        // edge ahead by more than 20 mm with its fit's noise: not vouched for.
        assert!(
            e.perpendicular.is_empty(),
            "seed {seed}: edge ahead reported in {} of 20 frames 1.4 m off",
            e.perpendicular.len()
        );
    }
    let skew = rmse(&skews).to_degrees();
    assert!(skew <= 0.1, "skew {skew:.3}° over the three seeds");
}

/// On every profile, no frame with an error above 20 mm is reported as valid (the stereo
/// profiles with the reference camera's calibration, the per-pixel ones, which bleed nothing,
/// without).
#[test]
fn no_profile_yields_a_reported_error_above_20_mm() {
    for p in profile::PROFILES {
        for seed in SEEDS {
            let bleed = if p.per_pixel() {
                planner_depth_edge::EdgeBleed::default()
            } else {
                planner_depth_edge::bleed::REFERENCE
            };
            let e = protocol_on(&paper_scene(), &p, bleed, EdgeSide::Right, seed);
            assert!(
                e.worst_reported <= 0.020,
                "{} seed {seed}: a reported error of {:.1} mm",
                p.name,
                e.worst_reported * 1e3
            );
        }
    }
}

#[test]
fn polished_aluminium_is_refused() {
    let p = profile_named("aluminium-218lux");
    for seed in SEEDS {
        let e = protocol(&p, Mode::Robust, seed);
        assert_eq!(
            e.refused,
            20,
            "seed {seed}: {} aluminium frames were reported",
            20 - e.refused
        );
        // The paper's raster reports them, badly (the paper saw 202.9 mm RMSE).
        let paper = protocol(&p, Mode::Paper, seed);
        assert!(
            rmse(&paper.parallel) > 0.02,
            "paper mode on aluminium: {:.1} mm",
            rmse(&paper.parallel) * 1e3
        );
    }
}

/// Table 4's columns for both modes on the same frames, printed (`--nocapture`), and the robust
/// mode better than the paper's on every steel profile.
#[test]
fn robust_beats_the_papers_raster_on_the_same_frames() {
    println!(
        "{:<18} {:>22} {:>22}",
        "profile", "robust edge/skew/ahead", "paper edge/skew/ahead"
    );
    for p in profile::PROFILES {
        let r = protocol(&p, Mode::Robust, 1);
        let q = protocol(&p, Mode::Paper, 1);
        let fmt = |e: &Errors| {
            if e.parallel.is_empty() {
                format!("refused {}/20", e.refused)
            } else {
                format!(
                    "{:.1} mm {:.2}° {:.1} mm",
                    rmse(&e.parallel) * 1e3,
                    rmse(&e.skew).to_degrees(),
                    rmse(&e.perpendicular) * 1e3
                )
            }
        };
        println!("{:<18} {:>22} {:>22}", p.name, fmt(&r), fmt(&q));
        // In ordinary light (the robust mode calibrated for it); at 2 lux the edge's jitter
        // limits both alike.
        if p.name.starts_with("steel") && !p.per_pixel() && p.name != "steel-2lux" {
            assert!(rmse(&r.parallel) < rmse(&q.parallel), "{}", p.name);
            assert!(rmse(&r.skew) < rmse(&q.skew), "{}", p.name);
        }
    }
}

#[test]
fn a_frame_with_no_plate_is_refused() {
    // The crawler set down beyond the plate: the camera sees floor only.
    let scene = Scene::flat(0.05, 0.05, 0.012);
    let shot = Shot {
        pose: Pose2::new(3.0, 3.0, 0.0),
        mount: nominal_mount(),
        intrinsics: Intrinsics::D435_848X480,
    };
    let mut data = Vec::new();
    Renderer::new(1).render(&scene, &shot, &profile_named("steel-240lux"), &mut data);
    let p = Placement {
        shot,
        truth: truth(&scene, &shot.pose, PlateEdge::South, Travel::East),
        pitch_error: 0.0,
        roll_error: 0.0,
    };
    let mut loc = localizer(Mode::Robust);
    match localize(&mut loc, &data, &p, EdgeSide::Right) {
        Localization::Refused(r) => assert!(r.reason.contains("edge"), "{}", r.reason),
        Localization::Estimate(e) => panic!("reported {e:?} with no plate in view"),
    }
    // And an empty frame.
    let zeros = vec![0u16; data.len()];
    match localize(&mut loc, &zeros, &p, EdgeSide::Right) {
        Localization::Refused(r) => assert!(r.reason.contains("no depth"), "{}", r.reason),
        Localization::Estimate(e) => panic!("reported {e:?} from an empty frame"),
    }
}

#[test]
fn left_edge_side_mirrors_the_right() {
    // Heading west along the north edge of the paper plate: the edge is on the right. Heading
    // east 200 mm below the north edge: it is on the left.
    let scene = paper_scene();
    let mut data = Vec::new();
    let mut loc = localizer(Mode::Robust);
    for (pose, edge, travel, side) in [
        (
            Pose2::new(0.6, 0.8, 0.01),
            PlateEdge::North,
            Travel::East,
            EdgeSide::Left,
        ),
        (
            Pose2::new(1.4, 0.8, std::f64::consts::PI + 0.01),
            PlateEdge::North,
            Travel::West,
            EdgeSide::Right,
        ),
    ] {
        let shot = Shot {
            pose,
            mount: nominal_mount(),
            intrinsics: Intrinsics::D435_848X480,
        };
        Renderer::new(5).render(&scene, &shot, &profile_named("steel-240lux"), &mut data);
        let t = truth(&scene, &pose, edge, travel);
        assert_eq!(t.side, side);
        let p = Placement {
            shot,
            truth: t,
            pitch_error: 0.0,
            roll_error: 0.0,
        };
        match localize(&mut loc, &data, &p, side) {
            Localization::Estimate(e) => {
                assert!(
                    (e.parallel_distance - t.parallel_distance).abs() < 2e-3,
                    "{side}: {e:?} vs {t:?}"
                );
                assert!(
                    (e.skew - t.skew).abs() < 0.2f64.to_radians(),
                    "{side}: skew {} vs {}",
                    e.skew,
                    t.skew
                );
                assert_eq!(e.edge_side, side);
            }
            Localization::Refused(r) => panic!("{side}: refused: {}", r.reason),
        }
    }
}

#[test]
fn noise_free_frames_give_the_edge_line_within_half_a_millimetre() {
    let scene = paper_scene();
    let mut loc = with_bleed(Mode::Robust, planner_depth_edge::EdgeBleed::default());
    let mut data = Vec::new();
    let (mut par, mut skew) = (Vec::new(), Vec::new());
    for p in placements(11, 12, Intrinsics::D435_848X480) {
        Renderer::render_exact(&scene, &p.shot, &mut data);
        match localize(&mut loc, &data, &p, EdgeSide::Right) {
            Localization::Estimate(e) => {
                par.push(e.parallel_distance - p.truth.parallel_distance);
                skew.push(e.skew - p.truth.skew);
            }
            Localization::Refused(r) => panic!("noise-free frame refused: {}", r.reason),
        }
    }
    let worst_par = par.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    assert!(
        worst_par <= 0.5e-3,
        "worst parallel error {:.3} mm",
        worst_par * 1e3
    );
    assert!(
        rmse(&skew).to_degrees() <= 0.02,
        "skew RMSE {:.4}°",
        rmse(&skew).to_degrees()
    );
}

/// The paper's raster approaching the edge ahead (the end of its dynamic test: 0.4 m from it):
/// shortened to end 20 mm before that edge, it must not take in segments beyond, where the plate's
/// corner lies (one such segment had put the edge 37 mm off at 0.45 m).
#[test]
fn the_papers_raster_shortened_before_the_edge_ahead_stays_on_the_plate() {
    use planner_sdk::{DepthFrame, EdgeEstimate, LocalizationContext, Localizer};
    let scene = paper_scene();
    let p = profile_named("steel-240lux");
    let mount = nominal_mount();
    for ahead in [1.4, 0.9, 0.7, 0.55, 0.5, 0.45] {
        let mut loc = localizer(Mode::Paper);
        let mut errors = Vec::new();
        for seed in 0..20u64 {
            let shot = Shot {
                pose: Pose2::new(2.0 - ahead, 0.2, 0.0),
                mount,
                intrinsics: Intrinsics::D435_848X480,
            };
            let mut data = Vec::new();
            Renderer::new(seed).render(&scene, &shot, &p, &mut data);
            // As in a run: the previous frame's estimate tells where the edge ahead is.
            let previous = EdgeEstimate {
                edge_side: EdgeSide::Right,
                parallel_distance: 0.2,
                skew: 0.0,
                perpendicular_distance: Some(ahead),
                quality: Default::default(),
            };
            let frame = DepthFrame {
                data: &data,
                intrinsics: &shot.intrinsics,
                time_s: 0.0,
            };
            let ctx = LocalizationContext {
                mount: &mount,
                plate_thickness: 0.012,
                edge_side: EdgeSide::Right,
                raster_start: None,
                previous: Some(&previous),
            };
            if let Localization::Estimate(e) = loc.localize(&frame, &ctx).unwrap() {
                errors.push(e.parallel_distance - 0.2);
            }
        }
        let worst = errors.iter().fold(0f64, |a, e| a.max(e.abs())) * 1e3;
        assert!(
            errors.len() >= 15,
            "{ahead} m ahead: {} of 20 answered",
            errors.len()
        );
        // A shorter raster projects its noise further: a few millimetres, not centimetres.
        assert!(worst <= 10.0, "{ahead} m ahead: worst {worst:.1} mm");
    }
}
