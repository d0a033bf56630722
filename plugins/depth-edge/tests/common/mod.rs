//! Shared fixtures: the paper's static protocol rendered with the scene renderer.

#![allow(dead_code)]

use planner_depth_edge::{Config, DepthEdge, Mode};
use planner_scene::{Profile, Renderer, Scene, Truth, profile};
use planner_sdk::{
    CameraMount, DepthFrame, EdgeEstimate, EdgeSide, Intrinsics, Localization, LocalizationContext,
    Localizer,
};

pub fn nominal_mount() -> CameraMount {
    planner_scene::reference_mount()
}

pub fn paper_scene() -> Scene {
    planner_scene::paper_plate()
}

pub use planner_scene::Placement;

/// The paper's static protocol with the edge on the right (see `planner_scene::placements`).
pub fn placements(seed: u64, n: usize, intrinsics: Intrinsics) -> Vec<Placement> {
    planner_scene::placements(
        &paper_scene(),
        &nominal_mount(),
        intrinsics,
        EdgeSide::Right,
        seed,
        n,
    )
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
