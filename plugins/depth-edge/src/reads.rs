//! What the robust mode reads of a frame, known before the frame is taken. The raster along the
//! followed edge and the window about the edge ahead follow from the leg's context alone; the
//! image rows and columns they fall on follow from the nominal mount, widened by a margin for
//! the camera's real pitch, roll and shake. These are the localizer's regions
//! ([`planner_sdk::Regions`]): it reads no pixel outside them, whatever the source, so a frame
//! source that renders only them (the simulator) changes no answer.

use crate::config::{Config, Mode};
use crate::level::{self, Levelled};
use crate::scan;
use planner_sdk::math::Point3;
use planner_sdk::{Intrinsics, LocalizationContext, Regions, Window};

/// Nearest start of a shortened raster ahead of the crawler origin, m: the D435 on the reference
/// mount sees the plate from about 0.23 m.
const NEAREST_RASTER: f64 = 0.23;
/// Fewest edge points on a raster shortened by the edge ahead.
const MIN_SHORT_RASTER_POINTS: usize = 12;

/// How far the regions reach beyond where the nominal mount puts the raster and the window
/// ahead, pixels: 3.2° of pitch or yaw at the D435's 426 px focal length, against a mount
/// error of 0.5° and a shake of 0.23° (1 σ) on the reference crawler.
pub const MARGIN_PX: f64 = 24.0;

/// The parallel edge's raster: from `x0` to `x1` ahead of the crawler, m, with `need` edge
/// points on it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Raster {
    /// Start, m.
    pub x0: f64,
    /// End, m.
    pub x1: f64,
    /// Edge points needed.
    pub need: usize,
}

/// The raster the leg's context gives, before the frame's noise shortens it.
pub fn raster(cfg: &Config, ctx: &LocalizationContext<'_>) -> Raster {
    let mut x0 = ctx.raster_start.unwrap_or(cfg.raster_start_mm / 1000.0);
    let full = cfg.segments as f64 * cfg.segment_mm / 1000.0;
    let mut x1 = x0 + full;
    // Near the edge ahead the raster would run off the plate: end it short of that edge and,
    // to keep 100 mm of it, slide its start back towards the crawler (never nearer than
    // NEAREST_RASTER). Fewer rows are then needed in proportion.
    let mut need = cfg.min_edge_points;
    if let Some(ahead) = ctx.previous.and_then(|p| p.perpendicular_distance) {
        let end = ahead - 0.02;
        if end < x1 {
            x1 = end.max(NEAREST_RASTER + 0.01);
            x0 = x0.min((x1 - 0.1).max(NEAREST_RASTER));
            let kept = ((x1 - x0) / full).clamp(0.0, 1.0);
            need = ((need as f64 * kept).round() as usize).max(MIN_SHORT_RASTER_POINTS);
        }
    }
    Raster { x0, x1, need }
}

/// The followed edge predicted from the previous estimate, as y = a + b·x in the crawler frame.
fn predicted_edge(ctx: &LocalizationContext<'_>) -> Option<(f64, f64)> {
    let side = ctx.edge_side.sign();
    ctx.previous
        .filter(|p| p.edge_side == ctx.edge_side)
        .map(|p| {
            let b = -p.skew.tan();
            (side * p.parallel_distance * (1.0 + b * b).sqrt(), b)
        })
}

/// Where each raster row's scan runs across the edge, y at `x` (inner end, outer end), m.
pub fn across(cfg: &Config, ctx: &LocalizationContext<'_>, x: f64) -> (f64, f64) {
    let side = ctx.edge_side.sign();
    match predicted_edge(ctx) {
        Some((a, b)) => {
            let (y, search) = (a + b * x, cfg.search_mm / 1000.0);
            (y - side * search, y + side * search)
        }
        None => (side * 0.02, side * cfg.lateral_range_mm / 1000.0),
    }
}

/// The stretch ahead searched for the edge ahead, m along the axis, and whether that edge is
/// tracked (around the previous estimate) or searched for over the whole view.
pub fn ahead_window(
    cfg: &Config,
    lv: &Levelled,
    ctx: &LocalizationContext<'_>,
) -> (f64, f64, bool) {
    let range = cfg.perpendicular_range_mm / 1000.0;
    let far = (lv.max_range * lv.max_range - lv.centre.z * lv.centre.z)
        .max(0.0)
        .sqrt()
        + lv.centre.x;
    match ctx.previous.and_then(|p| p.perpendicular_distance) {
        // Far ahead a row spans centimetres: the window keeps a score of rows either side
        // of the step, which its least-squares placement needs in correlated noise.
        Some(d) => {
            let half = range.max(0.25 * d);
            (d - half, d + half, true)
        }
        // The robust mode searches no further than a step could be believed (and a quarter
        // beyond, for the floor behind it): scans past that find nothing it would answer.
        None if cfg.mode == Mode::Robust => {
            let checkable = lv.distance_at_depth(scan::checkable_to(lv).min(0.85 * lv.max_range));
            (0.2, far.min(1.25 * checkable), false)
        }
        None => (0.2, far, false),
    }
}

/// The robust mode's regions for a frame with intrinsics `k` in context `ctx`, into `out`: the
/// levelling's grid, the raster's rows across the edge and the window about the edge ahead.
pub fn regions(cfg: &Config, k: &Intrinsics, ctx: &LocalizationContext<'_>, out: &mut Regions) {
    out.clear();
    out.push(level::grid(k));
    // The nominal geometry with the ordinary noise: the frame's own levelling only moves the
    // rows and columns by its pitch and roll (the margin), and more noise only shortens the
    // raster and the search ahead.
    let lv = Levelled::nominal(k, ctx.mount, ctx.plate_thickness, cfg);
    let r = raster(cfg, ctx);
    let ((a0, b0), (a1, b1)) = (across(cfg, ctx, r.x0), across(cfg, ctx, r.x1));
    let corners = [(r.x0, a0), (r.x0, b0), (r.x1, a1), (r.x1, b1)];
    // The scans' rows are those whose centre column meets the plate within the raster.
    let rows = [r.x0, r.x1].map(|x| (x, 0.0));
    push_window(out, &lv, &rows, &corners);
    let (a, b, _) = ahead_window(cfg, &lv, ctx);
    let half = cfg.ahead_half_width_mm / 1000.0;
    let corners = [(a, -half), (a, half), (b, -half), (b, half)];
    push_window(out, &lv, &[(a, 0.0), (b, 0.0)], &corners);
}

/// A window over the rows the plate points `rows` fall on and the columns `corners` do, widened
/// by the margin and kept on the image.
fn push_window(out: &mut Regions, lv: &Levelled, rows: &[(f64, f64)], corners: &[(f64, f64)]) {
    let project = |&(x, y): &(f64, f64)| lv.project(&Point3::new(x, y, lv.plate_z));
    let (mut v0, mut v1, mut u0, mut u1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for p in rows {
        let Some((_, v)) = project(p) else { return };
        (v0, v1) = (v0.min(v), v1.max(v));
    }
    for p in corners {
        let Some((u, _)) = project(p) else { return };
        (u0, u1) = (u0.min(u), u1.max(u));
    }
    let (w, h) = (lv.k.width as f64, lv.k.height as f64);
    let clamp = |x: f64, size: f64| x.clamp(0.0, size) as u32;
    out.push(Window {
        rows: clamp((v0 - MARGIN_PX).floor(), h)..clamp((v1 + MARGIN_PX).ceil() + 1.0, h),
        row_step: 1,
        cols: clamp((u0 - MARGIN_PX).floor(), w)..clamp((u1 + MARGIN_PX).ceil() + 1.0, w),
    });
}
