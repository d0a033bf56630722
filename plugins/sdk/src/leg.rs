//! A leg of a mission as the engine hands it to the plugins: which edge to follow, at what
//! offset, from where to where, and what the probe does on it.

use crate::frames::{EdgeSide, PlateEdge, Travel};
use crate::math::Real;
use serde::{Deserialize, Serialize};

/// What a leg is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LegKind {
    /// A line scan: the probe records continuously along the leg.
    Scan,
    /// A leg driven only to reach spot-gauge points (probe off between them).
    Gauge,
    /// A move between scan legs; probe off.
    Transit,
}

/// How the crawler knows where it is across the leg.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "by", rename_all = "kebab-case")]
pub enum Guidance {
    /// Follow a parallel edge seen by the camera (the paper's method).
    ParallelEdge {
        /// The plate edge followed.
        edge: PlateEdge,
        /// The side of the crawler it is on.
        side: EdgeSide,
        /// Distance from the crawler origin to that edge, metres.
        offset: Real,
        /// Where the localizer should start its raster along crawler x, metres: far enough
        /// forward that the edge at this offset is in view over the whole raster.
        raster_start: Real,
    },
    /// No parallel edge is within reach: hold the heading and dead-reckon the cross-track
    /// position from the leg's start, checking the heading against the edge ahead once in view.
    Odometry {
        /// Length driven before the edge ahead comes into view, metres.
        dead_reckoned: Real,
    },
}

/// How the end of a leg is detected.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "by", rename_all = "kebab-case")]
pub enum StopCondition {
    /// Stop when the measured distance to the edge ahead falls to `distance` metres.
    EdgeAhead {
        /// The edge ahead.
        edge: PlateEdge,
        /// Distance from the crawler origin to that edge at the stop, metres.
        distance: Real,
    },
    /// Stop after `distance` metres of odometry (the edge ahead is out of the camera's range).
    Odometry {
        /// Distance to drive, metres.
        distance: Real,
    },
}

/// One leg of a plan, in plate-frame metres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LegDescription {
    /// Position in the driven sequence, from 1.
    pub number: usize,
    /// What the leg is for.
    pub kind: LegKind,
    /// Direction of travel.
    pub travel: Travel,
    /// How the crawler localizes across the leg.
    pub guidance: Guidance,
    /// How the leg ends.
    pub stop: StopCondition,
    /// Along-track start of the crawler origin (plate X for east/west travel, Y otherwise), m.
    pub start: Real,
    /// Along-track end of the crawler origin, metres.
    pub end: Real,
    /// Cross-track position of the crawler origin (plate Y for east/west travel, X otherwise), m.
    pub cross: Real,
    /// Whether the probe records along the leg.
    pub probe_on: bool,
    /// Along-track positions of the crawler origin at which to stop for a spot gauge, metres.
    pub gauge_stops: Vec<Real>,
}

impl LegDescription {
    /// Length of the leg, metres.
    pub fn length(&self) -> Real {
        (self.end - self.start).abs()
    }
}
