//! A crawler pose in the plate plane.

use crate::math::{Isometry2, Point2, Real, Vector2};
use serde::{Deserialize, Serialize};

/// The crawler origin's position and heading in the plate frame (metres, radians CCW from +X).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose2 {
    /// Position along the plate's length, metres.
    pub x: Real,
    /// Position along the plate's width, metres.
    pub y: Real,
    /// Heading, radians counter-clockwise from the plate's +X axis.
    pub heading: Real,
}

impl Pose2 {
    /// A pose from its parts.
    pub fn new(x: Real, y: Real, heading: Real) -> Self {
        Pose2 { x, y, heading }
    }

    /// The position as a point.
    pub fn point(&self) -> Point2 {
        Point2::new(self.x, self.y)
    }

    /// The unit vector along the crawler's x axis (forward).
    pub fn forward(&self) -> Vector2 {
        Vector2::new(self.heading.cos(), self.heading.sin())
    }

    /// The pose as a rigid motion from the crawler frame to the plate frame.
    pub fn isometry(&self) -> Isometry2 {
        Isometry2::new(Vector2::new(self.x, self.y), self.heading)
    }

    /// Maps a point given in the crawler frame into the plate frame.
    pub fn to_plate(&self, local: Point2) -> Point2 {
        self.isometry() * local
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn local_left_point_maps_north_when_heading_east() {
        let p = Pose2::new(1.0, 0.5, 0.0);
        let q = p.to_plate(Point2::new(0.0, 0.2));
        assert!((q.x - 1.0).abs() < 1e-12 && (q.y - 0.7).abs() < 1e-12);
        let p = Pose2::new(1.0, 0.5, std::f64::consts::FRAC_PI_2);
        let q = p.to_plate(Point2::new(0.3, 0.0));
        assert!((q.x - 1.0).abs() < 1e-12 && (q.y - 0.8).abs() < 1e-12);
    }
}
