//! What the camera can see of the plate top from the crawler: the geometry behind the
//! localizer's reach, where a leg's raster must start, and how close the edge ahead can be seen.
//!
//! A plate-top point (crawler frame, z = 0) is seen when it projects onto the image in front of
//! the camera and its depth is within the camera's trusted range.

use planner_mission::model::Camera;
use planner_sdk::EdgeSide;
use planner_sdk::math::{Point3, Real};

/// Space kept between an edge and the border of the view so the floor beyond it is seen too.
pub const EDGE_VIEW_MARGIN: Real = 0.025;
/// Half-width of the edge-ahead raster across the crawler's axis (Table 3: from y = −0.1 m).
pub const AHEAD_HALF_WIDTH: Real = 0.1;
/// Longest look ahead the geometry is searched over, m.
const FAR: Real = 10.0;
/// Shortest raster a leg is planned with, m: the localizer uses as much of its full length as
/// the camera sees with the plate standing out of the noise (a thin plate's is shorter).
pub const MIN_RASTER: Real = 0.2;
/// Image rows a raster must span unless the localizer is set otherwise: each gives it at most
/// one edge point, and by default it needs 40 (its `min_edge_points`). Far ahead a row spans
/// centimetres, so a far raster has too few.
pub const MIN_ROWS: Real = 40.0;

/// Camera view queries for one camera.
#[derive(Debug, Clone, Copy)]
pub struct View<'a> {
    camera: &'a Camera,
    min_rows: Real,
}

impl<'a> View<'a> {
    /// The view of `camera`.
    pub fn new(camera: &'a Camera) -> Self {
        View {
            camera,
            min_rows: MIN_ROWS,
        }
    }

    /// The view of `camera` for a localizer needing `rows` edge points.
    pub fn needing(camera: &'a Camera, rows: usize) -> Self {
        View {
            camera,
            min_rows: rows as Real,
        }
    }

    /// True when the plate-top point (x, y) of the crawler frame is in view and in range.
    pub fn sees(&self, x: Real, y: Real) -> bool {
        let p = self.camera.mount.to_optical(&Point3::new(x, y, 0.0));
        if !(p.z > 0.0 && p.z <= self.camera.max_range) {
            return false;
        }
        // The D435's depth is referenced to its left imager: a band on the image's left, f·B/Z
        // pixels wide, is seen by that imager only and has no depth.
        let band = self.camera.intrinsics.fx * planner_sdk::camera::D435_BASELINE / p.z;
        match self.camera.intrinsics.project(&p) {
            Some((u, v)) => self.camera.intrinsics.contains(u, v) && u >= band,
            None => false,
        }
    }

    /// How far to `side` of the crawler's axis the plate top is seen at crawler x, m.
    pub fn half_width(&self, x: Real, side: EdgeSide) -> Real {
        let s = side.sign();
        if !self.sees(x, 0.0) {
            return 0.0;
        }
        let (mut lo, mut hi) = (0.0, FAR);
        if self.sees(x, s * hi) {
            return hi;
        }
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if self.sees(x, s * mid) {
                lo = mid
            } else {
                hi = mid
            }
        }
        lo
    }

    /// True when an edge `offset` to `side` is in view, with margin, all along x in
    /// `[start, start + length]`.
    fn edge_in_view(&self, start: Real, length: Real, side: EdgeSide, offset: Real) -> bool {
        const SAMPLES: usize = 8;
        (0..=SAMPLES).all(|i| {
            let x = start + length * i as Real / SAMPLES as Real;
            self.sees(x, side.sign() * (offset + EDGE_VIEW_MARGIN))
        })
    }

    /// Image rows between the plate-top points `x0` and `x1` ahead on the crawler's axis.
    pub fn rows(&self, x0: Real, x1: Real) -> Real {
        let v = |x: Real| {
            let p = self.camera.mount.to_optical(&Point3::new(x, 0.0, 0.0));
            self.camera.intrinsics.project(&p).map(|(_, v)| v)
        };
        match (v(x0), v(x1)) {
            (Some(a), Some(b)) => (a - b).abs(),
            _ => 0.0,
        }
    }

    /// How much of a raster from `start`, at most `length`, keeps an edge `offset` to `side`
    /// in view, m.
    fn seen_length(&self, start: Real, length: Real, side: EdgeSide, offset: Real) -> Real {
        const STEP: Real = 0.02;
        let mut l = 0.0;
        while l + STEP <= length + 1e-9 && self.edge_in_view(start, l + STEP, side, offset) {
            l += STEP;
        }
        l
    }

    /// Where a raster of up to `length` must start, no nearer than `nominal`, for an edge
    /// `offset` to `side` to stay in view along at least [`MIN_RASTER`] of it over at least
    /// the localizer's number of image rows; `None` when no start within range works.
    pub fn raster_start(
        &self,
        nominal: Real,
        length: Real,
        side: EdgeSide,
        offset: Real,
    ) -> Option<Real> {
        const STEP: Real = 0.005;
        let mut x = nominal;
        while x <= FAR {
            let seen = self.seen_length(x, length, side, offset);
            if seen >= MIN_RASTER.min(length) && self.rows(x, x + seen) >= self.min_rows {
                return Some(x);
            }
            // Once the raster's far end is out of range, moving further forward cannot help.
            if !self.sees(x + length, 0.0) && x > nominal + 1.0 {
                return None;
            }
            x += STEP;
        }
        None
    }

    /// The largest offset to `side` at which some raster start works, m.
    pub fn reach(&self, nominal: Real, length: Real, side: EdgeSide) -> Real {
        if self.raster_start(nominal, length, side, 0.0).is_none() {
            return 0.0;
        }
        let (mut lo, mut hi) = (0.0, FAR);
        for _ in 0..24 {
            let mid = 0.5 * (lo + hi);
            if self.raster_start(nominal, length, side, mid).is_some() {
                lo = mid
            } else {
                hi = mid
            }
        }
        lo
    }

    /// The nearest distance ahead at which an edge across the crawler's path is seen over the
    /// whole edge-ahead raster (y within ±0.1 m), m; `None` if never.
    pub fn nearest_ahead(&self) -> Option<Real> {
        let seen = |x: Real| {
            self.sees(x, AHEAD_HALF_WIDTH)
                && self.sees(x, -AHEAD_HALF_WIDTH)
                && self.sees(x + EDGE_VIEW_MARGIN, 0.0)
        };
        let mut x = 0.0;
        while x <= FAR && !seen(x) {
            x += 0.005;
        }
        (x <= FAR).then_some(x)
    }

    /// The furthest distance ahead at which such an edge is still seen, m (0 if never).
    pub fn furthest_ahead(&self) -> Real {
        let Some(near) = self.nearest_ahead() else {
            return 0.0;
        };
        let (mut lo, mut hi) = (near, FAR);
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            let seen = self.sees(mid, AHEAD_HALF_WIDTH) && self.sees(mid, -AHEAD_HALF_WIDTH);
            if seen { lo = mid } else { hi = mid }
        }
        lo
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use planner_sdk::{CameraMount, Intrinsics};

    fn camera() -> Camera {
        Camera {
            intrinsics: Intrinsics::D435_848X480,
            mount: CameraMount {
                position: Point3::new(0.05, 0.0, 0.30),
                yaw: 0.0,
                pitch: 30f64.to_radians(),
                roll: 0.0,
            },
            max_range: 2.0,
            edge_bleed: Default::default(),
        }
    }

    #[test]
    fn half_width_matches_the_pinhole_by_hand() {
        // At crawler x = 0.27 the ground point on the axis is 0.22 m ahead of and 0.30 m below
        // the camera: depth along the optical axis Z = 0.22·cos30° + 0.30·sin30° = 0.3405 m.
        // The image edge is at u = 0 (ppx = 424, fx = 426): |X| = 424/426·Z = 0.3389 m.
        let cam = camera();
        let v = View::new(&cam);
        let hw = v.half_width(0.27, EdgeSide::Right);
        assert!((hw - 0.3389).abs() < 2e-3, "{hw}");
        // On the left the D435's depth starts f·B/Z = 426·0.05/Z px in from the border: at
        // u = 21.3/Z the lateral reach is (424 − 21.3/Z)/426·Z = 424/426·Z − 0.05 m.
        let left = v.half_width(0.27, EdgeSide::Left);
        assert!((left - (hw - 0.05)).abs() < 2e-3, "{left}");
    }

    #[test]
    fn nearest_ground_ahead_is_below_the_lower_image_border() {
        // The lower border ray is 30° + atan(240/426) = 59.4° below horizontal: it meets the
        // plate 0.30/tan(59.4°) = 0.177 m ahead of the camera, x = 0.227 m; the edge-ahead
        // raster's ±0.1 m corners need a little more.
        let near = View::new(&camera()).nearest_ahead().unwrap();
        assert!(near > 0.227 && near < 0.26, "{near}");
    }

    #[test]
    fn reach_grows_when_the_raster_may_move_forward() {
        let cam = camera();
        let v = View::new(&cam);
        let at_table3 = v.half_width(0.27, EdgeSide::Right) - EDGE_VIEW_MARGIN;
        let reach = v.reach(0.27, 0.6, EdgeSide::Right);
        assert!(reach > at_table3 + 0.5, "reach {reach} vs {at_table3}");
        let start = v
            .raster_start(0.27, 0.6, EdgeSide::Right, reach * 0.5)
            .unwrap();
        assert!(start > 0.27);
        assert!(v.raster_start(0.27, 0.6, EdgeSide::Right, 0.2).unwrap() == 0.27);
    }
}
