//! The mission engine for autonomous ultrasonic receipt inspection of steel plate.
//!
//! Data flows one way: a mission file ([`mission`]) is resolved and checked, its pattern is laid
//! out as scan lines and gauges ([`pattern`]), the lines become edge-following legs ([`legs`])
//! joined by transits ([`transit`]) in an order chosen on a graph ([`sequence`]), and the result
//! is a [`plan::Plan`] with its coverage ([`coverage`]), written for people and machines
//! ([`output`]). What the camera can see, and so how far from an edge the crawler can follow it,
//! is in [`view`]. Depth frames on disk ([`depth_png`]) and camera files ([`camera_file`]) are
//! read for `planner localize`.

pub mod camera_file;
pub mod coverage;
pub mod depth_png;
pub mod eval;
pub mod exec;
pub mod legs;
pub mod mission;
pub mod output;
pub mod pattern;
pub mod plan;
pub mod plugin_host;
pub mod replay;
pub mod results;
#[cfg(feature = "ros2")]
pub mod ros2;
pub mod sequence;
pub mod transit;
pub mod view;

pub use mission::{Mission, MissionError, load};
pub use plan::{Plan, plan};
