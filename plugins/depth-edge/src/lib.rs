//! Depth-edge localization: from one depth frame, where is the crawler relative to the plate's
//! edges? The paper's algorithm (Gilmour et al., Section III.A–B), made robust and fast.
//!
//! Per frame: [`level`] fits the plate plane and corrects the camera's real pitch and roll about
//! its centre; then, in the default robust mode, [`scan`] finds the plate's end along image rows
//! (parallel edge) and columns (edge ahead) with support on both sides, places each edge point on
//! the levelled plate plane, and [`fit`] fits the edge lines robustly, weighted by the footprint
//! of a pixel at its range. The `paper` mode runs Table 3's raster and two half-averages on the
//! same levelled cloud instead ([`paper`]). Only the pixels that can land in the regions of
//! interest are touched, and every buffer is reused: no heap allocation per frame once warm.
//!
//! A frame the localizer cannot vouch for is refused with a short reason; refusing is always
//! better than a wrong number.

pub mod bleed;
pub mod config;
pub mod fit;
pub mod level;
pub mod paper;
pub mod reads;
pub mod scan;

pub use bleed::{Bleed, EdgeBleed};
pub use config::{Config, Mode};

use level::Levelled;
use planner_sdk::math::Point3;
use planner_sdk::{
    DepthFrame, EdgeEstimate, EstimateQuality, Intrinsics, Localization, LocalizationContext,
    Localizer, PluginError, Refusal, Regions,
};

/// The plugin's name as missions refer to it.
pub const NAME: &str = "depth-edge";

/// Shortest raster the noise may leave, m.
const MIN_RASTER: f64 = 0.1;

/// The most an answered edge ahead may be off, m: the legs stop before that edge on it.
const AHEAD_WORST: f64 = 0.020;

/// The depth-edge localizer with its reused buffers.
#[derive(Debug)]
pub struct DepthEdge {
    cfg: Config,
    samples: level::Samples,
    points: Vec<(f64, f64, f64)>,
    /// The last frame's edge points as found in the image (u, v), before the bleed is taken
    /// off (calibration reads them): the parallel edge's, then the edge ahead's.
    image_parallel: Vec<(f64, f64)>,
    image_ahead: Vec<(f64, f64)>,
    /// Outward steps of the last frame's scans (parallel along u, ahead along v).
    steps_out: (f64, f64),
    /// The last parallel fit's edge points (crawler frame, plate surface).
    edge: Vec<Point3>,
    scratch: Vec<f64>,
    raster: paper::Raster,
    best: Vec<f64>,
    lines: scan::Lines,
    /// The pixels the robust mode reads of the frame at hand ([`reads`]).
    regions: Regions,
}

fn refuse(reason: String, quality: Option<EstimateQuality>) -> Localization {
    Localization::Refused(Refusal { reason, quality })
}

impl DepthEdge {
    /// A localizer with these settings.
    pub fn new(cfg: Config) -> Self {
        DepthEdge {
            cfg,
            samples: level::Samples::default(),
            points: Vec::with_capacity(1024),
            image_parallel: Vec::with_capacity(1024),
            image_ahead: Vec::with_capacity(1024),
            steps_out: (1.0, -1.0),
            edge: Vec::with_capacity(1024),
            scratch: Vec::with_capacity(1024),
            raster: paper::Raster::default(),
            best: Vec::with_capacity(256),
            lines: scan::Lines::default(),
            regions: Regions::default(),
        }
    }

    /// A localizer from the mission's `config:` map as JSON text.
    pub fn from_config_json(text: &str) -> Result<Self, PluginError> {
        Config::from_json(text)
            .map(DepthEdge::new)
            .map_err(PluginError::Config)
    }

    /// The settings.
    pub fn config(&self) -> &Config {
        &self.cfg
    }

    /// Clamped pixel column of a levelled point (the image border when it projects outside).
    fn column(lv: &Levelled, p: Point3) -> Option<f64> {
        lv.project(&p)
            .map(|(u, _)| u.clamp(0.0, lv.k.width as f64 - 1.0))
    }

    /// Image row of the plate-plane point (x, y), clamped to the image.
    fn row(lv: &Levelled, x: f64, y: f64) -> Option<f64> {
        lv.project(&Point3::new(x, y, lv.surface_z(x)))
            .map(|(_, v)| v.clamp(0.0, lv.k.height as f64 - 1.0))
    }

    /// Scan length from `start` in steps of `step`: `n`, or as far as the regions allow.
    fn within(
        regions: Option<&Regions>,
        start: (isize, isize),
        step: (isize, isize),
        n: usize,
    ) -> usize {
        regions.map_or(n, |r| {
            r.run(
                (start.0 as i64, start.1 as i64),
                (step.0 as i64, step.1 as i64),
                n,
            )
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn parallel_robust(
        &mut self,
        lv: &Levelled,
        frame: &DepthFrame<'_>,
        ctx: &LocalizationContext<'_>,
        regions: Option<&Regions>,
        x0: f64,
        x1: f64,
    ) -> (scan::Seen, Option<fit::LineFit>) {
        let cfg = &self.cfg;
        let side = ctx.edge_side.sign();
        let w = lv.k.width as usize;
        self.lines.lines.clear();
        for v in 0..lv.k.height as usize {
            let Some((pc, _)) = lv.on_plate(lv.k.ppx, v as f64) else {
                continue;
            };
            if pc.x < x0 || pc.x > x1 {
                continue;
            }
            let (y_in, y_out) = reads::across(cfg, ctx, pc.x);
            let (Some(u_in), Some(u_out)) = (
                Self::column(lv, Point3::new(pc.x, y_in, lv.plate_z)),
                Self::column(lv, Point3::new(pc.x, y_out, lv.plate_z)),
            ) else {
                continue;
            };
            let step = if u_out >= u_in { 1 } else { -1 };
            let n = (u_out - u_in).abs() as usize + 1;
            let start = (u_in.round() as isize, v as isize);
            let n = Self::within(regions, start, (step, 0), n);
            if n > 0 {
                self.lines.lines.push((start, (step, 0), n));
            }
        }
        let data = frame.data;
        let (seen, last) = self.lines.run(
            |&(start, step, n), seen, _| scan::scan(lv, data, w, start, step, n, seen),
            &mut self.image_parallel,
        );
        let outward = last.map_or(1.0, |i| self.lines.lines[i].1.0 as f64);
        self.steps_out.0 = outward;
        // Take the camera's bleed off each point along its row: the boundary's image slope
        // comes from a line through the points themselves (a straight edge on a plane images
        // as a straight line).
        let bleed = cfg.edge_bleed.for_sign(side);
        let shift = if bleed.is_zero() {
            0.0
        } else {
            self.points.clear();
            self.points
                .extend(self.image_parallel.iter().map(|&(u, v)| (v, u, 1.0)));
            fit::robust_line(&self.points, 0.5, &mut self.scratch)
                .map_or(0.0, |l| bleed.row_shift(l.b))
        };
        self.points.clear();
        for &(ue, ve) in &self.image_parallel {
            if let Some((p, z)) = scan::edge_point(lv, ue - outward * shift, ve)
                && p.x >= x0
                && p.x <= x1
                && side * p.y > 0.0
            {
                let footprint = z / lv.k.fx;
                self.points.push((p.x, p.y, 1.0 / (footprint * footprint)));
            }
        }
        let f = fit::robust_line(&self.points, 5e-4, &mut self.scratch);
        self.edge.clear();
        self.edge
            .extend(self.points.iter().map(|&(x, y, _)| Point3::new(x, y, 0.0)));
        (seen, f)
    }

    #[allow(clippy::too_many_arguments)]
    fn ahead_robust(
        &mut self,
        lv: &Levelled,
        frame: &DepthFrame<'_>,
        regions: Option<&Regions>,
        window: (f64, f64),
        tracked: bool,
        side: f64,
        followed: &fit::LineFit,
    ) -> Option<f64> {
        let cfg = &self.cfg;
        // Across as much of the edge ahead as the view gives, short of the followed edge: its
        // steps are far apart at range, and their errors average out only over many columns.
        let half = cfg.ahead_half_width_mm / 1000.0;
        // The followed edge, y = a + b·x, comes nearer the axis across the window when the
        // crawler is skewed: kept 50 mm clear of wherever it lies there.
        let nearest = [window.0, window.1]
            .iter()
            .map(|&x| (followed.a + followed.b * x).abs())
            .fold(f64::INFINITY, f64::min);
        let near_edge = (nearest - 0.05).max(0.0).min(half);
        let (y0, y1) = if side > 0.0 {
            (-half, near_edge)
        } else {
            (-near_edge, half)
        };
        let w = lv.k.width as usize;
        let corners = [
            (window.0, y0),
            (window.0, y1),
            (window.1, y0),
            (window.1, y1),
        ];
        let (mut u_lo, mut u_hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (x, y) in corners {
            let u = Self::column(lv, Point3::new(x, y, lv.plate_z))?;
            u_lo = u_lo.min(u);
            u_hi = u_hi.max(u);
        }
        let v_near = Self::row(lv, window.0, 0.5 * (y0 + y1))?;
        let v_far = Self::row(lv, window.1, 0.5 * (y0 + y1))?;
        let n = (v_near - v_far).abs() as usize + 1;
        let step = if v_far <= v_near { -1 } else { 1 };
        self.lines.lines.clear();
        let mut u = u_lo.floor() as isize;
        while u as f64 <= u_hi {
            let start = (u, v_near.round() as isize);
            let n = Self::within(regions, start, (0, step), n);
            if n > 0 {
                self.lines.lines.push((start, (0, step), n));
            }
            // Every other column where the edge is tracked; the search over the whole view,
            // most frames of a leg, only finds it (a third of the columns still pin it).
            u += if tracked { 2 } else { 6 };
        }
        let data = frame.data;
        self.lines.run(
            |&(start, step, n), seen, buf| scan::step_scan(lv, data, w, start, step, n, seen, buf),
            &mut self.image_ahead,
        );
        let outward = step as f64;
        self.steps_out.1 = outward;
        let bleed = cfg.edge_bleed.for_sign(side);
        let shift = if bleed.is_zero() || self.image_ahead.len() < 2 {
            0.0
        } else {
            self.points.clear();
            self.points
                .extend(self.image_ahead.iter().map(|&(u, v)| (u, v, 1.0)));
            fit::robust_line(&self.points, 0.5, &mut self.scratch)
                .map_or(0.0, |l| bleed.column_shift(l.b))
        };
        self.points.clear();
        let mut along_sum = 0.0;
        for &(ue, ve) in &self.image_ahead {
            let ve = ve - outward * shift;
            if let Some((p, z)) = scan::edge_point(lv, ue, ve)
                && p.y >= y0
                && p.y <= y1
                && p.x >= window.0
                && p.x <= window.1
            {
                let next = lv
                    .on_plate(ue, ve + step as f64)
                    .map_or(z / lv.k.fy, |(q, _)| (q - p).norm());
                along_sum += next;
                self.points.push((p.y, p.x, 1.0 / (next * next)));
            }
        }
        if self.points.len() < cfg.min_ahead_points {
            return None;
        }
        // Far ahead one image row spans centimetres of plate: the edge points are quantised to
        // rows, so the fit's scale and the residual allowed grow with that footprint.
        let footprint = along_sum / self.points.len() as f64;
        let f = fit::robust_line(&self.points, 0.3 * footprint, &mut self.scratch)?;
        // Believed when the fit pins the distance: its standard error (neighbouring columns'
        // errors are correlated, so half the inliers count) within the limit, and most columns
        // agree with it.
        let standard_error = f.residual / (f.inliers as f64 / 2.0).sqrt();
        // Nor beyond where its steps can be checked (the odd column nearer does not make it
        // so), nor where the scans would run past the camera's range (the end of the depth, not
        // the plate's, would be taken for the step).
        let d = f.distance();
        let depth = lv.depth_ahead(d);
        // And only where the most it could be off is within AHEAD_WORST: four standard errors
        // of its fit, and what a bow the levelling could not rule out does (it moves the top
        // at the edge by `top_doubt`, and the edge found by that over the ray's slope).
        let h = lv.centre.z - lv.plate_z;
        let bow_error = lv.top_doubt(d) * d / h.max(0.05);
        (depth <= scan::checkable_to(lv).min(0.85 * lv.max_range)
            && 4.0 * standard_error + bow_error <= AHEAD_WORST
            && f.inliers >= cfg.min_ahead_points
            && 2 * f.inliers >= self.points.len()
            && standard_error <= cfg.max_ahead_error_mm / 1000.0)
            .then(|| f.distance())
    }

    /// Localizes a levelled frame, reading only what `regions` holds when given.
    fn localize_levelled(
        &mut self,
        lv: &Levelled,
        frame: &DepthFrame<'_>,
        ctx: &LocalizationContext<'_>,
        regions: Option<&Regions>,
    ) -> Localization {
        let cfg = self.cfg.clone();
        let reads::Raster { x0, mut x1, need } = reads::raster(&cfg, ctx);
        let mut quality = EstimateQuality {
            plane_residual: lv.residual,
            ..EstimateQuality::default()
        };
        // The raster ends where the plate stops standing out of the noise (a thin plate's
        // sooner); too little of it left is a refusal.
        let limit = lv.visible_to();
        if lv.depth_ahead(x1) > limit {
            let lo = lv.distance_at_depth(limit);
            if lo - x0 < MIN_RASTER {
                return refuse(
                    format!(
                        "plate {:.0} mm thick is within the depth noise beyond {:.2} m, leaving \
                         {:.0} mm of the raster (need {:.0})",
                        lv.thickness * 1000.0,
                        limit,
                        (lo - x0).max(0.0) * 1000.0,
                        MIN_RASTER * 1000.0
                    ),
                    Some(quality),
                );
            }
            x1 = lo;
        }
        let side = ctx.edge_side.sign();
        let (missing_fraction, line) = match cfg.mode {
            Mode::Robust => {
                let (seen, f) = self.parallel_robust(lv, frame, ctx, regions, x0, x1);
                (seen.missing as f64 / seen.pixels.max(1) as f64, f)
            }
            Mode::Paper => {
                let (w, h) = (lv.k.width as usize, lv.k.height as usize);
                let rows = match (Self::row(lv, x1, 0.0), Self::row(lv, x0, 0.0)) {
                    (Some(a), Some(b)) => (a.min(b) as usize)..((a.max(b) as usize + 1).min(h)),
                    _ => 0..0,
                };
                let lateral = cfg.lateral_range_mm / 1000.0;
                let cols = match (
                    Self::column(lv, Point3::new(x1, 0.0, lv.plate_z)),
                    Self::column(lv, Point3::new(x0, side * lateral, lv.plate_z)),
                ) {
                    (Some(a), Some(b)) => (a.min(b) as usize)..((a.max(b) as usize + 1).min(w)),
                    _ => 0..0,
                };
                // Only the segments before the raster's end (shortened near the edge ahead):
                // the rows scanned reach a little further off the axis, and a segment there
                // would take the plate's corner for its edge.
                let segment = cfg.segment_mm / 1000.0;
                let r = paper::ParallelRaster {
                    x0,
                    segment,
                    segments: cfg
                        .segments
                        .min(((x1 - x0) / segment).floor().max(0.0) as usize),
                    section: cfg.section_mm / 1000.0,
                    sections: cfg.sections,
                    side,
                };
                let e = self
                    .raster
                    .parallel(lv, frame.data, w, rows, cols, &r, &mut self.points);
                (
                    e.missing as f64 / e.pixels.max(1) as f64,
                    fit::half_averages(&self.points),
                )
            }
        };
        quality.missing_fraction = missing_fraction;
        let Some(line) = line else {
            return refuse(
                format!("no parallel edge found ({} edge points)", self.points.len()),
                Some(quality),
            );
        };
        quality.edge_points = line.inliers as u32;
        quality.line_residual = line.residual;
        quality.parallel_sigma = line.sigma_a;
        quality.skew_sigma = line.sigma_b.atan();
        if cfg.mode == Mode::Robust {
            // An edge seen far off is jagged by a pixel or so of bleed, and more of noise, at
            // millimetres a pixel: the residual allowed grows with the points' mean footprint.
            let footprint = if self.points.is_empty() {
                0.0
            } else {
                self.points.iter().map(|p| p.2.sqrt().recip()).sum::<f64>()
                    / self.points.len() as f64
            };
            let max_res = (cfg.max_line_residual_mm / 1000.0).max(3.0 * footprint);
            if missing_fraction > cfg.max_missing_fraction {
                return refuse(
                    format!(
                        "{:.0} % of the edge region has no depth (limit {:.0} %)",
                        missing_fraction * 100.0,
                        cfg.max_missing_fraction * 100.0
                    ),
                    Some(quality),
                );
            }
            if line.inliers < need {
                return refuse(
                    format!("too few edge points ({} < {need})", line.inliers),
                    Some(quality),
                );
            }
            let fraction = line.inliers as f64 / self.points.len().max(1) as f64;
            if fraction < cfg.min_inlier_fraction {
                return refuse(
                    format!(
                        "edge points disagree ({:.0} % on the line, need {:.0} %)",
                        fraction * 100.0,
                        cfg.min_inlier_fraction * 100.0
                    ),
                    Some(quality),
                );
            }
            if line.residual > max_res {
                return refuse(
                    format!(
                        "edge line residual {:.1} mm > {:.1} mm",
                        line.residual * 1000.0,
                        max_res * 1000.0
                    ),
                    Some(quality),
                );
            }
            if line.sigma_a > cfg.max_edge_sigma_mm / 1000.0 {
                return refuse(
                    format!(
                        "edge distance not pinned: its standard error {:.1} mm > {:.1} mm \
                         (from {} edge points with a residual of {:.1} mm)",
                        line.sigma_a * 1000.0,
                        cfg.max_edge_sigma_mm,
                        line.inliers,
                        line.residual * 1000.0
                    ),
                    Some(quality),
                );
            }
            if line.a * side <= 0.0 {
                return refuse(
                    format!("edge found on the wrong side (expected {})", ctx.edge_side),
                    Some(quality),
                );
            }
        }
        // A camera mounted off sideways shows the edge that much further out at every range.
        let parallel_distance = line.distance()
            - if cfg.mode == Mode::Robust {
                cfg.edge_bleed.for_sign(side).outward_mm / 1000.0
            } else {
                0.0
            };
        let skew = -line.b.atan();
        // The edge ahead: around the previous estimate, or searched over the whole view.
        let (a, b, tracked) = reads::ahead_window(&cfg, lv, ctx);
        let window = (a, b);
        let perpendicular_distance = match cfg.mode {
            Mode::Robust => self.ahead_robust(lv, frame, regions, window, tracked, side, &line),
            Mode::Paper => {
                let (w, h) = (lv.k.width as usize, lv.k.height as usize);
                let y0 = cfg.perpendicular_start_mm / 1000.0;
                let y1 =
                    y0 + cfg.perpendicular_segments as f64 * cfg.perpendicular_segment_mm / 1000.0;
                let rows = match (Self::row(lv, window.1, 0.0), Self::row(lv, window.0, 0.0)) {
                    (Some(a), Some(b)) => (a.min(b) as usize)..((a.max(b) as usize + 1).min(h)),
                    _ => 0..0,
                };
                let cols = match (
                    Self::column(lv, Point3::new(window.0, y1, lv.plate_z)),
                    Self::column(lv, Point3::new(window.0, y0, lv.plate_z)),
                ) {
                    (Some(a), Some(b)) => (a.min(b) as usize)..((a.max(b) as usize + 1).min(w)),
                    _ => 0..0,
                };
                paper::ahead(
                    lv,
                    frame.data,
                    w,
                    rows,
                    cols,
                    y0,
                    cfg.perpendicular_segment_mm / 1000.0,
                    cfg.perpendicular_segments,
                    window,
                    &mut self.best,
                )
            }
        };
        Localization::Estimate(EdgeEstimate {
            edge_side: ctx.edge_side,
            parallel_distance,
            skew,
            perpendicular_distance,
            quality,
        })
    }
}

/// Where a frame's edges truly are, as a tape measures them (`planner render`'s truth.jsonl).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeTruth {
    /// Distance to the followed edge, m.
    pub parallel_distance: f64,
    /// Heading relative to it, radians CCW.
    pub skew: f64,
    /// Distance to the edge ahead, m, when measured.
    pub perpendicular_distance: Option<f64>,
}

/// A frame's residual: of the values within three times the largest plausible bleed (a step
/// found elsewhere, another edge or an object, is no evidence of it), the mean of those within
/// 5 px of their median. When not even a third lie that near, the median of all: the truth
/// does not match, and the calibration says so.
fn trimmed_mean(v: &mut Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    let all = v.len();
    let near: Vec<f64> = v
        .iter()
        .copied()
        .filter(|r| r.abs() <= 3.0 * bleed::MAX_BLEED)
        .collect();
    if near.len() * 3 < all {
        let mid = all / 2;
        v.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
        return Some(v[mid]);
    }
    *v = near;
    let mid = v.len() / 2;
    v.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    let median = v[mid];
    let near: Vec<f64> = v
        .iter()
        .copied()
        .filter(|r| (r - median).abs() <= 5.0)
        .collect();
    Some(near.iter().sum::<f64>() / near.len() as f64)
}

/// The column where the true edge `y = a + b·x` on the levelled plate top crosses row `v`. On
/// a bowed plate the edge's image is a curve, not the line through two of its points: each
/// row's point is found on the edge itself, by bisection on the distance ahead (the edge's
/// image rises toward the horizon as it goes further).
fn edge_column(lv: &level::Levelled, a: f64, b: f64, v: f64) -> Option<f64> {
    let at = |x: f64| lv.project(&Point3::new(x, a + b * x, lv.surface_z(x)));
    let (mut lo, mut hi) = (0.1, lv.max_range + 1.0);
    let (near, far) = (at(lo)?, at(hi)?);
    if !(far.1 <= v && v <= near.1) {
        return None;
    }
    for _ in 0..48 {
        let mid = 0.5 * (lo + hi);
        if at(mid)?.1 > v { lo = mid } else { hi = mid }
    }
    Some(at(0.5 * (lo + hi))?.0)
}

impl DepthEdge {
    /// How far, outward and in pixels, the edges this frame shows lie from where `truth` puts
    /// them, with no bleed taken off: what `planner calibrate` measures the camera's bleed
    /// from. `None` when the frame gives no parallel edge.
    pub fn bleed_residuals(
        &mut self,
        frame: &DepthFrame<'_>,
        ctx: &LocalizationContext<'_>,
        truth: &EdgeTruth,
    ) -> Option<bleed::Residuals> {
        let lv = level::level(
            frame,
            ctx.mount,
            ctx.plate_thickness,
            ctx.previous.and_then(|p| p.perpendicular_distance),
            &self.cfg,
            &mut self.samples,
        )
        .ok()?;
        let kept = std::mem::take(&mut self.cfg.edge_bleed);
        let mode = std::mem::replace(&mut self.cfg.mode, Mode::Robust);
        let ctx = LocalizationContext {
            previous: None,
            ..*ctx
        };
        self.image_parallel.clear();
        self.image_ahead.clear();
        let _ = self.localize_levelled(&lv, frame, &ctx, None);
        self.cfg.edge_bleed = kept;
        self.cfg.mode = mode;
        let side = ctx.edge_side.sign();
        // The true edges in the levelled crawler frame, then in the image: two points each.
        let b = -truth.skew.tan();
        let a = side * truth.parallel_distance * (1.0 + b * b).sqrt();
        let on = |x: f64, y: f64| lv.project(&Point3::new(x, y, lv.surface_z(x)));
        let (p1, p2) = (on(0.3, a + b * 0.3)?, on(1.0, a + b * 1.0)?);
        let beta = (p2.0 - p1.0) / (p2.1 - p1.1);
        let out = self.steps_out.0;
        let found: Vec<(f64, f64, f64)> = self
            .image_parallel
            .iter()
            .filter_map(|&(u, v)| Some((u, v, out * (u - edge_column(&lv, a, b, v)?))))
            .collect();
        let mut rows: Vec<f64> = found.iter().map(|f| f.2).collect();
        let points = rows.len();
        let centre = trimmed_mean(&mut rows)?;
        // Split the residual into pixels (the bleed) and millimetres (the camera's lateral
        // mount error): along the raster a pixel spans from under one to over two millimetres,
        // so r = k + c / (mm per pixel) separates the two.
        let (mut sw, mut sx, mut sy, mut sxx, mut sxy) = (0.0f64, 0.0, 0.0, 0.0, 0.0);
        for &(u, v, r) in &found {
            if (r - centre).abs() > 5.0 {
                continue;
            }
            let (Some((a, _)), Some((b, _))) = (lv.on_plate(u - 0.5, v), lv.on_plate(u + 0.5, v))
            else {
                continue;
            };
            let x = 1.0 / ((b - a).norm() * 1000.0).max(1e-3);
            sw += 1.0;
            sx += x;
            sy += r;
            sxx += x * x;
            sxy += x * r;
        }
        let var = sxx / sw.max(1.0) - (sx / sw.max(1.0)).powi(2);
        let (along_row, offset_mm) = if sw >= 20.0 && var > 1e-4 {
            let c = (sxy / sw - sx / sw * sy / sw) / var;
            (sy / sw - c * sx / sw, c)
        } else {
            (centre, 0.0)
        };
        // The edge ahead is evidence only where its step can be checked.
        let visible = scan::checkable_to(&lv);
        let along_column = truth.perpendicular_distance.and_then(|d| {
            if lv.depth_ahead(d) > visible {
                return None;
            }
            let n = (1.0 + b * b).sqrt();
            let x = |y: f64| d * n - b * y;
            let (q1, q2) = (on(x(-0.1), -0.1)?, on(x(0.1), 0.1)?);
            let gamma = (q2.1 - q1.1) / (q2.0 - q1.0);
            let mut cols: Vec<f64> = self
                .image_ahead
                .iter()
                .map(|&(u, v)| self.steps_out.1 * (v - (q1.1 + (u - q1.0) * gamma)))
                .collect();
            Some((trimmed_mean(&mut cols)?, gamma))
        });
        Some(bleed::Residuals {
            along_row,
            offset_mm,
            beta,
            points,
            along_column,
        })
    }
}

impl Localizer for DepthEdge {
    fn name(&self) -> &str {
        NAME
    }

    fn edge_points(&self) -> &[Point3] {
        &self.edge
    }

    fn localize(
        &mut self,
        frame: &DepthFrame<'_>,
        ctx: &LocalizationContext<'_>,
    ) -> Result<Localization, PluginError> {
        self.edge.clear();
        let k = frame.intrinsics;
        let expected = k.width as usize * k.height as usize;
        if frame.data.len() != expected {
            return Ok(refuse(
                format!(
                    "frame has {} pixels, the camera's {}×{} needs {expected}",
                    frame.data.len(),
                    k.width,
                    k.height
                ),
                None,
            ));
        }
        if !(ctx.plate_thickness.is_finite() && ctx.plate_thickness > 0.0) {
            return Err(PluginError::Config(format!(
                "plate thickness {} m is not positive",
                ctx.plate_thickness
            )));
        }
        let lv = match level::level(
            frame,
            ctx.mount,
            ctx.plate_thickness,
            ctx.previous.and_then(|p| p.perpendicular_distance),
            &self.cfg,
            &mut self.samples,
        ) {
            Ok(lv) => lv,
            Err(f) => {
                return Ok(refuse(
                    f.reason,
                    f.residual.map(|r| EstimateQuality {
                        plane_residual: r,
                        ..EstimateQuality::default()
                    }),
                ));
            }
        };
        if self.cfg.mode != Mode::Robust {
            return Ok(self.localize_levelled(&lv, frame, ctx, None));
        }
        // The robust mode reads only its regions, so that a source may make no more.
        let mut regions = std::mem::take(&mut self.regions);
        reads::regions(&self.cfg, k, ctx, &mut regions);
        let answer = self.localize_levelled(&lv, frame, ctx, Some(&regions));
        self.regions = regions;
        Ok(answer)
    }

    fn regions(&mut self, k: &Intrinsics, ctx: &LocalizationContext<'_>) -> Option<&Regions> {
        if self.cfg.mode != Mode::Robust {
            return None;
        }
        reads::regions(&self.cfg, k, ctx, &mut self.regions);
        Some(&self.regions)
    }
}

/// RMS height of the plate's points about the levelled plate plane in a patch ahead of the
/// crawler (x 0.3–0.5 m, |y| ≤ 0.1 m), m: the "Z-noise" of the paper's Table 4. `None` when the
/// frame does not level.
pub fn plate_z_noise(
    frame: &DepthFrame<'_>,
    ctx: &LocalizationContext<'_>,
    cfg: &Config,
) -> Option<f64> {
    let lv = level::level(
        frame,
        ctx.mount,
        ctx.plate_thickness,
        ctx.previous.and_then(|p| p.perpendicular_distance),
        cfg,
        &mut level::Samples::default(),
    )
    .ok()?;
    let (w, h) = (lv.k.width as usize, lv.k.height as usize);
    let (mut ss, mut n) = (0.0, 0usize);
    for v in (0..h).step_by(2) {
        for u in (0..w).step_by(2) {
            let raw = frame.data[v * w + u];
            if raw == 0 {
                continue;
            }
            let p = lv.point(u as f64, v as f64, raw as f64 * lv.k.depth_scale);
            if (0.3..=0.5).contains(&p.x) && p.y.abs() <= 0.1 {
                let dz = p.z - lv.plate_z;
                if dz.abs() < 0.5 * lv.thickness {
                    ss += dz * dz;
                    n += 1;
                }
            }
        }
    }
    (n > 0).then(|| (ss / n as f64).sqrt())
}
