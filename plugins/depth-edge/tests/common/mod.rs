//! Shared fixtures: the paper's static protocol rendered with the scene renderer.

#![allow(dead_code)]

use planner_depth_edge::{Config, DepthEdge, EdgeBleed, EdgeTruth, Mode, bleed};
use planner_scene::{Profile, Scene, Truth, profile};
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

/// A localizer of the reference camera, its bleed calibrated (`bleed::REFERENCE`).
pub fn localizer(mode: Mode) -> DepthEdge {
    with_bleed(mode, planner_depth_edge::bleed::REFERENCE)
}

/// A localizer taking `bleed` off.
pub fn with_bleed(mode: Mode, bleed: EdgeBleed) -> DepthEdge {
    DepthEdge::new(Config {
        mode,
        edge_bleed: bleed,
        ..Config::default()
    })
}

/// Renders `n` placements of `scene` with the edge on `side` (placements from `seed`, noise
/// from `noise_seed`) and hands each frame, as the localizer is to see it, to `each`.
fn each_frame(
    scene: &Scene,
    profile: &Profile,
    side: EdgeSide,
    seeds: (u64, u64),
    n: usize,
    each: impl FnMut(&DepthFrame<'_>, &LocalizationContext<'_>, &Placement),
) {
    planner_scene::each_frame(scene, profile, &nominal_mount(), side, seeds, n, 0.0, each);
}

/// The camera's bleed on `side` measured as `planner calibrate` does, on 30 placements of
/// `scene` rendered with `profile` (seed 77, apart from any protocol's).
pub fn calibrate(profile: &Profile, scene: &Scene, side: EdgeSide) -> EdgeBleed {
    let mut loc = localizer(Mode::Robust);
    let mut residuals = Vec::new();
    each_frame(scene, profile, side, (77, 77), 30, |frame, ctx, p| {
        let t = EdgeTruth {
            parallel_distance: p.truth.parallel_distance,
            skew: p.truth.skew,
            perpendicular_distance: Some(p.truth.perpendicular_distance),
        };
        residuals.extend(loc.bleed_residuals(frame, ctx, &t));
    });
    let measured = bleed::estimate(&residuals).expect("the calibration has its evidence");
    match side {
        EdgeSide::Right => EdgeBleed {
            right: measured,
            ..EdgeBleed::default()
        },
        EdgeSide::Left => EdgeBleed {
            left: measured,
            ..EdgeBleed::default()
        },
    }
}

/// The protocol's 20 placements of `scene` with `profile`, edge on `side`, through `loc`.
fn run_protocol(
    loc: &mut DepthEdge,
    scene: &Scene,
    profile: &Profile,
    side: EdgeSide,
    seed: u64,
) -> Errors {
    let mut errors = Errors::default();
    each_frame(
        scene,
        profile,
        side,
        (seed, seed ^ 0xA5A5),
        20,
        |frame, ctx, p| {
            let est = loc.localize(frame, ctx).expect("no plugin fault");
            errors.add(&est, &p.truth);
        },
    );
    errors
}

/// The protocol on `scene` with `profile`, the localizer taking `bleed` off, edge on `side`.
pub fn protocol_on(
    scene: &Scene,
    profile: &Profile,
    bleed: EdgeBleed,
    side: EdgeSide,
    seed: u64,
) -> Errors {
    run_protocol(
        &mut with_bleed(Mode::Robust, bleed),
        scene,
        profile,
        side,
        seed,
    )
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
    run_protocol(
        &mut localizer(mode),
        &paper_scene(),
        profile,
        EdgeSide::Right,
        seed,
    )
}

pub fn profile_named(name: &str) -> Profile {
    profile::by_name(name).expect("known profile")
}
