//! What a localizer reports for one frame: an edge estimate, or a refusal with its reason.

use crate::frames::EdgeSide;
use crate::math::Real;
use serde::{Deserialize, Serialize};

/// Figures that say how far an estimate can be trusted.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct EstimateQuality {
    /// Number of edge points the line was fitted to.
    pub edge_points: u32,
    /// RMS distance of the edge points from the fitted line, metres.
    pub line_residual: Real,
    /// RMS distance of the plate points from the fitted plane, metres.
    pub plane_residual: Real,
    /// Fraction of pixels with no depth in the region of interest, 0..1.
    pub missing_fraction: Real,
    /// Standard error of the distance to the followed edge, m (0: the localizer does not say).
    #[serde(default)]
    pub parallel_sigma: Real,
    /// Standard error of the skew, radians (0: the localizer does not say).
    #[serde(default)]
    pub skew_sigma: Real,
}

/// The crawler's pose relative to the edges it can see (CONVENTIONS, "Quantities").
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EdgeEstimate {
    /// Which side of the crawler the followed edge is on.
    pub edge_side: EdgeSide,
    /// Shortest distance from the crawler origin to the followed edge, metres.
    pub parallel_distance: Real,
    /// Heading relative to the followed edge, radians, counter-clockwise positive.
    pub skew: Real,
    /// Shortest distance from the crawler origin to the edge ahead, metres, when in view.
    pub perpendicular_distance: Option<Real>,
    /// How far to trust the numbers above.
    pub quality: EstimateQuality,
}

/// Why a localizer will not vouch for a frame. Refusing is always better than a wrong number.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Refusal {
    /// A short, specific reason, e.g. "too few edge points (12 < 40)".
    pub reason: String,
    /// The figures measured before refusing, where there are any.
    pub quality: Option<EstimateQuality>,
}

/// The result of localizing one frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Localization {
    /// An estimate the localizer vouches for.
    Estimate(EdgeEstimate),
    /// A refusal with its reason.
    Refused(Refusal),
}
