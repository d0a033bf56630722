//! Per-frame levelling: fit the plate plane robustly (RANSAC on a sparse grid, then least
//! squares with a bow term, since plates are bowed within their flatness tolerance), tell it
//! from the floor one thickness lower by its distance from the camera, and correct the
//! camera's real pitch and roll about the camera centre.
//!
//! The result, [`Levelled`], maps pixels into the levelled crawler frame, classifies them as
//! plate, below the plate or other, and intersects pixel rays with the plate plane, which is
//! what lets the robust mode place edges without the depth noise.

use crate::config::Config;
use planner_sdk::math::{Matrix3, Matrix4, Point3, Rotation3, Vector3, Vector4};
use planner_sdk::{CameraMount, DepthFrame, Intrinsics, Window};

/// What a pixel shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Class {
    /// No depth.
    Missing,
    /// On the plate top, within the noise.
    Plate,
    /// Well below the plate top: the floor beyond an edge.
    Below,
    /// Anything else: mixed pixels, reflections, objects.
    Other,
}

/// The frame's geometry after levelling.
#[derive(Debug, Clone, Copy)]
pub struct Levelled {
    /// Camera centre in the crawler frame, m.
    pub centre: Point3,
    /// Optical frame to levelled crawler frame.
    pub rotation: Matrix3,
    /// Height of the plate top under the crawler in the levelled frame, m (≈ 0).
    pub plate_z: f64,
    /// The plate's bow along the crawler's x: its top lies `curvature·x²` above the tangent
    /// plane at the crawler, m⁻¹ (negative: it falls away ahead).
    pub curvature: f64,
    /// The stream's intrinsics.
    pub k: Intrinsics,
    /// Plate thickness, m.
    pub thickness: f64,
    /// RMS distance of the plane's inliers from it, m.
    pub residual: f64,
    /// Angle between the plate normal and the nominal mount's vertical, radians.
    pub tilt: f64,
    /// Furthest depth trusted, m.
    pub max_range: f64,
    /// The camera's real pitch found by levelling, radians (positive looks down).
    pub pitch: f64,
    /// The camera's real roll found by levelling, radians.
    pub roll: f64,
    /// The largest bow the levelling cannot rule out beyond the one it models, m⁻¹ (see
    /// [`Levelled::top_doubt`]).
    pub bow_doubt: f64,
    /// The part of `x²` the fitted plane takes up over the levelling's samples, `l₀ + l₁·x`: a
    /// bow the fit did not model shows only as what is left.
    pub bow_lever: [f64; 2],
    /// This frame's depth noise against the D435's ordinary law (1: as the law says; 2: twice
    /// it, as in very low light), from the plate plane's residual; never below 1.
    pub noise: f64,
}

impl Levelled {
    /// The geometry the nominal mount gives, before a frame is levelled: a flat plate top at
    /// the crawler's feet, the ordinary noise.
    pub fn nominal(k: &Intrinsics, mount: &CameraMount, thickness: f64, cfg: &Config) -> Self {
        Levelled {
            centre: mount.position,
            rotation: *mount.optical_to_crawler().matrix(),
            plate_z: 0.0,
            curvature: 0.0,
            k: *k,
            thickness,
            residual: 0.0,
            tilt: 0.0,
            max_range: cfg.max_range_mm / 1000.0,
            pitch: mount.pitch,
            roll: mount.roll,
            noise: 1.0,
            bow_doubt: 0.0,
            bow_lever: [0.0, 0.0],
        }
    }

    /// How far the plate top `x` ahead could lie from the modelled top, m: a bow of
    /// `bow_doubt`, less what the fitted plane takes up of it. Small where the levelling saw the
    /// plate, growing with the square of the distance beyond.
    pub fn top_doubt(&self, x: f64) -> f64 {
        self.bow_doubt * (x * x - self.bow_lever[0] - self.bow_lever[1] * x).abs()
    }

    /// Depth noise (1 σ) at depth `z`, m.
    pub fn sigma(&self, z: f64) -> f64 {
        self.noise * planner_sdk::camera::depth_sigma(z, self.k.fx)
    }

    /// Furthest depth at which the plate stands out of this frame's noise (the SDK's
    /// `plate_visible_to` for the noise measured), m.
    pub fn visible_to(&self) -> f64 {
        planner_sdk::camera::plate_visible_to(self.thickness, self.k.fx) / self.noise.sqrt()
    }

    /// Height of the plate top at `x` ahead of the crawler, m.
    #[inline]
    pub fn surface_z(&self, x: f64) -> f64 {
        self.plate_z + self.curvature * x * x
    }

    /// Optical depth of the plate top `x` ahead on the crawler's axis, m.
    pub fn depth_ahead(&self, x: f64) -> f64 {
        (self.rotation.transpose() * (Point3::new(x, 0.0, self.surface_z(x)) - self.centre)).z
    }

    /// How far ahead on the axis the plate top lies at optical depth `depth` (its depth grows
    /// with the distance), m.
    pub fn distance_at_depth(&self, depth: f64) -> f64 {
        let (mut lo, mut hi) = (0.0, 20.0);
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if self.depth_ahead(mid) > depth {
                hi = mid
            } else {
                lo = mid
            }
        }
        lo
    }

    /// Half-width of the plate band at depth `z`: three sigma, at least 2 mm, and never more
    /// than 45 % of the thickness so the floor stays out.
    pub fn band(&self, z: f64) -> f64 {
        (3.0 * self.sigma(z)).max(0.002).min(0.45 * self.thickness)
    }

    /// Direction of pixel (u, v) in the levelled frame, scaled so its optical z is 1.
    #[inline]
    pub fn ray(&self, u: f64, v: f64) -> Vector3 {
        self.rotation
            * Vector3::new(
                (u - self.k.ppx) / self.k.fx,
                (v - self.k.ppy) / self.k.fy,
                1.0,
            )
    }

    /// The pixel's point at depth `z` (optical), levelled crawler frame.
    #[inline]
    pub fn point(&self, u: f64, v: f64, z: f64) -> Point3 {
        self.centre + self.ray(u, v) * z
    }

    /// Where the ray of (u, v) meets the plate top, or `None` if it does not go down.
    #[inline]
    pub fn on_plate(&self, u: f64, v: f64) -> Option<(Point3, f64)> {
        let d = self.ray(u, v);
        if d.z >= -1e-9 {
            return None;
        }
        let c = self.centre;
        let mut s = (self.plate_z - c.z) / d.z;
        if self.curvature != 0.0 {
            // The bowed top: two Newton steps from the tangent plane's hit are plenty.
            for _ in 0..2 {
                let x = c.x + s * d.x;
                let f = c.z + s * d.z - self.surface_z(x);
                let df = d.z - 2.0 * self.curvature * x * d.x;
                if df.abs() > 1e-9 {
                    s -= f / df;
                }
            }
        }
        Some((c + d * s, s))
    }

    /// Pixel coordinates of a levelled crawler-frame point.
    pub fn project(&self, p: &Point3) -> Option<(f64, f64)> {
        let q = self.rotation.transpose() * (p - self.centre);
        (q.z > 1e-6).then(|| {
            (
                self.k.fx * q.x / q.z + self.k.ppx,
                self.k.fy * q.y / q.z + self.k.ppy,
            )
        })
    }

    /// Height above the plate top of the point at optical depth `z` on ray `d` (from
    /// [`Levelled::ray`]), m.
    #[inline]
    pub fn height(&self, d: &Vector3, z: f64) -> f64 {
        self.centre.z + z * d.z - self.surface_z(self.centre.x + z * d.x)
    }

    /// Classifies a raw depth value at (u, v).
    #[inline]
    pub fn class(&self, u: f64, v: f64, raw: u16) -> Class {
        self.class_on(&self.ray(u, v), raw)
    }

    /// Classifies a raw depth value on ray `d` (from [`Levelled::ray`]).
    #[inline]
    pub fn class_on(&self, d: &Vector3, raw: u16) -> Class {
        if raw == 0 {
            return Class::Missing;
        }
        let z = raw as f64 * self.k.depth_scale;
        if z > self.max_range {
            return Class::Missing;
        }
        let dz = self.height(d, z);
        if dz.abs() <= self.band(z) {
            Class::Plate
        } else if dz < -0.5 * self.thickness {
            Class::Below
        } else {
            Class::Other
        }
    }
}

/// Why levelling failed.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelFailure {
    /// Short reason.
    pub reason: String,
    /// Plane residual, if a plane was fitted.
    pub residual: Option<f64>,
}

/// How much larger a fitted bow's error is than its standard error from the samples' scatter
/// says: neighbouring samples' depth errors are correlated (the stereo matcher's window). On
/// the calibrated profile, plates bowed and sagging 5 and 8 mm over 2 m, the errors of the
/// curvature found over that standard error have an RMS of 1.3–1.6.
const BOW_ERROR_WIDENING: f64 = 1.5;

/// Least bow modelled, m⁻¹: the plate top 4 mm off its tangent plane 1 m ahead (a flat
/// plate's depth, quantised to the millimetre, fits a bow of about half that).
pub const MIN_BOW: f64 = 0.004;

/// A fixed stream of sample triplets, so that a frame always levels the same way.
fn triplet(i: usize, n: usize) -> (usize, usize, usize) {
    let mut x = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xD1B5_4A32_D192_ED03;
    let mut next = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x % n as u64) as usize
    };
    (next(), next(), next())
}

/// The levelling's reused buffers: the grid's samples with their plate bands, and every third
/// of them again as f32 columns, which is what the hypotheses are scored on (a loop over four
/// flat arrays that the compiler vectorises; the samples' own layout kept it scalar, and
/// scoring was a quarter of the localizer's time).
#[derive(Debug, Default)]
pub struct Samples {
    pts: Vec<(Point3, f64)>,
    score: [Vec<f32>; 4],
}

impl Samples {
    fn clear(&mut self) {
        self.pts.clear();
        self.score.iter_mut().for_each(Vec::clear);
    }

    /// Samples within `band` of the plane `n·p + off = 0` or of the floor `thickness` below it,
    /// among the scoring third, times three.
    fn score(&self, n: &Vector3, off: f64, thickness: f64) -> usize {
        let [xs, ys, zs, bands] = &self.score;
        let (nx, ny, nz, off, t) = (
            n.x as f32,
            n.y as f32,
            n.z as f32,
            off as f32,
            thickness as f32,
        );
        let m = xs.len().min(ys.len()).min(zs.len()).min(bands.len());
        let (xs, ys, zs, bands) = (&xs[..m], &ys[..m], &zs[..m], &bands[..m]);
        let mut count = 0u32;
        for i in 0..m {
            let d = nx * xs[i] + ny * ys[i] + nz * zs[i] + off;
            let b = bands[i];
            count += ((d.abs() <= b) | ((d + t).abs() <= b)) as u32;
        }
        count as usize * 3
    }
}

/// Every how many columns of the grid's rows the levelling samples.
const GRID_COLUMN_STEP: usize = 8;

/// The rows and columns the levelling samples: every sixth row of the lower 60 % of the image,
/// where the plate near the crawler is, and on them every [`GRID_COLUMN_STEP`]th column.
pub fn grid(k: &Intrinsics) -> Window {
    Window {
        rows: (k.height as f64 * 0.4) as u32..k.height,
        row_step: 6,
        cols: 4..k.width.saturating_sub(4),
    }
}

/// How far short of the edge ahead the levelling stops sampling, m: the edge's place on the
/// nominal mount (a camera a degree off moves it millimetres there), and across the view of a
/// crawler 2° askew.
const SHORT_OF_THE_EDGE_AHEAD: f64 = 0.05;

/// The normal equations of a least-squares fit on rows r of four terms: Σ r·rᵀ (its upper
/// triangle) and Σ r·z, each entry summed in the samples' order, as the matrix products gave
/// them, without the products' sixteen multiplications a sample.
#[derive(Default)]
struct Normal {
    upper: [f64; 10],
    rhs: [f64; 4],
}

impl Normal {
    #[inline]
    fn add(&mut self, r: [f64; 4], z: f64) {
        let mut k = 0;
        for i in 0..4 {
            for j in i..4 {
                self.upper[k] += r[i] * r[j];
                k += 1;
            }
            self.rhs[i] += r[i] * z;
        }
    }

    fn matrix(&self) -> Matrix4 {
        let mut m = Matrix4::zeros();
        let mut k = 0;
        for i in 0..4 {
            for j in i..4 {
                m[(i, j)] = self.upper[k];
                m[(j, i)] = self.upper[k];
                k += 1;
            }
        }
        m
    }
}

/// Levels one frame; `ahead` is the distance to the edge ahead when the context knows it (the
/// floor beyond it is not sampled). `buffers` are reused.
pub fn level(
    frame: &DepthFrame<'_>,
    mount: &CameraMount,
    thickness: f64,
    ahead: Option<f64>,
    cfg: &Config,
    buffers: &mut Samples,
) -> Result<Levelled, LevelFailure> {
    // Each sample is kept with its plate band (the tolerance at its depth).
    let k = *frame.intrinsics;
    let w = k.width as usize;
    let c = mount.position;
    let mut lv = Levelled::nominal(&k, mount, thickness, cfg);
    // A sparse grid over the lower part of the image, where the plate near the crawler is.
    buffers.clear();
    let g = grid(&k);
    // Where the plate stands out of the noise, near the crawler.
    let near = 1.2_f64
        .min(lv.max_range)
        .min(planner_sdk::camera::plate_visible_to(thickness, k.fx));
    for v in g.rows.clone().step_by(g.row_step as usize) {
        let v = v as usize;
        for u in g.cols.clone().step_by(GRID_COLUMN_STEP) {
            let u = u as usize;
            let raw = frame.data[v * w + u];
            if raw == 0 {
                continue;
            }
            let z = raw as f64 * k.depth_scale;
            if z > near {
                continue;
            }
            // A tighter band than the pixels' own: a plane tilted across the edge, half on the
            // plate and half on the floor a thin plate's thickness below, must not fit.
            let band = lv.band(z).min(0.3 * thickness);
            let p = lv.point(u as f64, v as f64, z);
            // Close to the edge ahead the floor beyond it fills much of the grid, and a plane
            // tilted through plate and floor could explain as many samples as the plate.
            if ahead.is_some_and(|a| p.x > a - SHORT_OF_THE_EDGE_AHEAD) {
                continue;
            }
            if buffers.pts.len().is_multiple_of(3) {
                for (col, x) in buffers.score.iter_mut().zip([p.x, p.y, p.z, band]) {
                    col.push(x as f32);
                }
            }
            buffers.pts.push((p, band));
        }
    }
    let samples = &buffers.pts;
    let n = samples.len();
    if n < 30 {
        return Err(LevelFailure {
            reason: format!("no depth near the crawler ({n} samples)"),
            residual: None,
        });
    }
    let max_tilt = cfg.max_tilt_deg.to_radians();
    let mut best: Option<(usize, Vector3, f64)> = None;
    // Hypotheses are scored on every third sample (the plane is refined on all of them below):
    // with the plate filling most of the view, 48 triplets find it with near certainty.
    for i in 0..48 {
        let (a, b, cc) = triplet(i, n);
        if a == b || b == cc || a == cc {
            continue;
        }
        let (p1, p2, p3) = (samples[a].0, samples[b].0, samples[cc].0);
        let mut nrm = (p2 - p1).cross(&(p3 - p1));
        let len = nrm.norm();
        if len < 1e-9 {
            continue;
        }
        nrm /= len;
        if nrm.z < 0.0 {
            nrm = -nrm;
        }
        if nrm.z.acos() > max_tilt + 0.02 {
            continue;
        }
        let off = -nrm.dot(&p1.coords);
        // A hypothesis is a plate top and the floor one thickness below it, scored by the
        // samples either explains: a plane tilted across the edge, through the plate near the
        // crawler and the floor further off, catches strips of both but explains neither.
        let inliers = buffers.score(&nrm, off, thickness);
        if best.is_none_or(|(bi, _, _)| inliers > bi) {
            best = Some((inliers, nrm, off));
        }
    }
    let Some((count, nrm, off)) = best else {
        return Err(LevelFailure {
            reason: "no plate plane within the mount's tolerance".into(),
            residual: None,
        });
    };
    if count < 30 || count * 10 < n * 3 {
        return Err(LevelFailure {
            reason: format!("no plate plane ({count} of {n} samples fit)"),
            residual: None,
        });
    }
    // Least squares z = a + b·x + c·y (+ e·x² for a bow) on the inliers, twice: the second
    // time on the inliers of the first fit, which a bowed plate's far part rejoins.
    // A function, not a closure, so that each inlier test is inlined into its loop.
    fn fit(
        samples: &[(Point3, f64)],
        bow: bool,
        inlier: impl Fn(&Point3, f64) -> bool,
    ) -> Option<Vector4> {
        let mut normal = Normal::default();
        for (p, band) in samples.iter() {
            if inlier(p, *band) {
                normal.add([1.0, p.x, p.y, if bow { p.x * p.x } else { 0.0 }], p.z);
            }
        }
        let mut m = normal.matrix();
        if !bow {
            m[(3, 3)] = 1.0;
        }
        m.lu().solve(&Vector4::from(normal.rhs))
    }
    let rms = |q: &Vector4| {
        let (mut ss, mut n) = (0.0, 0usize);
        for (p, band) in samples.iter() {
            let d = p.z - (q[0] + q[1] * p.x + q[2] * p.y + q[3] * p.x * p.x);
            if d.abs() <= *band {
                ss += d * d;
                n += 1;
            }
        }
        (ss / n.max(1) as f64).sqrt()
    };
    let refit = |bow: bool| {
        fit(samples, bow, |p: &Point3, band: f64| {
            (nrm.dot(&p.coords) + off).abs() <= band
        })
        .and_then(|q| {
            fit(samples, bow, |p: &Point3, band: f64| {
                (p.z - (q[0] + q[1] * p.x + q[2] * p.y + q[3] * p.x * p.x)).abs() <= band
            })
        })
    };
    let degenerate = || LevelFailure {
        reason: "plate plane is degenerate".into(),
        residual: None,
    };
    let flat = refit(false).ok_or_else(degenerate)?;
    // The bow term only where the plate is bowed: four times its standard error, and at least
    // MIN_BOW. Left free on a flat plate it would trade the pitch for noise.
    // The normal matrix of a fit's inliers, with the bow's column whether it was fitted or not.
    let normal_of = |q: &Vector4| {
        let mut normal = Normal::default();
        for (p, band) in samples.iter() {
            let d = p.z - (q[0] + q[1] * p.x + q[2] * p.y + q[3] * p.x * p.x);
            if d.abs() <= *band {
                normal.add([1.0, p.x, p.y, p.x * p.x], p.z);
            }
        }
        normal.matrix()
    };
    // The standard error of the bow term, from the normal matrix of its fit's inliers.
    let bow_error = |q: &Vector4, m: &Matrix4| {
        m.try_inverse()
            .map_or(f64::INFINITY, |inv| rms(q) * inv[(3, 3)].max(0.0).sqrt())
    };
    let bowed = refit(true).map(|q| {
        let m = normal_of(&q);
        (q, bow_error(&q, &m), m)
    });
    let found = bowed.filter(|(q, sigma, _)| q[3].abs() > MIN_BOW.max(4.0 * sigma));
    let coef4 = found.map_or(flat, |(q, _, _)| q);
    // A bow beyond any flatness tolerance is not a bow: taken as the fit's noise.
    let curvature = if coef4[3].abs() <= 0.05 {
        coef4[3]
    } else {
        0.0
    };
    // How large a bow could be that the model does not hold: three standard errors of the one
    // found; where none was, the bow fitted and three of its standard errors (at least
    // MIN_BOW, which is not modelled); the one found, where too large to believe. The
    // standard error as the samples' scatter gives it, widened by BOW_ERROR_WIDENING.
    let bow_doubt = match (bowed, found) {
        (_, Some((_, sigma, _))) if curvature != 0.0 => 3.0 * BOW_ERROR_WIDENING * sigma,
        (_, Some((q, _, _))) => q[3].abs(),
        (Some((q, sigma, _)), None) => MIN_BOW.max(q[3].abs() + 3.0 * BOW_ERROR_WIDENING * sigma),
        (None, None) => f64::INFINITY,
    };
    // What of a bow the plane takes up: x² regressed on the plane's terms over the inliers of
    // the fit kept (the bowed fit's normal matrix where that is the one).
    let m = found.map_or_else(|| normal_of(&coef4), |(_, _, m)| m);
    let lever = m
        .fixed_view::<3, 3>(0, 0)
        .into_owned()
        .lu()
        .solve(&m.fixed_view::<3, 1>(0, 3).into_owned())
        .map_or([0.0, 0.0], |g| [g[0], g[1]]);
    let coef = Vector3::new(coef4[0], coef4[1], coef4[2]);
    let norm = (1.0 + coef.y * coef.y + coef.z * coef.z).sqrt();
    let nrm = Vector3::new(-coef.y, -coef.z, 1.0) / norm;
    let mut off = -coef.x / norm;
    let (mut ss, mut cnt, mut expected) = (0.0, 0usize, 0.0);
    for (p, band) in samples.iter() {
        let d = nrm.dot(&p.coords) + off - curvature * p.x * p.x * nrm.z;
        if d.abs() <= *band {
            ss += d * d;
            cnt += 1;
            // What the law says this sample's distance from the plane scatters by: its depth
            // error times the share of it across the plane.
            let ray = p - c;
            let z = ray.norm();
            let across = (ray.z / z).abs();
            expected += (planner_sdk::camera::depth_sigma(z, k.fx) * across).powi(2);
        }
    }
    let residual = (ss / cnt.max(1) as f64).sqrt();
    // The band clips the scatter at about 3 σ, which the law's figure is not: a ratio, not a
    // measurement of the noise, but it tells very low light (half as noisy again and more)
    // from ordinary light, which is what the planner planned with.
    let ratio = if expected > 0.0 {
        residual / (expected / cnt.max(1) as f64).sqrt()
    } else {
        1.0
    };
    let noise = if ratio > 1.5 { ratio.min(4.0) } else { 1.0 };
    // Distance of the camera centre above the plane: the camera height for the plate, one
    // thickness more for the floor.
    let mut dist = nrm.dot(&c.coords) + off;
    if (dist - (c.z + thickness)).abs() < (dist - c.z).abs() {
        off -= thickness;
        dist -= thickness;
    }
    let tilt = nrm.z.clamp(-1.0, 1.0).acos();
    if tilt > max_tilt {
        return Err(LevelFailure {
            reason: format!(
                "plate plane tilted {:.1}° from the mount (limit {:.1}°)",
                tilt.to_degrees(),
                cfg.max_tilt_deg
            ),
            residual: Some(residual),
        });
    }
    let _ = off;
    // Solve for the mount's own pitch and roll that make the plate normal vertical: with the
    // normal m seen in the mount's yaw-pitch-roll frame, roll = atan2(m_y, m_z) and
    // pitch = atan2(−m_x, |(m_y, m_z)|). (The smallest rotation taking the normal to vertical
    // would not do: a roll about the pitched optical axis also turns the view in yaw.)
    let ypr = Rotation3::from_axis_angle(&Vector3::z_axis(), mount.yaw)
        * Rotation3::from_axis_angle(&Vector3::y_axis(), mount.pitch)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), mount.roll);
    let m = ypr.inverse() * nrm;
    let roll = m.y.atan2(m.z);
    let pitch = (-m.x).atan2(m.y.hypot(m.z));
    let corrected = CameraMount {
        pitch,
        roll,
        ..*mount
    };
    lv.rotation = *corrected.optical_to_crawler().matrix();
    lv.pitch = pitch;
    lv.roll = roll;
    lv.plate_z = c.z - dist;
    lv.curvature = curvature;
    lv.residual = residual;
    lv.noise = noise;
    lv.bow_doubt = bow_doubt;
    lv.bow_lever = lever;
    lv.tilt = tilt;
    Ok(lv)
}

#[cfg(test)]
mod tests {
    use super::*;
    use planner_scene::{Renderer, Scene, Shot, tilted};
    use planner_sdk::Pose2;

    fn mount() -> CameraMount {
        CameraMount {
            position: Point3::new(0.05, 0.0, 0.30),
            yaw: 0.0,
            pitch: 30f64.to_radians(),
            roll: 0.0,
        }
    }

    /// Levels `data` seen on the reference mount, 12 mm plate, default settings.
    fn levelled(data: &[u16], k: &Intrinsics, samples: &mut Samples) -> Levelled {
        let frame = DepthFrame {
            data,
            intrinsics: k,
            time_s: 0.0,
        };
        level(&frame, &mount(), 0.012, None, &Config::default(), samples).unwrap()
    }

    fn nominal(k: Intrinsics) -> Levelled {
        let m = mount();
        Levelled {
            centre: m.position,
            rotation: *m.optical_to_crawler().matrix(),
            plate_z: 0.0,
            curvature: 0.0,
            k,
            thickness: 0.012,
            residual: 0.0,
            tilt: 0.0,
            max_range: 2.0,
            pitch: m.pitch,
            roll: 0.0,
            noise: 1.0,
            bow_doubt: 0.0,
            bow_lever: [0.0, 0.0],
        }
    }

    #[test]
    fn deprojection_matches_hand_computed_pixels() {
        let lv = nominal(Intrinsics::D435_848X480);
        // The principal point at 0.600 m looks 30° down: 0.600·cos30° = 0.5196 m ahead of the
        // camera (x = 0.05 + 0.5196), 0.600·sin30° = 0.300 m below it (z = 0).
        let p = lv.point(424.0, 240.0, 0.6);
        assert!((p - Point3::new(0.569_615, 0.0, 0.0)).norm() < 1e-6, "{p}");
        // 213 px right of centre is (213/426)·Z = 0.5·Z to the right: y = −0.3 at Z = 0.6.
        let p = lv.point(637.0, 240.0, 0.6);
        assert!(
            (p.y + 0.3).abs() < 1e-9 && (p.x - 0.569_615).abs() < 1e-6,
            "{p}"
        );
        // 100 px below centre at Z = 1: optical (0, 100/426, 1) rotated 30° down.
        let p = lv.point(424.0, 340.0, 1.0);
        let (yo, c, s) = (
            100.0 / 426.0,
            30f64.to_radians().cos(),
            30f64.to_radians().sin(),
        );
        assert!((p.x - (0.05 + c - yo * s)).abs() < 1e-9);
        assert!((p.z - (0.30 - s - yo * c)).abs() < 1e-9);
        // And the plate-plane intersection of that ray lands at z = 0.
        let (q, _) = lv.on_plate(424.0, 340.0).unwrap();
        assert!(q.z.abs() < 1e-12);
    }

    #[test]
    fn levelling_recovers_a_known_pitch_and_roll() {
        let scene = Scene::flat(3.0, 3.0, 0.012);
        let k = Intrinsics::D435_848X480;
        let mut samples = Samples::default();
        let mut data = Vec::new();
        for (dp, dr) in [(2.0, 1.0), (-2.0, -1.0), (1.3, -0.6), (0.0, 0.0)] {
            let shot = Shot {
                pose: Pose2::new(1.0, 1.5, 0.0),
                mount: tilted(&mount(), f64::to_radians(dp), f64::to_radians(dr)),
                intrinsics: k,
            };
            Renderer::render_exact(&scene, &shot, &mut data);
            let lv = levelled(&data, &k, &mut samples);
            assert!(
                (lv.pitch.to_degrees() - (30.0 + dp)).abs() < 0.03,
                "pitch {} for {dp}",
                lv.pitch.to_degrees()
            );
            assert!(
                (lv.roll.to_degrees() - dr).abs() < 0.03,
                "roll {} for {dr}",
                lv.roll.to_degrees()
            );
            assert!(lv.plate_z.abs() < 1e-3, "plate at {}", lv.plate_z);
        }
    }

    #[test]
    fn the_floor_is_not_taken_for_the_plate() {
        // Crawler 150 mm from the edge looking across it: much of the lower image is floor.
        let scene = Scene::flat(3.0, 1.0, 0.012);
        let k = Intrinsics::D435_848X480;
        let shot = Shot {
            pose: Pose2::new(1.0, 0.15, -0.5),
            mount: mount(),
            intrinsics: k,
        };
        let mut data = Vec::new();
        Renderer::render_exact(&scene, &shot, &mut data);
        let lv = levelled(&data, &k, &mut Samples::default());
        assert!(
            lv.plate_z.abs() < 1e-3,
            "plate plane put at {} m",
            lv.plate_z
        );
    }

    /// Where the top truly lies against the levelled model, 0.5–2 m ahead on the axis, is within
    /// `top_doubt` (and 0.3 mm for the plane's own fit), the bow found or not: plates 2 m long,
    /// bowed up or sagging 3, 5 and 8 mm, through frames of the calibrated camera. And the
    /// doubt is not idle: 1.5 m ahead and more, a frame comes within half of it (measured
    /// 0.83), and a flat plate's is about the least bow modelled.
    #[test]
    fn the_top_lies_within_its_doubt_of_the_levelled_model() {
        let k = Intrinsics::D435_848X480;
        let profile = planner_scene::profile::by_name("steel-240lux").unwrap();
        let m = mount();
        let optical_to_crawler = m.optical_to_crawler();
        let (mut closest, mut frames) = (0.0f64, 0);
        for bow in [0.0, 0.003, -0.003, 0.005, -0.005, 0.008, -0.008] {
            let scene = Scene {
                bow,
                ..Scene::flat(2.0, 1.0, 0.012)
            };
            // The top's curvature, as the renderer bows it: `bow` at the middle of the length.
            let q = 4.0 * bow / (scene.length * scene.length);
            for seed in 0..20u64 {
                let pose = Pose2::new(0.4 + 0.01 * seed as f64, 0.5, 0.0);
                let shot = Shot {
                    pose,
                    mount: m,
                    intrinsics: k,
                };
                let mut data = Vec::new();
                Renderer::new(seed).render(&scene, &shot, &profile, &mut data);
                let lv = levelled(&data, &k, &mut Samples::default());
                if bow == 0.0 {
                    assert!(lv.bow_doubt < 1.5 * MIN_BOW, "flat: {}", lv.bow_doubt);
                }
                for x in [0.5, 1.0, 1.5, 2.0] {
                    // The true top x ahead, below the crawler's tangent plane by the bow, seen
                    // from the camera and placed in the levelled frame.
                    let truth = Point3::new(x, 0.0, -q * x * x);
                    let optical = optical_to_crawler.inverse() * (truth - m.position);
                    let p = lv.centre + lv.rotation * optical;
                    let off = (p.z - lv.surface_z(p.x)).abs();
                    let doubt = lv.top_doubt(p.x);
                    // Besides the bow, the plane's own fit: a few hundredths of a millimetre.
                    assert!(
                        off <= doubt + 3e-4,
                        "bow {bow}, seed {seed}, {x} m ahead: the top {:.2} mm off the model, \
                         doubt {:.2} mm (curvature {:.4})",
                        off * 1e3,
                        doubt * 1e3,
                        lv.curvature
                    );
                    if bow != 0.0 && x >= 1.5 {
                        closest = closest.max(off / doubt);
                    }
                }
                frames += 1;
            }
        }
        assert!(
            closest > 0.5,
            "over {frames} frames at most {closest:.2} of the doubt"
        );
    }

    #[test]
    fn near_the_edge_ahead_the_floor_beyond_it_does_not_tilt_the_plate() {
        // Half a metre before the edge ahead the floor beyond it fills most of the lower image:
        // a plane tilted through the plate near the crawler and the floor further off once
        // caught as many samples as the plate and turned the levelled pitch by 5°; nearer
        // still, it did so unless the floor beyond the known edge is left out.
        let scene = Scene::flat(2.0, 1.0, 0.012);
        let k = Intrinsics::D435_848X480;
        let profile = planner_scene::profile::by_name("steel-240lux").unwrap();
        let mut worst: f64 = 0.0;
        for i in 0..90u64 {
            let ahead = 0.36 + 0.002 * i as f64;
            let shot = Shot {
                pose: Pose2::new(2.0 - ahead, 0.2, 0.0),
                mount: mount(),
                intrinsics: k,
            };
            let mut data = Vec::new();
            Renderer::new(i).render(&scene, &shot, &profile, &mut data);
            let frame = DepthFrame {
                data: &data,
                intrinsics: &k,
                time_s: 0.0,
            };
            // The edge ahead as a tracking filter knows it, 10 mm off.
            let lv = level(
                &frame,
                &mount(),
                0.012,
                Some(ahead + 0.01),
                &Config::default(),
                &mut Samples::default(),
            )
            .unwrap_or_else(|f| panic!("{ahead:.3} m ahead: {}", f.reason));
            worst = worst.max((lv.pitch - mount().pitch).abs().to_degrees());
            assert!(
                lv.plate_z.abs() < 2e-3,
                "{ahead} m ahead: plate at {} m",
                lv.plate_z
            );
        }
        assert!(worst < 0.3, "levelled pitch off by up to {worst:.2}°");
    }
}
