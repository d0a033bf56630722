//! Shared fixtures: the paper's static protocol rendered with the scene renderer.

#![allow(dead_code)]

use planner_depth_edge::{Config, DepthEdge, Mode};
use planner_scene::{Profile, Renderer, Scene, Shot, Truth, profile, tilted, truth};
use planner_sdk::math::Point3;
use planner_sdk::{
    CameraMount, DepthFrame, EdgeEstimate, EdgeSide, Intrinsics, Localization, LocalizationContext,
    Localizer, PlateEdge, Pose2, Travel,
};

pub fn nominal_mount() -> CameraMount {
    CameraMount {
        position: Point3::new(0.05, 0.0, 0.30),
        yaw: 0.0,
        pitch: 30f64.to_radians(),
        roll: 0.0,
    }
}

pub fn paper_scene() -> Scene {
    Scene {
        length: 2.0,
        width: 1.0,
        thickness: 0.012,
    }
}

/// One placement of the static protocol: the shot, and what the localizer should say.
pub struct Placement {
    pub shot: Shot,
    pub truth: Truth,
}

/// The paper's static protocol: 20 placements near 200 mm from the parallel (south) edge and
/// 1400 mm from the edge ahead (east), jittered ±20 mm, yaw ±2°, true pitch ±1° and roll ±0.5°
/// off the mount.
pub fn placements(seed: u64, n: usize, intrinsics: Intrinsics) -> Vec<Placement> {
    let mut rng = planner_scene::Rng::new(seed);
    let scene = paper_scene();
    (0..n)
        .map(|_| {
            let pose = Pose2::new(
                0.6 + rng.range(-0.02, 0.02),
                0.2 + rng.range(-0.02, 0.02),
                rng.range(-2.0, 2.0).to_radians(),
            );
            let mount = tilted(
                &nominal_mount(),
                rng.range(-1.0, 1.0).to_radians(),
                rng.range(-0.5, 0.5).to_radians(),
            );
            Placement {
                shot: Shot {
                    pose,
                    mount,
                    intrinsics,
                },
                truth: truth(&scene, &pose, PlateEdge::South, Travel::East),
            }
        })
        .collect()
}

pub fn localizer(mode: Mode) -> DepthEdge {
    DepthEdge::new(Config {
        mode,
        ..Config::default()
    })
}

/// Localizes one rendered frame of `p` with no previous estimate.
pub fn localize(loc: &mut DepthEdge, data: &[u16], p: &Placement, side: EdgeSide) -> Localization {
    let mount = nominal_mount();
    let frame = DepthFrame {
        data,
        intrinsics: &p.shot.intrinsics,
        time_s: 0.0,
    };
    let ctx = LocalizationContext {
        mount: &mount,
        plate_thickness: 0.012,
        edge_side: side,
        raster_start: None,
        previous: None,
    };
    loc.localize(&frame, &ctx).expect("no plugin fault")
}

#[derive(Debug, Default)]
pub struct Errors {
    pub parallel: Vec<f64>,
    pub skew: Vec<f64>,
    pub perpendicular: Vec<f64>,
    pub refused: usize,
    pub worst_reported: f64,
}

pub fn rmse(v: &[f64]) -> f64 {
    (v.iter().map(|e| e * e).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

impl Errors {
    pub fn add(&mut self, est: &Localization, t: &Truth) {
        match est {
            Localization::Estimate(e) => self.add_estimate(e, t),
            Localization::Refused(_) => self.refused += 1,
        }
    }

    fn add_estimate(&mut self, e: &EdgeEstimate, t: &Truth) {
        let dp = e.parallel_distance - t.parallel_distance;
        self.parallel.push(dp);
        self.skew.push(e.skew - t.skew);
        self.worst_reported = self.worst_reported.max(dp.abs());
        if let Some(d) = e.perpendicular_distance {
            let dd = d - t.perpendicular_distance;
            self.perpendicular.push(dd);
            self.worst_reported = self.worst_reported.max(dd.abs());
        }
    }
}

/// Runs the protocol on `profile` in `mode`.
pub fn protocol(profile: &Profile, mode: Mode, seed: u64) -> Errors {
    let scene = paper_scene();
    let mut r = Renderer::new(seed ^ 0xA5A5);
    let mut loc = localizer(mode);
    let mut errors = Errors::default();
    let mut data = Vec::new();
    for p in placements(seed, 20, Intrinsics::D435_848X480) {
        r.render(&scene, &p.shot, profile, &mut data);
        let est = localize(&mut loc, &data, &p, EdgeSide::Right);
        errors.add(&est, &p.truth);
    }
    errors
}

pub fn profile_named(name: &str) -> Profile {
    profile::by_name(name).expect("known profile")
}
