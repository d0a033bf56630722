//! The paper's static protocol (Section II.B, IV.A): the crawler lifted and set down again near
//! 200 mm from the parallel edge and 1400 mm from the edge ahead, twenty times.

use crate::{Rng, Scene, Shot, Truth, tilted, truth};
use planner_sdk::math::Point3;
use planner_sdk::{CameraMount, EdgeSide, Intrinsics, PlateEdge, Pose2, Travel};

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
    let mut rng = Rng::new(seed);
    let (edge, offset_y) = match side {
        EdgeSide::Right => (PlateEdge::South, 0.2),
        EdgeSide::Left => (PlateEdge::North, scene.width - 0.2),
    };
    (0..n)
        .map(|_| {
            let pose = Pose2::new(
                scene.length - 1.4 + rng.range(-0.02, 0.02),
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
