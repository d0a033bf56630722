//! The one place that names the nalgebra types the project computes with.
//!
//! Every crate uses these aliases so that a change of scalar or of library is a change here.

/// The scalar of every geometric computation: metres and radians as `f64`.
pub type Real = f64;
/// A point in a 2-D frame (the plate plane or the crawler's x-y plane).
pub type Point2 = nalgebra::Point2<Real>;
/// A displacement in a 2-D frame.
pub type Vector2 = nalgebra::Vector2<Real>;
/// A point in a 3-D frame (crawler or camera).
pub type Point3 = nalgebra::Point3<Real>;
/// A displacement in a 3-D frame.
pub type Vector3 = nalgebra::Vector3<Real>;
/// A 3×3 matrix (rotations, covariances).
pub type Matrix3 = nalgebra::Matrix3<Real>;
/// 4×4 matrix (small least-squares systems).
pub type Matrix4 = nalgebra::Matrix4<Real>;
/// 4-vector.
pub type Vector4 = nalgebra::Vector4<Real>;
/// A rotation in 3-D.
pub type Rotation3 = nalgebra::Rotation3<Real>;
/// A rigid motion in the plane.
pub type Isometry2 = nalgebra::Isometry2<Real>;

/// Millimetres per metre, for the conversions at the file boundary.
pub const MM_PER_M: Real = 1000.0;

/// Converts millimetres (files, people) to metres (code).
pub fn mm(value_mm: Real) -> Real {
    value_mm / MM_PER_M
}

/// Converts metres (code) to millimetres (files, people).
pub fn to_mm(value_m: Real) -> Real {
    value_m * MM_PER_M
}
