//! Synthetic D435-like depth frames with exact ground truth, for tests, the simulator and users
//! without a camera.
//!
//! A [`Scene`] is a rectangular plate of given size and thickness lying on a floor; a [`Shot`]
//! places the crawler on it and the camera on the crawler (with a true pitch and roll that may
//! differ from the nominal mount); a [`Profile`] stands for one of the paper's test conditions
//! and sets the noise. [`Renderer::render`] ray-casts every pixel. [`truth`] gives the exact
//! quantities a localizer should report.

pub mod field;
pub mod profile;
pub mod protocol;
pub mod render;
pub mod rng;

pub use profile::{PROFILES, Profile, Stereo};
pub use protocol::{Placement, each_frame, paper_plate, placements, reference_mount};
pub use render::Renderer;
pub use rng::Rng;

use planner_sdk::math::{Point2, Point3, Real};
use planner_sdk::{CameraMount, EdgeSide, Intrinsics, PlateEdge, Pose2, Travel};

/// D435 stereo baseline, m.
pub const BASELINE: Real = 0.050;

/// A plate lying on a floor, in the plate frame (plate top at Z = thickness, floor Z = 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scene {
    /// Plate length along X, m.
    pub length: Real,
    /// Plate width along Y, m.
    pub width: Real,
    /// Plate thickness, m.
    pub thickness: Real,
    /// Radius of the rounded top edges (as-rolled mill edges), m; 0 for a sharp cut edge.
    pub edge_radius: Real,
    /// Bow along the length: the middle of the plate top this far above the straight line
    /// between its ends, m (negative: sagging). EN 10029 limits the flatness deviation per
    /// measuring length; a plate lying on the floor shows part of it.
    pub bow: Real,
}

impl Scene {
    /// A flat plate with sharp edges.
    pub fn flat(length: Real, width: Real, thickness: Real) -> Scene {
        Scene {
            length,
            width,
            thickness,
            edge_radius: 0.0,
            bow: 0.0,
        }
    }
}

/// Where the crawler and its camera are for one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shot {
    /// True crawler pose in the plate frame.
    pub pose: Pose2,
    /// True camera mount (the localizer is told the nominal one).
    pub mount: CameraMount,
    /// The depth stream.
    pub intrinsics: Intrinsics,
}

/// What a perfect localizer would report for a pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Truth {
    /// Shortest distance from the crawler origin to the followed edge, m.
    pub parallel_distance: Real,
    /// Heading relative to that edge, radians CCW.
    pub skew: Real,
    /// Shortest distance to the edge ahead, m.
    pub perpendicular_distance: Real,
    /// Side of the crawler the followed edge is on.
    pub side: EdgeSide,
}

/// The exact edge-relative quantities for `pose` following `edge` while travelling `travel`.
pub fn truth(scene: &Scene, pose: &Pose2, edge: PlateEdge, travel: Travel) -> Truth {
    let parallel_distance = match edge {
        PlateEdge::South => pose.y,
        PlateEdge::North => scene.width - pose.y,
        PlateEdge::West => pose.x,
        PlateEdge::East => scene.length - pose.x,
    };
    let perpendicular_distance = match travel.edge_ahead() {
        PlateEdge::South => pose.y,
        PlateEdge::North => scene.width - pose.y,
        PlateEdge::West => pose.x,
        PlateEdge::East => scene.length - pose.x,
    };
    let mut skew = pose.heading - travel.heading();
    while skew > std::f64::consts::PI {
        skew -= std::f64::consts::TAU;
    }
    while skew <= -std::f64::consts::PI {
        skew += std::f64::consts::TAU;
    }
    Truth {
        parallel_distance,
        skew,
        perpendicular_distance,
        side: travel.side_of(edge).unwrap_or(EdgeSide::Right),
    }
}

/// The true mount perturbed by pitch and roll errors, radians.
pub fn tilted(mount: &CameraMount, pitch_error: Real, roll_error: Real) -> CameraMount {
    CameraMount {
        pitch: mount.pitch + pitch_error,
        roll: mount.roll + roll_error,
        ..*mount
    }
}

/// A point of the crawler frame as the renderer's plate frame sees it (for tests).
pub fn to_plate(pose: &Pose2, p: Point3) -> Point2 {
    pose.to_plate(Point2::new(p.x, p.y))
}

#[cfg(test)]
mod tests {
    use super::*;
    use planner_sdk::math::Vector3;

    fn shot() -> Shot {
        Shot {
            pose: Pose2::new(0.6, 0.2, 0.0),
            mount: CameraMount {
                position: Point3::new(0.05, 0.0, 0.30),
                yaw: 0.0,
                pitch: 30f64.to_radians(),
                roll: 0.0,
            },
            intrinsics: Intrinsics::D435_848X480,
        }
    }

    #[test]
    fn exact_frame_has_plate_and_floor_depths_where_the_geometry_says() {
        let scene = Scene::flat(2.0, 1.0, 0.012);
        let mut out = Vec::new();
        Renderer::render_exact(&scene, &shot(), &mut out);
        let k = Intrinsics::D435_848X480;
        // The centre pixel looks down 30°: it meets the plate top 0.30/tan30° = 0.5196 m ahead
        // of the camera at depth 0.30/sin30° = 0.600 m.
        let centre = out[(k.ppy as usize) * k.width as usize + k.ppx as usize];
        assert_eq!(centre, 600);
        // The bottom-right corner looks over the south edge (0.2 m to the right) onto the floor:
        // deeper than the plate-top intersection of the same ray.
        let corner = out[(k.height as usize - 1) * k.width as usize + k.width as usize - 1];
        let d = shot().mount.optical_to_crawler()
            * Vector3::new((847.0 - k.ppx) / k.fx, (479.0 - k.ppy) / k.fy, 1.0);
        let top = -0.30 / d.z;
        assert!(corner as f64 / 1000.0 > top + 0.01, "{corner} vs {top}");
    }

    #[test]
    fn truth_follows_conventions() {
        let scene = Scene::flat(2.0, 1.0, 0.012);
        let t = truth(
            &scene,
            &Pose2::new(0.6, 0.2, 0.01),
            PlateEdge::South,
            Travel::East,
        );
        assert!((t.parallel_distance - 0.2).abs() < 1e-12);
        assert!((t.perpendicular_distance - 1.4).abs() < 1e-12);
        assert!((t.skew - 0.01).abs() < 1e-12);
        assert_eq!(t.side, EdgeSide::Right);
        let t = truth(
            &scene,
            &Pose2::new(1.4, 0.8, std::f64::consts::PI - 0.02),
            PlateEdge::North,
            Travel::West,
        );
        assert!((t.parallel_distance - 0.2).abs() < 1e-12);
        assert!((t.perpendicular_distance - 1.4).abs() < 1e-12);
        assert!((t.skew + 0.02).abs() < 1e-12);
        assert_eq!(t.side, EdgeSide::Right);
    }

    #[test]
    fn a_frame_does_not_depend_on_the_threads_rendering_it() {
        let scene = Scene {
            edge_radius: 0.003,
            bow: 0.005,
            ..Scene::flat(2.0, 1.0, 0.012)
        };
        for name in ["steel-240lux", "aluminium-218lux", "steel-2lux-per-pixel"] {
            let p = profile::by_name(name).unwrap();
            let (mut one, mut three) = (Vec::new(), Vec::new());
            let (mut a, mut b) = (Renderer::new(3), Renderer::new(3).with_threads(3));
            for x in [0.4, 0.9, 1.3] {
                let s = Shot {
                    pose: Pose2::new(x, 0.25, 0.05),
                    ..shot()
                };
                a.render(&scene, &s, &p, &mut one);
                b.render(&scene, &s, &p, &mut three);
                assert!(one.iter().any(|&d| d > 0), "{name}: an empty frame");
                assert!(one == three, "{name} at x = {x}: the frames differ");
            }
        }
    }

    #[test]
    fn noise_grows_with_the_square_of_depth() {
        let scene = Scene::flat(4.0, 4.0, 0.012);
        let s = Shot {
            pose: Pose2::new(1.0, 2.0, 0.0),
            ..shot()
        };
        let mut exact = Vec::new();
        Renderer::render_exact(&scene, &s, &mut exact);
        let p = profile::by_name("steel-240lux").unwrap();
        let mut noisy = Vec::new();
        Renderer::new(7).render(&scene, &s, &p, &mut noisy);
        let k = s.intrinsics;
        // RMS error over a near row and a far row against Z²·subpixel/(f·b).
        for v in [460usize, 150] {
            let (mut sum, mut n, mut z) = (0.0, 0.0, 0.0);
            for u in 100..748 {
                let (a, b) = (exact[v * 848 + u], noisy[v * 848 + u]);
                if a > 0 && b > 0 {
                    let e = (b as f64 - a as f64) / 1000.0;
                    sum += e * e;
                    n += 1.0;
                    z += a as f64 / 1000.0;
                }
            }
            let rms = (sum / n).sqrt();
            let zm = z / n;
            let model = zm * zm * p.subpixel / (k.fx * BASELINE);
            // Quantisation adds 1 mm/√12 in quadrature.
            let expected = (model * model + 1e-6 / 12.0).sqrt();
            assert!(
                (rms - expected).abs() < 0.25 * expected,
                "row {v}: rms {rms} vs {expected}"
            );
        }
    }
}
