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
pub use protocol::{
    Placement, each_frame, paper_plate, placements, placements_ahead, reference_mount,
};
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
    use planner_sdk::{Regions, Window};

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

    /// A 12 mm plate with rounded edges, bowed 5 mm.
    fn shaped_plate() -> Scene {
        Scene {
            edge_radius: 0.003,
            bow: 0.005,
            ..Scene::flat(2.0, 1.0, 0.012)
        }
    }

    #[test]
    fn a_frame_does_not_depend_on_the_threads_rendering_it() {
        let scene = shaped_plate();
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

    /// Windows as a localizer asks (a sparse grid of rows, a band along the followed edge, a
    /// block about the edge ahead), and windows that end a few pixels short of the plate's
    /// steps in the exact frame, on either side, along rows and down columns: where a bleed,
    /// an occlusion band or a mixed pixel comes into a window from outside it.
    fn regions_about_the_steps(scene: &Scene, s: &Shot) -> [Regions; 3] {
        let mut r = Regions::default();
        let window = |rows: std::ops::Range<u32>, row_step, cols: std::ops::Range<u32>| Window {
            rows,
            row_step,
            cols,
        };
        r.push(window(300..480, 6, 4..844));
        r.push(window(200..300, 1, 301..517));
        r.push(window(90..171, 1, 150..702));
        let mut exact = Vec::new();
        Renderer::render_exact(scene, s, &mut exact);
        let (w, h) = (848usize, 480usize);
        // A step between plate and floor: a jump of some per cent in depth (the depth's own
        // gradient along the plate is a fraction of one).
        let step =
            |a: u16, b: u16| a > 0 && b > 0 && (a as f64 - b as f64).abs() > 0.02 * a.max(b) as f64;
        // Apart by more than any reach, so that each window's neighbourhood is its own.
        let (mut along, mut down) = (Regions::default(), Regions::default());
        for v in (0..h).step_by(23) {
            for j in 0..w - 1 {
                if step(exact[v * w + j], exact[v * w + j + 1]) {
                    let (v, j, k) = (v as u32, j as u32, (v % 7) as u32);
                    // On the floor's side, where the plate reaches.
                    if exact[v as usize * w + j as usize + 1] > exact[v as usize * w + j as usize] {
                        along.push(window(v..v + 1, 1, j + 2 + k..j + 40 + k));
                    } else {
                        along.push(window(
                            v..v + 1,
                            1,
                            j.saturating_sub(40 + k)..j.saturating_sub(k),
                        ));
                    }
                    // One a row: a row holds the span from its first window to its last.
                    break;
                }
            }
        }
        let mut next = 0;
        for u in (0..w).step_by(5) {
            for i in 0..h - 1 {
                if i >= next && step(exact[i * w + u], exact[(i + 1) * w + u]) {
                    let below_farther = exact[(i + 1) * w + u] > exact[i * w + u];
                    let (i, k, u) = (i as u32, (u % 6) as u32, u as u32);
                    if below_farther {
                        down.push(window(i + 2 + k..i + 12 + k, 1, u..u + 1));
                    } else {
                        down.push(window(
                            i.saturating_sub(10 + k)..i.saturating_sub(k),
                            1,
                            u..u + 1,
                        ));
                    }
                    next = i as usize + 40;
                    break;
                }
            }
        }
        [r, along, down]
    }

    #[test]
    fn a_part_of_a_frame_rendered_on_its_own_is_that_part_of_the_whole_frame() {
        let scene = shaped_plate();
        let steel = profile::by_name("steel-240lux").unwrap();
        // Every effect at once, strong: wide fattening with jitter, flying pixels, reflections,
        // holes and the occlusion band.
        let everything = Profile {
            flying: 0.5,
            specular: 0.05,
            stereo: Stereo {
                fattening_px: 4.0,
                fattening_jitter_px: 2.0,
                hole_fraction: 0.05,
                ..steel.stereo
            },
            ..steel
        };
        for p in [
            steel,
            profile::by_name("aluminium-218lux").unwrap(),
            profile::by_name("steel-2lux").unwrap(),
            profile::by_name("steel-2lux-per-pixel").unwrap(),
            everything,
        ] {
            let name = p.name;
            let (mut whole, mut part) = (Vec::new(), [Vec::new(), Vec::new(), Vec::new()]);
            let mut a = Renderer::new(5);
            let mut b = [1, 2, 1].map(|n| Renderer::new(5).with_threads(n));
            let (mut differ, mut held) = (0, 0);
            for (i, x) in [0.4, 1.55, 1.3, 1.7].into_iter().enumerate() {
                let s = Shot {
                    pose: Pose2::new(x, 0.25 + 0.1 * i as f64, 0.05 + 0.4 * i as f64),
                    ..shot()
                };
                a.render(&scene, &s, &p, &mut whole);
                for (n, r) in regions_about_the_steps(&scene, &s).iter().enumerate() {
                    // Each set on a renderer of its own; the second frame whole: the frame
                    // after must not change either.
                    b[n].render_in(&scene, &s, &p, (i != 1).then_some(r), &mut part[n]);
                    for v in 0..480u32 {
                        for u in r.span(v).start..r.span(v).end.min(848) {
                            let k = (v * 848 + u) as usize;
                            differ += usize::from(whole[k] != part[n][k]);
                            held += 1;
                        }
                    }
                    assert!(
                        r.pixels(848, 480) < 848 * 480 / 2,
                        "{name}: {}",
                        r.pixels(848, 480)
                    );
                }
                assert!(whole.iter().any(|&d| d > 0), "{name}: an empty frame");
            }
            assert_eq!(differ, 0, "{name}: {differ} of {held} pixels differ");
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
