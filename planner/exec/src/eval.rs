//! The paper's tests, reproduced on the simulator: the static protocol (Table 4) and the
//! dynamic test (Section IV.B), with the paper's published figures beside ours.

use crate::{RunOptions, backends, clock::SimClock, records::Recorder};
use planner_depth_edge::{Config, DepthEdge, EdgeBleed, EdgeTruth, Mode, bleed};
use planner_mission::file::FusionMode;
use planner_plan::plan::{Plan, PlannedLeg};
use planner_scene::{Placement, Profile, Scene, paper_plate, reference_mount};
use planner_sdk::math::Point2;
use planner_sdk::{
    DepthFrame, EdgeSide, Guidance, LegKind, Localization, LocalizationContext, Localizer,
    PlateEdge, StopCondition, Travel,
};
use std::path::Path;

/// Table 4's columns for one profile and mode, mm and degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticRow {
    /// RMS of plate heights about the plate plane, mm.
    pub z_noise_mm: f64,
    /// RMS of edge points about the fitted edge line, mm.
    pub y_noise_mm: f64,
    /// RMSE of the parallel distance, mm.
    pub edge_mm: f64,
    /// RMSE of the skew, degrees.
    pub skew_deg: f64,
    /// RMSE of the distance ahead, mm (over the frames that have one).
    pub ahead_mm: f64,
    /// Frames that reported the distance ahead.
    pub ahead_frames: usize,
    /// Frames refused of the 20.
    pub refused: usize,
}

/// The paper's Table 4 for a profile: (Z-noise, Y-noise, edge, skew).
pub fn paper_table4(profile: &str) -> Option<(f64, f64, f64, f64)> {
    Some(match profile {
        "steel-2lux" => (0.2, 5.5, 8.0, 0.1),
        "steel-240lux" => (0.4, 4.2, 3.7, 0.1),
        "steel-886lux" => (0.4, 5.9, 2.5, 0.3),
        "steel-1708lux" => (0.7, 4.3, 2.8, 0.1),
        "paper-210lux" => (0.8, 5.5, 6.5, 0.3),
        "aluminium-218lux" => (1.1, 80.7, 202.9, 2.9),
        _ => return None,
    })
}

/// How far the paper rig's camera truly sat left of where its localizer was told, m: a fit.
/// Section IV.B's estimate was 3.9 ± 2.5 mm beyond the truth, a bias the camera's own errors
/// do not make (with the calibrated profiles the paper's algorithm is biased by about 2 mm);
/// a mount measured by hand 1.5 mm off makes up the rest, and with it the static protocol
/// gives Table 4's 3.7 mm.
pub const RIG_CAMERA_OFFSET: f64 = 0.0015;

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|e| e * e).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

/// The static protocol (20 placements near 200 mm / 1400 mm) for `profile` in `mode`. The
/// robust mode's camera is calibrated first, as `planner calibrate` does, on 30 placements of
/// its own; the paper's algorithm knows no calibration.
pub fn static_protocol(profile: &Profile, mode: Mode, seed: u64) -> StaticRow {
    let cfg = Config {
        mode,
        edge_bleed: if mode == Mode::Robust {
            calibrate_rig(profile, &paper_plate(), seed)
        } else {
            EdgeBleed::default()
        },
        ..Config::default()
    };
    static_protocol_with(profile, &cfg, &paper_plate(), seed)
}

/// Renders `n` placements of the paper rig on `scene` (placements from `seed`, noise from
/// `noise_seed`; the camera truly `RIG_CAMERA_OFFSET` off its mount) and hands each frame, as
/// the localizer is to see it, with its placement to `each`.
fn on_rig(
    profile: &Profile,
    scene: &Scene,
    seeds: (u64, u64),
    n: usize,
    each: impl FnMut(&DepthFrame<'_>, &LocalizationContext<'_>, &Placement),
) {
    let mount = reference_mount();
    planner_scene::each_frame(
        scene,
        profile,
        &mount,
        EdgeSide::Right,
        seeds,
        n,
        RIG_CAMERA_OFFSET,
        each,
    );
}

/// The rig's camera bleed (right edge) measured on 30 placements (seeded apart from the
/// protocol's); none when the frames do not allow it (polished aluminium).
pub fn calibrate_rig(profile: &Profile, scene: &Scene, seed: u64) -> EdgeBleed {
    let mut loc = DepthEdge::new(Config::default());
    let mut residuals = Vec::new();
    on_rig(
        profile,
        scene,
        (seed ^ 0xCA11, seed ^ 0xCA11),
        30,
        |frame, ctx, p| {
            let t = EdgeTruth {
                parallel_distance: p.truth.parallel_distance,
                skew: p.truth.skew,
                perpendicular_distance: Some(p.truth.perpendicular_distance),
            };
            residuals.extend(loc.bleed_residuals(frame, ctx, &t));
        },
    );
    bleed::estimate(&residuals).map_or(EdgeBleed::default(), |right| EdgeBleed {
        right,
        ..EdgeBleed::default()
    })
}

/// The static protocol with the localizer's settings `cfg` on `scene`.
pub fn static_protocol_with(
    profile: &Profile,
    cfg: &Config,
    scene: &Scene,
    seed: u64,
) -> StaticRow {
    let mut loc = DepthEdge::new(cfg.clone());
    let (mut z, mut y, mut e, mut s, mut a, mut refused) =
        (vec![], vec![], vec![], vec![], vec![], 0);
    on_rig(
        profile,
        scene,
        (seed, seed ^ 0xA5A5),
        20,
        |frame, ctx, p| {
            if let Some(n) = planner_depth_edge::plate_z_noise(frame, ctx, cfg) {
                z.push(n);
            }
            match loc.localize(frame, ctx) {
                Ok(Localization::Estimate(est)) => {
                    y.push(est.quality.line_residual);
                    e.push(est.parallel_distance - p.truth.parallel_distance);
                    s.push(est.skew - p.truth.skew);
                    if let Some(d) = est.perpendicular_distance {
                        a.push(d - p.truth.perpendicular_distance);
                    }
                }
                _ => refused += 1,
            }
        },
    );
    StaticRow {
        z_noise_mm: rms(&z) * 1e3,
        y_noise_mm: rms(&y) * 1e3,
        edge_mm: rms(&e) * 1e3,
        skew_deg: rms(&s).to_degrees(),
        ahead_mm: rms(&a) * 1e3,
        ahead_frames: a.len(),
        refused,
    }
}

/// The dynamic test's figures for one configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicRow {
    /// Mean true distance error (true − 200 mm), mm.
    pub mean_mm: f64,
    /// Its standard deviation, mm.
    pub sd_mm: f64,
    /// Mean absolute true distance error, mm.
    pub mean_abs_mm: f64,
    /// RMSE of the estimated edge distance against truth, mm.
    pub edge_rmse_mm: f64,
    /// RMSE of the estimated skew against truth, degrees.
    pub skew_rmse_deg: f64,
    /// The run completed its metre.
    pub completed: bool,
}

/// The profile the dynamic test runs on (the mission's default).
pub const DYNAMIC_PROFILE: &str = "steel-240lux";

const DYNAMIC_MISSION: &str = "
plate: {id: PAPER, length_mm: 2000, width_mm: 1000, thickness_mm: 12, material: steel}
pattern: {preset: receipt-grid, line_ratios: [0.5], gauge_ratios: []}
start: {edge: south, offset_mm: 200, distance_to_edge_ahead_mm: 1400}
simulation: {camera_offset_error_mm: 1.5}
";

/// The paper's dynamic test: hold 200 mm from the south edge over 1 m of travel, steel at
/// 240 lux, with the localizer in `mode` and fusion `fusion`; figures against truth.
pub fn dynamic_test(mode: Mode, fusion: FusionMode, seed: u64, work: &Path) -> DynamicRow {
    let mut m = planner_mission::load_str(DYNAMIC_MISSION, Path::new("dynamic.yaml"))
        .expect("the dynamic test's mission is valid");
    m.control.fusion = fusion;
    m.simulation.seed = seed;
    // The robust mode's camera calibrated on the rig first, as a user would; the paper's
    // algorithm knows no calibration.
    m.localization.plugin.config = match mode {
        Mode::Robust => {
            let profile = planner_scene::profile::by_name(DYNAMIC_PROFILE)
                .expect("the dynamic test's profile is known");
            let bleed = calibrate_rig(&profile, &paper_plate(), seed);
            serde_json::json!({"mode": "robust", "edge_bleed": bleed})
        }
        Mode::Paper => serde_json::json!({"mode": "paper"}),
    };
    let mut plan: Plan = planner_plan::plan(&m);
    let start = m.start.pose.point();
    plan.legs = vec![PlannedLeg {
        number: 1,
        kind: LegKind::Transit,
        line: None,
        zone: None,
        travel: Travel::East,
        guidance: Guidance::ParallelEdge {
            edge: PlateEdge::South,
            side: EdgeSide::Right,
            offset: 0.2,
            raster_start: m.localization.raster_start,
        },
        stop: StopCondition::Odometry { distance: 1.0 },
        from: start,
        to: Point2::new(start.x + 1.0, start.y),
        turn_before_deg: 0.0,
        duration: 1.0 / m.control.set_speed + m.control.turn_settle,
        probe_on: false,
        gauges: Vec::new(),
        covered: None,
        flags: Vec::new(),
        follow_up: false,
    }];
    let dir = work.join(format!("dynamic-{seed}-{mode:?}-{fusion:?}"));
    let mut rec = Recorder::create(&dir).expect("a scratch folder for the run's records");
    let mut b = backends::build(&m).expect("built-in back ends");
    let r = crate::run(
        &plan,
        &mut b,
        &mut rec,
        &mut SimClock::default(),
        &RunOptions::default(),
        &mut |_| {},
    );
    let t = r.truth.expect("simulation has truth");
    DynamicRow {
        mean_mm: t.cross_track_error_mm.mean,
        sd_mm: t.cross_track_error_mm.sd,
        mean_abs_mm: t.cross_track_error_mm.mean_abs,
        edge_rmse_mm: t.edge_estimate_error_mm.rmse,
        skew_rmse_deg: t.skew_error_deg.rmse,
        completed: r.stop.kind == crate::StopKind::Completed,
    }
}
