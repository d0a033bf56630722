//! The simulated world: plate, floor, defects, thickness map, and the crawler's true motion.

use planner_scene::{Profile, Renderer, Rng, Scene, Shot};
use planner_sdk::beam::Beam;
use planner_sdk::math::{Point2, Point3, Real};
use planner_sdk::{
    CameraMount, EncoderCounts, GaugeReading, Indication, Intrinsics, Pose2, Regions, ScanSample,
    WheelSpeeds,
};

/// A lamination's echo over the full back wall's when it fills the beam (a steel-to-gap
/// interface reflects nearly all; kept below 1 so that a saturated echo is never assumed).
const LAMINATION_REFLECTIVITY: Real = 0.9;
/// An inclusion's: rough and partly transmitting.
const INCLUSION_REFLECTIVITY: Real = 0.35;
/// How much of its share of the back wall an inclusion hides.
const INCLUSION_SHADOW: Real = 0.3;
/// Amplitude noise, standard deviation, of the back wall's height.
const NOISE: Real = 0.02;
/// Cell of the noise field, m. In a plate the noise of a line scan is mostly the steel's own
/// (grain and scatterers under the probe), so it belongs to the place, not the moment: the same
/// spot scanned again reads the same, and a footprint a millimetre off nearly so. Smaller than
/// any probe's beam, so the field varies along a line as grain noise does.
const NOISE_CELL: Real = 0.005;

/// The standard normal value the seed gives the noise field's grid node (i, j) of `field`.
fn node_normal(seed: u64, field: u64, i: i64, j: i64) -> Real {
    let mix = |mut z: u64| {
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    };
    let h = mix(seed ^ mix(field ^ mix((i as u64) ^ mix(j as u64 ^ 0x9E37_79B9_7F4A_7C15))));
    let u1 = ((h >> 11) as Real + 0.5) / (1u64 << 53) as Real;
    let u2 = ((mix(h) >> 11) as Real + 0.5) / (1u64 << 53) as Real;
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// A standard normal field over the plate: the grid nodes' values bilinearly interpolated and
/// rescaled by their weights' norm, so that it is N(0, 1) at every point and continuous.
fn noise_at(seed: u64, field: u64, p: Point2) -> Real {
    let (gx, gy) = (p.x / NOISE_CELL, p.y / NOISE_CELL);
    let (i, j) = (gx.floor() as i64, gy.floor() as i64);
    let (fx, fy) = (gx - i as Real, gy - j as Real);
    let w = [
        (1.0 - fx) * (1.0 - fy),
        fx * (1.0 - fy),
        (1.0 - fx) * fy,
        fx * fy,
    ];
    let n = [
        node_normal(seed, field, i, j),
        node_normal(seed, field, i + 1, j),
        node_normal(seed, field, i, j + 1),
        node_normal(seed, field, i + 1, j + 1),
    ];
    let norm = w.iter().map(|v| v * v).sum::<Real>().sqrt();
    w.iter().zip(n).map(|(w, n)| w * n).sum::<Real>() / norm
}

/// What kind of flaw.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DefectKind {
    /// A planar separation parallel to the surface: strong echo, back wall lost.
    Lamination,
    /// A small inclusion: an echo, the back wall mostly kept.
    Inclusion,
}

/// A flaw in the plate: a disc at a depth below the top surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Defect {
    /// Kind.
    pub kind: DefectKind,
    /// Centre, plate frame, m.
    pub x: Real,
    /// Centre, plate frame, m.
    pub y: Real,
    /// Diameter, m.
    pub diameter: Real,
    /// Depth below the top surface, m.
    pub depth: Real,
}

/// Everything the simulator needs to know, in SI units.
#[derive(Debug, Clone)]
pub struct WorldConfig {
    /// Seed of every random draw.
    pub seed: u64,
    /// Plate length, m.
    pub length: Real,
    /// Plate width, m.
    pub width: Real,
    /// Nominal thickness, m.
    pub thickness: Real,
    /// Amplitude of the smooth thickness variation, m.
    pub thickness_variation: Real,
    /// Flaws.
    pub defects: Vec<Defect>,
    /// Where the crawler is put down (true pose).
    pub start: Pose2,
    /// Track width, m.
    pub track_width: Real,
    /// Effective track width over geometric, for a 4-wheel skid-steer base (≥ 1).
    pub skid_factor: Real,
    /// Wheel radius, m.
    pub wheel_radius: Real,
    /// Encoder counts per revolution.
    pub counts_per_rev: u32,
    /// Right motor faster than left by this fraction.
    pub motor_mismatch: Real,
    /// Standard deviation of the per-tick wheel slip fraction.
    pub slip: Real,
    /// Footprint length and width, m.
    pub footprint: (Real, Real),
    /// Probe centre in the crawler frame, m.
    pub probe: Point2,
    /// The probe's beam: what share of it each flaw intercepts sets the echo.
    pub beam: Beam,
    /// The flaw detector's gate, of the full back wall: weaker echoes are not reported.
    pub gate: Real,
    /// Nominal camera mount.
    pub mount: CameraMount,
    /// True mount pitch minus nominal, radians.
    pub pitch_error: Real,
    /// True mount roll minus nominal, radians.
    pub roll_error: Real,
    /// True camera position minus nominal, to the crawler's left, m.
    pub camera_offset_error: Real,
    /// Radius of the plate's rounded top edges, m.
    pub edge_radius: Real,
    /// Bow along the plate's length, m.
    pub bow: Real,
    /// The camera's shake while the crawler drives: each frame's yaw, pitch and roll off the
    /// mount by this much (standard deviation, radians, each axis), drawn anew per frame; none
    /// standing still.
    pub vibration: Real,
    /// Depth stream.
    pub intrinsics: Intrinsics,
    /// Depth noise profile.
    pub profile: Profile,
    /// Frames come back empty from this time on, s (fault injection).
    pub blank_frames_after: Option<Real>,
    /// The drive stops answering from this time on, s (fault injection).
    pub drive_silent_after: Option<Real>,
}

impl WorldConfig {
    /// A `length` × `width` m plate `thickness` m thick, flawless and even, with the paper's
    /// crawler on it (Table 3's geometry, the probe at its origin, a 1 in 2.25 MHz probe) and
    /// nothing perturbed: no motor mismatch or slip, the camera exact on its nominal mount.
    /// Studies of one part (the probe over a flaw, the drive's kinematics) start from it and set
    /// what they look at.
    pub fn exact(length: Real, width: Real, thickness: Real) -> WorldConfig {
        WorldConfig {
            seed: 1,
            length,
            width,
            thickness,
            thickness_variation: 0.0,
            defects: Vec::new(),
            start: Pose2::new(0.0, 0.0, 0.0),
            track_width: 0.2,
            skid_factor: 1.0,
            wheel_radius: 0.03,
            counts_per_rev: 1024,
            motor_mismatch: 0.0,
            slip: 0.0,
            footprint: (0.28, 0.22),
            probe: Point2::new(0.0, 0.0),
            beam: Beam::round(2.25e6, 0.025, None),
            gate: 0.05,
            mount: CameraMount {
                position: Point3::new(0.05, 0.0, 0.3),
                yaw: 0.0,
                pitch: 0.5,
                roll: 0.0,
            },
            pitch_error: 0.0,
            roll_error: 0.0,
            camera_offset_error: 0.0,
            edge_radius: 0.0,
            bow: 0.0,
            vibration: 0.0,
            intrinsics: Intrinsics::D435_848X480,
            profile: Profile::EXACT,
            blank_frames_after: None,
            drive_silent_after: None,
        }
    }
}

/// The simulated world and crawler.
pub struct World {
    cfg: WorldConfig,
    scene: Scene,
    pose: Pose2,
    time: Real,
    wheel_turns: (Real, Real),
    rng: Rng,
    /// The camera's shake, drawn apart from the drive's slip so that adding it leaves the
    /// crawler's own motion as it was.
    shake: Rng,
    /// Whether the last step moved the crawler (the camera shakes only then).
    moving: bool,
    renderer: Renderer,
}

impl World {
    /// A world from its configuration, the crawler at its start pose.
    pub fn new(cfg: WorldConfig) -> Self {
        World {
            scene: Scene {
                edge_radius: cfg.edge_radius,
                bow: cfg.bow,
                ..Scene::flat(cfg.length, cfg.width, cfg.thickness)
            },
            pose: cfg.start,
            time: 0.0,
            wheel_turns: (0.0, 0.0),
            rng: Rng::new(cfg.seed),
            shake: Rng::new(cfg.seed ^ 0x5EED_5A4E),
            moving: false,
            // The frame is what the loop waits on most: its rows on two cores where there are.
            renderer: Renderer::new(cfg.seed ^ 0xC0FF_EE00)
                .with_threads(std::thread::available_parallelism().map_or(1, |n| n.get().min(2))),
            cfg,
        }
    }

    /// Puts the crawler down at `pose`, as a crew lifting it does (the wheels do not turn).
    pub fn place(&mut self, pose: Pose2) {
        self.pose = pose;
    }

    /// The crawler's true pose.
    pub fn pose(&self) -> Pose2 {
        self.pose
    }

    /// Mission time, s: the sum of the drive's steps.
    pub fn time(&self) -> Real {
        self.time
    }

    /// The stream's intrinsics.
    pub fn intrinsics(&self) -> Intrinsics {
        self.cfg.intrinsics
    }

    /// True when the injected drive fault is active.
    pub fn drive_silent(&self) -> bool {
        self.cfg.drive_silent_after.is_some_and(|t| self.time >= t)
    }

    /// Moves the crawler for `dt` seconds at the commanded wheel speeds.
    pub fn step(&mut self, cmd: WheelSpeeds, dt: Real) {
        let c = &self.cfg;
        // Motor mismatch: the two sides do not turn at quite the commanded speed.
        let wl = cmd.left * (1.0 - c.motor_mismatch / 2.0);
        let wr = cmd.right * (1.0 + c.motor_mismatch / 2.0);
        let tau = std::f64::consts::TAU * c.wheel_radius;
        self.wheel_turns.0 += wl * dt / tau;
        self.wheel_turns.1 += wr * dt / tau;
        // Slip: the ground moves less than the wheel surface.
        let sl = (self.rng.normal() * c.slip).abs().min(0.5);
        let sr = (self.rng.normal() * c.slip).abs().min(0.5);
        let (gl, gr) = (wl * (1.0 - sl), wr * (1.0 - sr));
        let ds = 0.5 * (gl + gr) * dt;
        let dpsi = (gr - gl) / (c.track_width * c.skid_factor) * dt;
        let mid = self.pose.heading + 0.5 * dpsi;
        self.pose.x += ds * mid.cos();
        self.pose.y += ds * mid.sin();
        self.pose.heading += dpsi;
        self.moving = ds.abs() > 1e-7 || dpsi.abs() > 1e-7;
        self.time += dt;
    }

    /// Wheel revolutions (left, right) since the start, unquantised.
    pub fn wheel_turns(&self) -> (Real, Real) {
        self.wheel_turns
    }

    /// Holds still (time passes without motion is the executor's business).
    pub fn hold(&mut self) {
        self.moving = false;
    }

    /// Cumulative encoder counts (quantised).
    pub fn encoders(&self) -> EncoderCounts {
        let cpr = self.cfg.counts_per_rev as Real;
        EncoderCounts {
            left: (self.wheel_turns.0 * cpr).floor() as i64,
            right: (self.wheel_turns.1 * cpr).floor() as i64,
        }
    }

    /// Renders the camera's view from the true pose into `out`.
    pub fn render(&mut self, time: Real, out: &mut Vec<u16>) {
        self.render_in(time, None, out);
    }

    /// Renders the pixels `regions` holds of the camera's view (all with `None`) into `out`;
    /// each is what the whole view would give it ([`Renderer::render_in`]).
    pub fn render_in(&mut self, time: Real, regions: Option<&Regions>, out: &mut Vec<u16>) {
        let k = self.cfg.intrinsics;
        if self.cfg.blank_frames_after.is_some_and(|t| time >= t) {
            out.clear();
            out.resize(k.width as usize * k.height as usize, 0);
            return;
        }
        let mut mount = CameraMount {
            pitch: self.cfg.mount.pitch + self.cfg.pitch_error,
            roll: self.cfg.mount.roll + self.cfg.roll_error,
            ..self.cfg.mount
        };
        if self.cfg.vibration > 0.0 && self.moving {
            let s = self.cfg.vibration;
            mount.yaw += s * self.shake.normal();
            mount.pitch += s * self.shake.normal();
            mount.roll += s * self.shake.normal();
        }
        mount.position.y += self.cfg.camera_offset_error;
        let shot = Shot {
            pose: self.pose,
            mount,
            intrinsics: k,
        };
        let profile = self.cfg.profile;
        self.renderer
            .render_in(&self.scene, &shot, &profile, regions, out);
    }

    /// Where the probe truly is, plate m.
    pub fn probe_point(&self) -> Point2 {
        self.pose.to_plate(self.cfg.probe)
    }

    /// Plate thickness at a plate point, m: nominal plus a smooth variation.
    pub fn thickness_at(&self, p: Point2) -> Real {
        let c = &self.cfg;
        let (kx, ky) = (
            std::f64::consts::TAU / c.length.max(0.1),
            std::f64::consts::TAU / c.width.max(0.1),
        );
        c.thickness
            + c.thickness_variation
                * (0.6 * (kx * p.x).sin() * (ky * p.y).cos() + 0.4 * (1.7 * kx * p.x + 0.5).cos())
    }

    /// Each flaw's share of the beam where the probe is now (those it reaches at all).
    fn intercepts(&self) -> impl Iterator<Item = (Defect, Real)> + '_ {
        let p = self.probe_point();
        let (c, s) = (self.pose.heading.cos(), self.pose.heading.sin());
        self.cfg.defects.iter().filter_map(move |d| {
            let (dx, dy) = (d.x - p.x, d.y - p.y);
            let (wa, wc) = self.cfg.beam.width_at(d.depth);
            if dx.hypot(dy) > d.diameter / 2.0 + 3.0 * wa.max(wc) {
                return None;
            }
            let (along, across) = (dx * c + dy * s, -dx * s + dy * c);
            let share = self
                .cfg
                .beam
                .intercepted(along, across, d.diameter / 2.0, d.depth);
            (share > 0.0).then_some((*d, share))
        })
    }

    /// One spot reading at the probe: the back wall, or a lamination holding at least half the
    /// beam (the gauge's gate takes the first echo of half the back wall's height).
    pub fn gauge(&mut self) -> GaugeReading {
        let p = self.probe_point();
        let mut t = self.thickness_at(p);
        if let Some((d, _)) = self
            .intercepts()
            .filter(|(d, share)| d.kind == DefectKind::Lamination && *share >= 0.5)
            .min_by(|a, b| a.0.depth.total_cmp(&b.0.depth))
        {
            t = d.depth;
        }
        GaugeReading::single(t + self.rng.normal() * 0.00002)
    }

    /// One line-scan sample at the probe: each flaw returns its reflectivity times the share of
    /// the beam it intercepts and shadows the back wall by as much; the echo reported is the
    /// strongest one above the gate.
    pub fn scan_sample(&mut self) -> ScanSample {
        let mut back_wall: Real = 1.0;
        let mut best: Option<(Real, Real)> = None;
        for (d, share) in self.intercepts() {
            let (reflectivity, shadow) = match d.kind {
                DefectKind::Lamination => (LAMINATION_REFLECTIVITY, 1.0),
                DefectKind::Inclusion => (INCLUSION_REFLECTIVITY, INCLUSION_SHADOW),
            };
            back_wall -= shadow * share;
            let amplitude = reflectivity * share;
            if best.is_none_or(|b| amplitude > b.1) {
                best = Some((d.depth, amplitude));
            }
        }
        let at = self.probe_point();
        let noise = noise_at(self.cfg.seed, 1, at) * NOISE;
        let echo_noise = noise_at(self.cfg.seed, 2, at) * NOISE;
        let back_wall = (back_wall.max(0.0) - noise.abs()).clamp(0.0, 1.0);
        ScanSample {
            // The flaw detector times the back wall where its echo clears the gate.
            thickness: (back_wall >= self.cfg.gate).then(|| self.thickness_at(at)),
            ..ScanSample::new(
                back_wall,
                best.map(|(depth, a)| (depth, (a + echo_noise).clamp(0.0, 1.0)))
                    .filter(|(_, a)| *a >= self.cfg.gate)
                    .map(|(depth, amplitude)| Indication { depth, amplitude }),
            )
        }
    }

    /// Least distance from the true footprint's corners to any plate edge, m.
    pub fn clearance(&self) -> Real {
        let (l, w) = (self.cfg.footprint.0 / 2.0, self.cfg.footprint.1 / 2.0);
        [(l, w), (l, -w), (-l, w), (-l, -w)]
            .iter()
            .map(|&(x, y)| {
                let q = self.pose.to_plate(Point2::new(x, y));
                q.x.min(self.cfg.length - q.x)
                    .min(q.y)
                    .min(self.cfg.width - q.y)
            })
            .fold(Real::INFINITY, Real::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> WorldConfig {
        WorldConfig {
            defects: vec![Defect {
                kind: DefectKind::Lamination,
                x: 1.0,
                y: 0.2,
                diameter: 0.05,
                depth: 0.006,
            }],
            start: Pose2::new(0.6, 0.2, 0.0),
            ..WorldConfig::exact(2.0, 1.0, 0.012)
        }
    }

    #[test]
    fn straight_drive_moves_and_counts_like_the_wheels() {
        let mut w = World::new(cfg());
        for _ in 0..100 {
            w.step(
                WheelSpeeds {
                    left: 0.04,
                    right: 0.04,
                },
                0.1,
            );
        }
        // 0.4 m at 40 mm/s for 10 s; 0.4 / (2π·0.03) turns × 1024 counts = 2173.
        assert!((w.pose().x - 1.0).abs() < 1e-9 && w.pose().heading.abs() < 1e-12);
        let e = w.encoders();
        assert_eq!(
            e.left,
            (0.4 / (std::f64::consts::TAU * 0.03) * 1024.0_f64).floor() as i64
        );
        assert_eq!(e.left, e.right);
    }

    #[test]
    fn the_camera_shakes_only_while_driving_and_leaves_the_drive_as_it_was() {
        let shaken = WorldConfig {
            vibration: 0.23f64.to_radians(),
            slip: 0.005,
            profile: planner_scene::profile::by_name("steel-240lux").unwrap(),
            ..cfg()
        };
        let still = WorldConfig {
            vibration: 0.0,
            ..shaken.clone()
        };
        let (mut a, mut b) = (World::new(shaken), World::new(still));
        let (mut fa, mut fb) = (Vec::new(), Vec::new());
        let frames = |a: &mut World, b: &mut World, fa: &mut Vec<u16>, fb: &mut Vec<u16>| {
            a.render(0.0, fa);
            b.render(0.0, fb);
            fa != fb
        };
        assert!(
            !frames(&mut a, &mut b, &mut fa, &mut fb),
            "standing: no shake"
        );
        let drive = WheelSpeeds {
            left: 0.04,
            right: 0.04,
        };
        let mut differ = 0;
        for _ in 0..10 {
            a.step(drive, 0.1);
            b.step(drive, 0.1);
            assert_eq!(a.pose(), b.pose(), "the shake does not move the crawler");
            differ += usize::from(frames(&mut a, &mut b, &mut fa, &mut fb));
        }
        assert_eq!(differ, 10, "driving: every frame shaken");
        // Held still, it stops (the frames themselves now differ in their noise: the
        // renderer's draws at an edge depend on where the edge was).
        a.hold();
        assert!(!a.moving, "held: no shake");
    }

    #[test]
    fn pivot_turns_in_place() {
        let mut w = World::new(cfg());
        // Quarter turn: each wheel travels (π/2)·(0.1 m).
        let arc = std::f64::consts::FRAC_PI_2 * 0.1;
        for _ in 0..10 {
            w.step(
                WheelSpeeds {
                    left: -arc,
                    right: arc,
                },
                0.1,
            );
        }
        assert!((w.pose().heading - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
        assert!((w.pose().x - 0.6).abs() < 1e-9);
    }

    #[test]
    fn the_scan_noise_belongs_to_the_place_and_has_its_spread() {
        let p = Point2::new(0.7, 0.3);
        assert_eq!(noise_at(7, 1, p), noise_at(7, 1, p));
        // A millimetre off, nearly the same; another seed or field, another value.
        let near = noise_at(7, 1, Point2::new(0.701, 0.3));
        assert!((near - noise_at(7, 1, p)).abs() < 0.8);
        assert_ne!(noise_at(8, 1, p), noise_at(7, 1, p));
        assert_ne!(noise_at(7, 2, p), noise_at(7, 1, p));
        // Standard normal over the plate.
        let v: Vec<Real> = (0..20_000)
            .map(|k| {
                noise_at(
                    3,
                    1,
                    Point2::new(k as Real * 0.0037, (k % 97) as Real * 0.011),
                )
            })
            .collect();
        let mean = v.iter().sum::<Real>() / v.len() as Real;
        let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<Real>() / v.len() as Real).sqrt();
        assert!(mean.abs() < 0.03 && (sd - 1.0).abs() < 0.03, "{mean} {sd}");
    }

    #[test]
    fn the_probe_sees_the_lamination_under_it() {
        let mut w = World::new(cfg());
        assert!(w.scan_sample().indication.is_none());
        assert!((w.gauge().thickness - 0.012).abs() < 1e-4);
        for _ in 0..100 {
            w.step(
                WheelSpeeds {
                    left: 0.04,
                    right: 0.04,
                },
                0.1,
            );
        }
        let s = w.scan_sample();
        assert!(s.back_wall < 0.2);
        assert_eq!(s.indication.map(|i| (i.depth * 1000.0).round()), Some(6.0));
        assert!((w.gauge().thickness - 0.006).abs() < 1e-4);
    }
}
