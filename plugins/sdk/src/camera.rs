//! The camera model a frame source hands to a localizer: intrinsics, mount and depth frames.
//!
//! Optical frame (CONVENTIONS): x right, y down, z forward. A pixel (u, v) with depth Z
//! deprojects to ((u − ppx)/fx·Z, (v − ppy)/fy·Z, Z). The mount places the optical centre in the
//! crawler frame and orients it as R = Rz(yaw)·Ry(pitch)·Rx(roll) applied to a camera looking
//! straight ahead; pitch > 0 looks down.

use crate::math::{Matrix3, Point3, Real, Rotation3, Vector3};
use serde::{Deserialize, Serialize};

/// Pinhole intrinsics of the depth stream, in the shape the RealSense SDK reports them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Intrinsics {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Focal length along u, pixels.
    pub fx: Real,
    /// Focal length along v, pixels.
    pub fy: Real,
    /// Principal point u, pixels.
    pub ppx: Real,
    /// Principal point v, pixels.
    pub ppy: Real,
    /// Metres per depth unit.
    pub depth_scale: Real,
}

impl Intrinsics {
    /// The D435/D435i depth stream at 848×480, the product's default.
    pub const D435_848X480: Intrinsics = Intrinsics {
        width: 848,
        height: 480,
        fx: 426.0,
        fy: 426.0,
        ppx: 424.0,
        ppy: 240.0,
        depth_scale: 0.001,
    };

    /// Deprojects pixel (u, v) at depth `z` metres into the optical frame.
    pub fn deproject(&self, u: Real, v: Real, z: Real) -> Point3 {
        Point3::new(
            (u - self.ppx) / self.fx * z,
            (v - self.ppy) / self.fy * z,
            z,
        )
    }

    /// Projects a point of the optical frame to pixel coordinates, or `None` behind the camera.
    pub fn project(&self, p: &Point3) -> Option<(Real, Real)> {
        (p.z > 0.0).then(|| {
            (
                self.fx * p.x / p.z + self.ppx,
                self.fy * p.y / p.z + self.ppy,
            )
        })
    }

    /// True when (u, v) falls on the image (pixel centres at integers).
    pub fn contains(&self, u: Real, v: Real) -> bool {
        u >= -0.5 && v >= -0.5 && u <= self.width as Real - 0.5 && v <= self.height as Real - 0.5
    }
}

/// Where the camera sits on the crawler: optical centre in the crawler frame and its orientation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraMount {
    /// Optical centre in the crawler frame, metres.
    pub position: Point3,
    /// Yaw about crawler z, radians (positive turns the view left).
    pub yaw: Real,
    /// Pitch, radians (positive looks down).
    pub pitch: Real,
    /// Roll about the optical axis, radians.
    pub roll: Real,
}

impl CameraMount {
    /// The rotation that takes optical-frame vectors into the crawler frame.
    ///
    /// A camera looking straight ahead has optical z along crawler x, optical x along crawler −y
    /// and optical y along crawler −z; the mount's yaw, pitch and roll are then applied as
    /// Rz(yaw)·Ry(pitch)·Rx(roll) about the crawler axes.
    pub fn optical_to_crawler(&self) -> Rotation3 {
        let straight = Rotation3::from_matrix_unchecked(Matrix3::new(
            0.0, 0.0, 1.0, //
            -1.0, 0.0, 0.0, //
            0.0, -1.0, 0.0,
        ));
        let r = Rotation3::from_axis_angle(&Vector3::z_axis(), self.yaw)
            * Rotation3::from_axis_angle(&Vector3::y_axis(), self.pitch)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), self.roll);
        r * straight
    }

    /// Maps a point of the optical frame into the crawler frame.
    pub fn to_crawler(&self, p: &Point3) -> Point3 {
        self.position + self.optical_to_crawler() * p.coords
    }

    /// Maps a point of the crawler frame into the optical frame.
    pub fn to_optical(&self, p: &Point3) -> Point3 {
        Point3::from(self.optical_to_crawler().inverse() * (p - self.position))
    }
}

/// One depth image: Z16 values, 0 = no data, metres = value × `intrinsics.depth_scale`.
#[derive(Debug, Clone, Copy)]
pub struct DepthFrame<'a> {
    /// Row-major depth values, `width × height` of them.
    pub data: &'a [u16],
    /// The stream's intrinsics (from the device or the camera file).
    pub intrinsics: &'a Intrinsics,
    /// Capture time, seconds since the start of the run.
    pub time_s: Real,
}

/// The D435's stereo baseline, m.
pub const D435_BASELINE: Real = 0.050;
/// Subpixel disparity error of the D435 depth stream in ordinary light.
pub const D435_SUBPIXEL: Real = 0.08;

/// Depth noise (1 σ) of the D435 at depth `z` m with focal length `fx` px: Z²·subpixel/(f·b).
pub fn depth_sigma(z: Real, fx: Real) -> Real {
    z * z * D435_SUBPIXEL / (fx * D435_BASELINE)
}

/// Furthest depth at which a plate `thickness` m thick still stands out of the floor behind
/// it: where the depth noise (1 σ) reaches a third of the thickness. Not a single pixel's
/// test: the localizer finds the plate's end in each image row from the plate and floor levels
/// over a score of pixels either side (so each row's step is told apart well beyond it), and
/// the edge from a hundred rows; but beyond it the rows' steps wander by pixels, and that
/// shows in the skew. The localizer's raster and the edge ahead end there; the planner plans
/// with it.
pub fn plate_visible_to(thickness: Real, fx: Real) -> Real {
    (thickness / 3.0 * fx * D435_BASELINE / D435_SUBPIXEL).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mount(pitch_deg: Real) -> CameraMount {
        CameraMount {
            position: Point3::new(0.05, 0.0, 0.30),
            yaw: 0.0,
            pitch: pitch_deg.to_radians(),
            roll: 0.0,
        }
    }

    #[test]
    fn level_camera_looks_along_crawler_x() {
        let m = mount(0.0);
        let p = m.to_crawler(&Point3::new(0.0, 0.0, 1.0));
        assert!((p - Point3::new(1.05, 0.0, 0.30)).norm() < 1e-12);
        // Optical x is to the right: crawler −y.
        let p = m.to_crawler(&Point3::new(1.0, 0.0, 0.0));
        assert!((p - Point3::new(0.05, -1.0, 0.30)).norm() < 1e-12);
    }

    #[test]
    fn positive_pitch_looks_down() {
        let m = mount(30.0);
        let p = m.to_crawler(&Point3::new(0.0, 0.0, 1.0));
        assert!(p.z < 0.30);
        assert!((p.z - (0.30 - 0.5)).abs() < 1e-12);
        let back = m.to_optical(&p);
        assert!((back - Point3::new(0.0, 0.0, 1.0)).norm() < 1e-12);
    }

    #[test]
    fn deproject_then_project_round_trips() {
        let k = Intrinsics::D435_848X480;
        let p = k.deproject(100.0, 50.0, 1.2);
        let (u, v) = k.project(&p).unwrap();
        assert!((u - 100.0).abs() < 1e-9 && (v - 50.0).abs() < 1e-9);
    }
}
