//! The robust mode on the stereo-faithful camera (seeded, with margins): what stereo depth
//! really does at a plate's edge, one artefact at a time and all together, each with the
//! camera's bleed measured first as `planner calibrate` does; thin plates; and the per-pixel
//! stress profile, which must be refused or stay within 20 mm.

mod common;

use common::*;
use planner_depth_edge::{Config, DepthEdge, EdgeBleed};
use planner_scene::{Profile, Renderer, Scene, Shot, paper_plate, placements_ahead, profile};
use planner_sdk::{
    CameraMount, DepthFrame, EdgeEstimate, EdgeSide, EstimateQuality, Intrinsics, Localization,
    LocalizationContext, Localizer, Pose2,
};

/// The reference camera rendering `scene` with `profile` and handing each frame to a
/// localizer, as a leg would: the edge on `side`, the raster from `raster_start`.
struct Rig {
    renderer: Renderer,
    data: Vec<u16>,
    scene: Scene,
    profile: Profile,
    side: EdgeSide,
    /// Where the camera truly is (the localizer is told the nominal mount).
    mount: CameraMount,
}

impl Rig {
    fn new(scene: Scene, profile: Profile, side: EdgeSide) -> Rig {
        Rig {
            renderer: Renderer::new(5),
            data: Vec::new(),
            scene,
            profile,
            side,
            mount: nominal_mount(),
        }
    }

    /// The frame seen from `pose`, localized by `loc` with the raster from `raster_start`,
    /// `previous` (the truth's distances) as the last estimate when given.
    fn localize(
        &mut self,
        loc: &mut DepthEdge,
        pose: Pose2,
        raster_start: Option<f64>,
        previous: Option<(f64, f64, Option<f64>)>,
    ) -> Localization {
        let (k, mount) = (Intrinsics::D435_848X480, nominal_mount());
        let shot = Shot {
            pose,
            mount: self.mount,
            intrinsics: k,
        };
        self.renderer
            .render(&self.scene, &shot, &self.profile, &mut self.data);
        let previous = previous.map(|(d, skew, ahead)| EdgeEstimate {
            edge_side: self.side,
            parallel_distance: d,
            skew,
            perpendicular_distance: ahead,
            quality: EstimateQuality::default(),
        });
        let ctx = LocalizationContext {
            mount: &mount,
            plate_thickness: self.scene.thickness,
            edge_side: self.side,
            raster_start,
            previous: previous.as_ref(),
        };
        let frame = DepthFrame {
            data: &self.data,
            intrinsics: &k,
            time_s: 0.0,
        };
        loc.localize(&frame, &ctx).expect("no plugin fault")
    }
}

const SEEDS: [u64; 2] = [1, 2];

/// The targets: parallel RMSE ≤ 1 mm, skew RMSE ≤ 0.1°, edge-ahead RMSE ≤ 10 mm, no answered
/// frame more than 20 mm off on any distance, asserted at the targets (measured parallel
/// 0.29–0.78 mm, worst 1.7 mm). The paper's placements are 1.4 m from the edge ahead,
/// beyond where it is vouched for: [`meets_targets_near_the_edge_ahead`] holds it.
///
/// The skew's target over both seeds' 40 frames (measured 0.05–0.097°, every artefact and side);
/// 20 frames' RMS scatters about it, to 0.103–0.109° on some other seeds, so each seed is held
/// to 0.12°. Its mean within 0.05° (measured −0.044° to +0.019°): a bias no single frame shows,
/// as a bow once made (−0.096°, when the camera's bleed was measured on a bowed plate as if its
/// edge were straight in the image).
fn meets_targets(what: &str, scene: &Scene, p: &Profile, bleed: EdgeBleed, side: EdgeSide) {
    let mut skews = Vec::new();
    for seed in SEEDS {
        let e = protocol_on(scene, p, bleed, side, seed);
        let (par, skew, mean) = (
            rmse(&e.parallel) * 1e3,
            rmse(&e.skew).to_degrees(),
            e.skew.iter().sum::<f64>().to_degrees() / e.skew.len().max(1) as f64,
        );
        let line = format!(
            "{what} ({side}, seed {seed}): parallel {par:.2} mm, skew {skew:.3}° (mean \
             {mean:+.3}°), worst {:.1} mm, refused {}",
            e.worst_reported * 1e3,
            e.refused
        );
        println!("{line}");
        assert!(e.refused <= 2, "{line}");
        assert!(par <= 1.0, "{line}");
        assert!(skew <= 0.12, "{line}");
        assert!(mean.abs() <= 0.05, "{line}");
        assert!(e.worst_reported <= 0.020, "{line}");
        skews.extend(e.skew);
    }
    let skew = rmse(&skews).to_degrees();
    assert!(
        skew <= 0.1,
        "{what} ({side}): skew {skew:.3}° over both seeds"
    );
}

/// The targets where a leg stops on the edge ahead, and on the way there: the protocol's
/// placements (`placements_ahead`) 0.45–1.0 m from it and 1.0–1.4 m, 20 of each, each seen
/// searching (no last fix) and tracking (the last fix the truth). Edge-ahead RMSE ≤ 10 mm
/// (measured 0.5–1.8 mm, and 1.8–4.8 mm further off), no answered distance more than 20 mm off
/// (worst 4.9 mm, and 17.2 mm further off: a frame answers the edge ahead only where four
/// standard errors of its fit and what a bow the levelling could not rule out would do there
/// come within 20 mm). The edge ahead is answered in at least 17 of 20 frames near it (17–20;
/// on a sagging plate none, before the floor beyond the step was fitted), further off where it
/// can be (6–20 of 20).
///
/// The followed edge is shorter here, so the parallel distance and the skew are looser than
/// 1.4 m off (parallel RMSE 0.23–1.28 mm, held to 1.5), and each frame says how loose: over
/// each case's 160 frames, the RMS of the errors over their standard errors is 0.77–1.13 for
/// the parallel distance and 0.99–1.14 for the skew, held to 1.3, and none over 6 (measured
/// 3.9).
fn meets_targets_near_the_edge_ahead(
    what: &str,
    scene: &Scene,
    p: &Profile,
    bleed: EdgeBleed,
    side: EdgeSide,
) {
    let mut rig = Rig::new(*scene, *p, side);
    let k = Intrinsics::D435_848X480;
    let nominal = nominal_mount();
    let mut ratios = Vec::new();
    // Where the leg stops on it, and further off, where a frame answers it only when the most
    // it could be off is within 20 mm.
    for ((ahead, spread), fewest) in [((0.725, 0.275), 17), ((1.2, 0.2), 0)] {
        let (near, far) = (ahead - spread, ahead + spread);
        for seed in SEEDS {
            for tracked in [false, true] {
                let mut loc = DepthEdge::new(Config {
                    edge_bleed: bleed,
                    ..Config::default()
                });
                let (mut e, mut answered_ahead) = (Errors::default(), 0);
                for pl in placements_ahead(scene, &nominal, k, side, seed, 20, (ahead, spread)) {
                    let t = pl.truth;
                    rig.mount = pl.shot.mount;
                    let previous = tracked.then_some((
                        t.parallel_distance,
                        t.skew,
                        Some(t.perpendicular_distance),
                    ));
                    let est = rig.localize(&mut loc, pl.shot.pose, None, previous);
                    if let Localization::Estimate(est) = &est {
                        let q = &est.quality;
                        ratios.push((
                            (est.parallel_distance - t.parallel_distance) / q.parallel_sigma,
                            (est.skew - t.skew) / q.skew_sigma,
                        ));
                        answered_ahead += est.perpendicular_distance.is_some() as usize;
                    }
                    e.add(&est, &t);
                }
                let (par, ahead_rmse) = (rmse(&e.parallel) * 1e3, rmse(&e.perpendicular) * 1e3);
                let line = format!(
                    "{what} ({side}, seed {seed}, {}, {near:.2}–{far:.2} m): edge ahead \
                     {ahead_rmse:.1} mm in {answered_ahead} of 20, parallel {par:.2} mm, worst \
                     {:.1} mm",
                    if tracked { "tracking" } else { "searching" },
                    e.worst_reported * 1e3
                );
                println!("{line}");
                assert!(answered_ahead >= fewest, "{line}");
                assert!(ahead_rmse <= 10.0, "{line}");
                assert!(e.worst_reported <= 0.020, "{line}");
                assert!(par <= 1.5, "{line}");
            }
        }
    }
    let of = |f: fn(&(f64, f64)) -> f64| {
        let v: Vec<f64> = ratios.iter().map(f).collect();
        (rmse(&v), v.iter().fold(0f64, |m, r| m.max(r.abs())))
    };
    let ((par_rms, par_max), (skew_rms, skew_max)) = (of(|r| r.0), of(|r| r.1));
    let line = format!(
        "{what} ({side}): error over σ in {} frames: parallel {par_rms:.2} (at most \
         {par_max:.1}), skew {skew_rms:.2} (at most {skew_max:.1})",
        ratios.len()
    );
    println!("{line}");
    assert!(par_rms <= 1.3 && skew_rms <= 1.3, "{line}");
    assert!(par_max <= 6.0 && skew_max <= 6.0, "{line}");
}

fn steel() -> Profile {
    profile_named("steel-240lux")
}

#[test]
fn each_fattening_from_none_to_four_pixels_is_calibrated_away() {
    let scene = paper_plate();
    for px in [0.0, 1.0, 2.0, 3.0, 4.0] {
        let p = steel().with_fattening(px);
        let bleed = calibrate(&p, &scene, EdgeSide::Right);
        let measured = bleed.right.along_rows_px;
        // The bleed measured follows the fattening rendered (its jitter's share aside).
        assert!(
            (measured - px).abs() <= 1.0,
            "fattening {px} px measured as {measured:.2} px"
        );
        let what = format!("fattening {px} px");
        meets_targets(&what, &scene, &p, bleed, EdgeSide::Right);
        meets_targets_near_the_edge_ahead(&what, &scene, &p, bleed, EdgeSide::Right);
    }
}

#[test]
fn holes_rounded_edges_and_a_bowed_plate_each_and_all_together() {
    let holes = Profile {
        stereo: planner_scene::Stereo {
            hole_fraction: 0.03,
            ..steel().stereo
        },
        ..steel()
    };
    let rounded = Scene {
        edge_radius: 0.003,
        ..paper_plate()
    };
    let bowed = Scene {
        bow: 0.005,
        ..paper_plate()
    };
    let sagging = Scene {
        bow: -0.005,
        ..paper_plate()
    };
    let all = Scene {
        edge_radius: 0.003,
        bow: 0.005,
        ..paper_plate()
    };
    for (what, scene, p) in [
        ("3 % holes", paper_plate(), holes),
        ("edges rounded 3 mm", rounded, steel()),
        ("bowed 5 mm", bowed, steel()),
        ("sagging 5 mm", sagging, steel()),
        ("all, 4 px fattening", all, holes.with_fattening(4.0)),
    ] {
        for side in [EdgeSide::Right, EdgeSide::Left] {
            let bleed = calibrate(&p, &scene, side);
            meets_targets(what, &scene, &p, bleed, side);
            meets_targets_near_the_edge_ahead(what, &scene, &p, bleed, side);
        }
    }
}

/// The camera's bleed is the camera's: measured on a plate bowed or sagging 5 mm it is what a
/// flat plate gives, within a quarter of a pixel along rows, 0.3 px along columns and 0.15 mm
/// outward (measured 0.15 px, 0.26 px and 0.04 mm). On a bowed plate the true edge's image is
/// a curve; taken as the line through two of its points, the bleed came out 0.46 px (bowed)
/// and 0.78 px (sagging) off along rows on the right edge, 0.43 px and 0.42 mm on the left.
#[test]
fn the_bleed_measured_on_a_bowed_plate_is_the_flat_plate_s() {
    for side in [EdgeSide::Right, EdgeSide::Left] {
        let flat = calibrate(&steel(), &paper_plate(), side);
        let flat = flat.for_sign(side.sign());
        for bow in [0.005, -0.005] {
            let scene = Scene {
                bow,
                ..paper_plate()
            };
            let b = calibrate(&steel(), &scene, side);
            let b = b.for_sign(side.sign());
            let line = format!("{side}, bow {bow} m: {b:?} against flat {flat:?}");
            println!("{line}");
            assert!(
                (b.along_rows_px - flat.along_rows_px).abs() <= 0.25,
                "{line}"
            );
            assert!(
                (b.along_columns_px - flat.along_columns_px).abs() <= 0.3,
                "{line}"
            );
            assert!((b.outward_mm - flat.outward_mm).abs() <= 0.15, "{line}");
        }
    }
}

#[test]
fn plates_from_six_millimetres_are_localized_where_the_noise_allows() {
    for mm in [6.0, 8.0, 10.0] {
        let scene = Scene::flat(2.0, 1.0, mm / 1000.0);
        let p = steel();
        let bleed = calibrate(&p, &scene, EdgeSide::Right);
        for seed in SEEDS {
            let e = protocol_on(&scene, &p, bleed, EdgeSide::Right, seed);
            let (par, skew) = (rmse(&e.parallel) * 1e3, rmse(&e.skew).to_degrees());
            let line = format!(
                "{mm} mm (seed {seed}): parallel {par:.2} mm, skew {skew:.3}°, {} refused, edge \
                 ahead (1.4 m away) in {} frames, worst {:.1} mm",
                e.refused,
                e.perpendicular.len(),
                e.worst_reported * 1e3
            );
            println!("{line}");
            // The raster ends where a thin plate stops standing out of the noise, so fewer rows
            // and a shorter lever: the skew is looser than on 12 mm.
            assert!(e.refused <= 2, "{line}");
            assert!(par <= 1.3, "{line}");
            assert!(skew <= 0.2, "{line}");
            assert!(e.worst_reported <= 0.018, "{line}");
        }
    }
}

#[test]
fn the_per_pixel_stress_profiles_are_refused_or_within_20_mm() {
    let scene = paper_plate();
    for p in profile::PROFILES.iter().filter(|p| p.per_pixel()) {
        for seed in SEEDS {
            let e = protocol_on(&scene, p, EdgeBleed::default(), EdgeSide::Right, seed);
            assert!(
                e.worst_reported <= 0.020,
                "{} seed {seed}: a reported error of {:.1} mm",
                p.name,
                e.worst_reported * 1e3
            );
        }
    }
}

/// Followed on the left up to the edge ahead, the raster shortened to its nearest rows: there
/// the floor beside the plate is a band the second imager cannot see, wider than a gap in a
/// plate run (4–7 px for 40 mm at 0.4–0.55 m), and the edge is still found on every frame.
#[test]
fn a_left_edge_is_found_across_the_occluded_band_near_the_edge_ahead() {
    for thickness in [0.012, 0.040] {
        let mut rig = Rig::new(Scene::flat(2.0, 1.0, thickness), steel(), EdgeSide::Left);
        let mut loc = DepthEdge::new(Config {
            min_edge_points: 20,
            ..Config::default()
        });
        for (i, ahead) in [0.46, 0.50, 0.54, 0.58].into_iter().enumerate() {
            let (lateral, skew) = (0.214, (i as f64 - 1.5) * 0.2f64.to_radians());
            let pose = Pose2::new(2.0 - ahead, 1.0 - lateral, skew);
            match rig.localize(&mut loc, pose, None, Some((lateral, 0.0, Some(ahead)))) {
                Localization::Estimate(e) => {
                    let err = (e.parallel_distance - lateral).abs() * 1e3;
                    assert!(
                        err < 5.0,
                        "{} mm plate, {ahead} m from the edge ahead: {err:.1} mm off",
                        thickness * 1e3
                    );
                }
                Localization::Refused(why) => panic!(
                    "{} mm plate, {ahead} m from the edge ahead: refused ({})",
                    thickness * 1e3,
                    why.reason
                ),
            }
        }
    }
}

/// Every answer says how well it pins the edge, and says it truly: on a 40 mm plate 12 × 3 m,
/// from 0.3 m off the edge to a body line 1.3 m off (each raster where the planner starts it)
/// and in the last 60 mm before the edge ahead where the raster is cut short, each answered
/// frame's distance lies within 4 of its standard errors of the truth, and within 20 mm
/// wherever that standard error is under 5 mm. Measured: 118 of 150 frames answered, error
/// over standard error at most 2.6 (near the edge ahead), the standard error 0.7 mm at 0.3 m,
/// 6 mm at 0.7 m, 25 mm at 1.1 m and about 51 mm at 1.3 m.
#[test]
fn every_answer_is_within_four_of_its_standard_errors_near_and_far() {
    let p = steel();
    let bleed = calibrate(&p, &paper_scene(), EdgeSide::Right);
    let mut rig = Rig::new(Scene::flat(12.0, 3.0, 0.040), p, EdgeSide::Right);
    // (lateral, raster start, distance to the edge ahead of the first frame, its step).
    let cases = [
        (0.3, 0.27, 6.0, 0.1),
        (0.7, 0.70, 6.0, 0.1),
        (1.1, 1.185, 6.0, 0.1),
        (1.3, 1.42, 6.0, 0.1),
        (0.25, 0.27, 0.30, -0.002),
    ];
    let (mut answered, mut tight, mut worst_ratio) = (0, 0, 0.0f64);
    for (lateral, raster_start, ahead0, step) in cases {
        let mut loc = DepthEdge::new(Config {
            min_edge_points: 20,
            edge_bleed: bleed,
            ..Config::default()
        });
        for i in 0..30 {
            let skew = ((i % 7) as f64 - 3.0) * 0.3f64.to_radians();
            let ahead = ahead0 + step * i as f64;
            let pose = Pose2::new(12.0 - ahead, lateral, skew);
            let previous = (lateral, skew, (ahead < 2.0).then_some(ahead));
            if let Localization::Estimate(e) =
                rig.localize(&mut loc, pose, Some(raster_start), Some(previous))
            {
                let err = (e.parallel_distance - lateral).abs();
                let sigma = e.quality.parallel_sigma;
                let at = format!(
                    "{lateral} m off, {ahead:.3} m from the edge ahead: {:.1} mm off, standard \
                     error {:.1} mm",
                    err * 1e3,
                    sigma * 1e3
                );
                assert!(sigma > 0.0 && err <= 4.0 * sigma, "{at}");
                if sigma < 0.005 {
                    assert!(err <= 0.020, "{at}");
                    tight += 1;
                }
                answered += 1;
                worst_ratio = worst_ratio.max(err / sigma);
            }
        }
    }
    println!("{answered} answered, {tight} under 5 mm, worst error/sigma {worst_ratio:.2}");
    assert!(
        answered >= 100 && tight >= 30,
        "{answered} answered, {tight} tight"
    );
}

/// A frame that pins the edge worse than `max_edge_sigma_mm` is refused, saying so.
#[test]
fn a_frame_pinning_the_edge_worse_than_the_limit_is_refused() {
    let mut rig = Rig::new(Scene::flat(12.0, 3.0, 0.040), steel(), EdgeSide::Right);
    let pose = Pose2::new(6.0, 0.7, 0.0);
    let mut default = DepthEdge::new(Config::default());
    let sigma = match rig.localize(&mut default, pose, Some(0.70), None) {
        Localization::Estimate(e) => e.quality.parallel_sigma * 1e3,
        Localization::Refused(r) => panic!("refused at the default limit: {}", r.reason),
    };
    let mut strict = DepthEdge::new(Config {
        max_edge_sigma_mm: 0.5 * sigma,
        ..Config::default()
    });
    // The same frame again: the rig's renderer draws the next frame's noise, so a fresh one.
    rig.renderer = Renderer::new(5);
    match rig.localize(&mut strict, pose, Some(0.70), None) {
        Localization::Refused(r) => assert!(
            r.reason
                .contains("edge distance not pinned: its standard error"),
            "{}",
            r.reason
        ),
        Localization::Estimate(e) => panic!("answered: {e:?}"),
    }
}
