//! The paper's static protocol (Section II.B, IV.A): the crawler lifted and set down again near
//! 200 mm from the parallel edge and 1400 mm from the edge ahead, twenty times.

use crate::{Profile, Renderer, Rng, Scene, Shot, Truth, tilted, truth};
use planner_sdk::math::Point3;
use planner_sdk::{
    CameraMount, DepthFrame, EdgeSide, Intrinsics, LocalizationContext, PlateEdge, Pose2, Travel,
};

/// The reference mount: 50 mm ahead of the crawler origin, 300 mm up, pitched 30° down.
pub fn reference_mount() -> CameraMount {
    CameraMount {
        position: Point3::new(0.05, 0.0, 0.30),
        yaw: 0.0,
        pitch: 30f64.to_radians(),
        roll: 0.0,
    }
}

/// The paper's plate: 2 × 1 m, 12 mm.
pub fn paper_plate() -> Scene {
    Scene::flat(2.0, 1.0, 0.012)
}

/// One placement: where the crawler and camera truly are, and what should be reported.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    /// The true shot (the camera's true pitch and roll differ from `mount`'s).
    pub shot: Shot,
    /// The exact answer.
    pub truth: Truth,
    /// True pitch minus nominal, radians.
    pub pitch_error: f64,
    /// True roll minus nominal, radians.
    pub roll_error: f64,
}

/// `n` placements on `scene`: 200 ± 20 mm from the followed edge and 1400 ± 20 mm from the edge
/// ahead, yaw ±2°, true pitch ±1° and roll ±0.5° off `mount`. With the edge on the right the
/// crawler follows the south edge heading east; on the left, the north edge heading east.
pub fn placements(
    scene: &Scene,
    mount: &CameraMount,
    intrinsics: Intrinsics,
    side: EdgeSide,
    seed: u64,
    n: usize,
) -> Vec<Placement> {
    placements_ahead(scene, mount, intrinsics, side, seed, n, (1.4, 0.02))
}

/// [`placements`] `ahead.0` ± `ahead.1` m from the edge ahead instead of 1400 ± 20 mm.
pub fn placements_ahead(
    scene: &Scene,
    mount: &CameraMount,
    intrinsics: Intrinsics,
    side: EdgeSide,
    seed: u64,
    n: usize,
    (ahead, spread): (f64, f64),
) -> Vec<Placement> {
    let mut rng = Rng::new(seed);
    let (edge, offset_y) = match side {
        EdgeSide::Right => (PlateEdge::South, 0.2),
        EdgeSide::Left => (PlateEdge::North, scene.width - 0.2),
    };
    (0..n)
        .map(|_| {
            let pose = Pose2::new(
                scene.length - ahead + rng.range(-spread, spread),
                offset_y + rng.range(-0.02, 0.02),
                rng.range(-2.0, 2.0).to_radians(),
            );
            let pitch_error = rng.range(-1.0, 1.0).to_radians();
            let roll_error = rng.range(-0.5, 0.5).to_radians();
            Placement {
                shot: Shot {
                    pose,
                    mount: tilted(mount, pitch_error, roll_error),
                    intrinsics,
                },
                truth: truth(scene, &pose, edge, Travel::East),
                pitch_error,
                roll_error,
            }
        })
        .collect()
}

/// Renders `n` [`placements`] of `scene` for a 848×480 D435 on `mount` with the edge on `side`
/// (placements from `seed`, noise from `noise_seed`), the camera truly `camera_offset_y` m left
/// of where the mount says, and hands each frame as the localizer is to see it (on the nominal
/// mount, knowing nothing of its last fix) with its placement to `each`.
#[allow(clippy::too_many_arguments)]
pub fn each_frame(
    scene: &Scene,
    profile: &Profile,
    mount: &CameraMount,
    side: EdgeSide,
    (seed, noise_seed): (u64, u64),
    n: usize,
    camera_offset_y: f64,
    mut each: impl FnMut(&DepthFrame<'_>, &LocalizationContext<'_>, &Placement),
) {
    let k = Intrinsics::D435_848X480;
    let mut r = Renderer::new(noise_seed);
    let mut data = Vec::new();
    for p in placements(scene, mount, k, side, seed, n) {
        let mut shot = p.shot;
        shot.mount.position.y += camera_offset_y;
        r.render(scene, &shot, profile, &mut data);
        let frame = DepthFrame {
            data: &data,
            intrinsics: &k,
            time_s: 0.0,
        };
        let ctx = LocalizationContext {
            mount,
            plate_thickness: scene.thickness,
            edge_side: side,
            raster_start: None,
            previous: None,
        };
        each(&frame, &ctx, &p);
    }
}
