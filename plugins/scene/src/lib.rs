//! Synthetic D435-like depth frames with exact ground truth, for tests, the simulator and users
//! without a camera.
//!
//! A [`Scene`] is a rectangular plate of given size and thickness lying on a floor; a [`Shot`]
//! places the crawler on it and the camera on the crawler (with a true pitch and roll that may
//! differ from the nominal mount); a [`Profile`] stands for one of the paper's test conditions
//! and sets the noise. [`Renderer::render`] ray-casts every pixel. [`truth`] gives the exact
//! quantities a localizer should report.

pub mod profile;
pub mod protocol;
pub mod rng;

pub use profile::{PROFILES, Profile};
pub use protocol::{Placement, paper_plate, placements, reference_mount};
pub use rng::Rng;

use planner_sdk::math::{Point2, Point3, Real, Vector3};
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
}

impl Scene {
    /// Distance from `p` to the nearest plate edge (negative outside), m.
    fn edge_distance(&self, p: Point2) -> Real {
        let inside = (p.x).min(self.length - p.x).min(p.y).min(self.width - p.y);
        if inside >= 0.0 {
            inside
        } else {
            // Outside: the larger of the two axis distances (exact along an edge, within √2 of
            // exact near a corner, which is all the mixed-pixel test asks).
            let dx = (-p.x).max(p.x - self.length).max(0.0);
            let dy = (-p.y).max(p.y - self.width).max(0.0);
            -dx.max(dy)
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

/// What one pixel's ray does in the crawler frame, cached while the mount stays the same.
#[derive(Debug, Clone, Copy)]
struct PixelRay {
    /// Where it meets the plate-top plane (crawler frame x, y), m.
    hit: [f32; 2],
    /// Optical depth at the plate top, m; 0 for rays at or above the horizon.
    z_top: f32,
    /// How grazing the incidence on the plate is, 0 (steep) to 1 (beyond 70°).
    graze: f32,
}

/// Size of the noise tables (a power of two; 64 Ki entries stay in cache).
const TABLE: usize = 1 << 16;

/// Ray-casts depth frames.
#[derive(Debug, Clone)]
pub struct Renderer {
    rng: Rng,
    rays: Vec<PixelRay>,
    key: Option<(CameraMount, Intrinsics)>,
    normals: Vec<f32>,
    uniforms: Vec<u64>,
}

impl Renderer {
    /// A renderer whose noise is drawn from `seed`.
    ///
    /// Per-pixel noise comes from two tables drawn once from the seed (normal deviates, and
    /// 64-bit words of four 16-bit uniforms), read from a fresh random offset on every row: a
    /// frame has hundreds of thousands of pixels and the simulator renders ten a second.
    pub fn new(seed: u64) -> Self {
        let mut rng = Rng::new(seed);
        let normals = (0..TABLE).map(|_| rng.normal() as f32).collect();
        let uniforms = (0..TABLE).map(|_| rng.next_u64()).collect();
        Renderer {
            rng,
            rays: Vec::new(),
            key: None,
            normals,
            uniforms,
        }
    }

    /// Casts every pixel's ray once for this camera; the crawler's pose only moves the hits.
    fn cache_rays(&mut self, shot: &Shot) {
        let key = (shot.mount, shot.intrinsics);
        if self.key == Some(key) {
            return;
        }
        let k = &shot.intrinsics;
        let r = shot.mount.optical_to_crawler();
        let c = shot.mount.position;
        self.rays.clear();
        for v in 0..k.height {
            for u in 0..k.width {
                let d =
                    r * Vector3::new((u as Real - k.ppx) / k.fx, (v as Real - k.ppy) / k.fy, 1.0);
                let z_top = if d.z < -1e-9 { -c.z / d.z } else { 0.0 };
                self.rays.push(PixelRay {
                    hit: [(c.x + d.x * z_top) as f32, (c.y + d.y * z_top) as f32],
                    z_top: z_top as f32,
                    graze: profile::grazing((-d.z / d.norm()).clamp(0.0, 1.0)) as f32,
                });
            }
        }
        self.key = Some(key);
    }

    /// Renders one frame into `out` (resized to width × height): Z16 values in depth units.
    pub fn render(&mut self, scene: &Scene, shot: &Shot, profile: &Profile, out: &mut Vec<u16>) {
        self.cache_rays(shot);
        let k = &shot.intrinsics;
        let w = k.width as usize;
        out.clear();
        out.resize(w * k.height as usize, 0);
        let sigma_k = profile.subpixel / (k.fx * BASELINE);
        let inv_scale = 1.0 / k.depth_scale;
        let floor_ratio = (shot.mount.position.z + scene.thickness) / shot.mount.position.z;
        let footprint_k = 1.5 / k.fx;
        let (sin, cos) = shot.pose.heading.sin_cos();
        let (px, py) = (shot.pose.x, shot.pose.y);
        let mask = TABLE - 1;
        for (rays, out_row) in self.rays.chunks(w).zip(out.chunks_mut(w)) {
            let off_n = self.rng.next_u64() as usize;
            let off_u = self.rng.next_u64() as usize;
            for (u, (ray, px_out)) in rays.iter().zip(out_row.iter_mut()).enumerate() {
                if ray.z_top <= 0.0 {
                    continue; // at or above the horizon: nothing within range
                }
                let (hx, hy) = (ray.hit[0] as Real, ray.hit[1] as Real);
                let on_plate = Point2::new(px + cos * hx - sin * hy, py + sin * hx + cos * hy);
                let edge_dist = scene.edge_distance(on_plate);
                let s_top = ray.z_top as Real;
                let s_floor = s_top * floor_ratio;
                let mut z = if edge_dist >= 0.0 { s_top } else { s_floor };
                let bits = self.uniforms[(off_u + u) & mask];
                let unit = |shift: u32| ((bits >> shift) & 0xFFFF) as Real * (1.0 / 65536.0);
                // Mixed pixels where the footprint straddles an edge.
                if edge_dist.abs() < s_top * footprint_k && unit(0) < profile.flying {
                    z = s_top + (s_floor - s_top) * unit(48);
                }
                let graze = ray.graze as Real;
                if unit(16) < profile.dropout + profile.grazing_dropout * graze {
                    continue;
                }
                if unit(32) < profile.specular * (0.25 + 0.75 * graze) {
                    // A reflection of something elsewhere: a confident, wrong depth.
                    z *= 0.6 + 1.9 * unit(48);
                }
                z += self.normals[(off_n + u) & mask] as Real * sigma_k * z * z;
                if !(z > 0.0 && z <= profile.max_range) {
                    continue;
                }
                // z > 0 here, so adding a half and truncating rounds to nearest.
                *px_out = (z * inv_scale + 0.5).min(u16::MAX as Real) as u16;
            }
        }
    }

    /// Renders with no noise, dropout, mixed pixels or quantisation beyond the depth unit.
    pub fn render_exact(scene: &Scene, shot: &Shot, out: &mut Vec<u16>) {
        Renderer::new(0).render(scene, shot, &Profile::EXACT, out);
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
        let scene = Scene {
            length: 2.0,
            width: 1.0,
            thickness: 0.012,
        };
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
        let scene = Scene {
            length: 2.0,
            width: 1.0,
            thickness: 0.012,
        };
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
    fn noise_grows_with_the_square_of_depth() {
        let scene = Scene {
            length: 4.0,
            width: 4.0,
            thickness: 0.012,
        };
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
