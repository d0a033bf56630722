//! Writers of a plan: a terminal table for people, JSON for machines, an SVG plate map.

pub mod json;
pub mod report;
pub mod svg;
pub mod table;

use planner_sdk::{Guidance, StopCondition};

/// "follows south (right) at 200 mm" / "odometry, 120 mm blind".
pub fn guidance_text(g: &Guidance) -> String {
    match g {
        Guidance::ParallelEdge {
            edge, side, offset, ..
        } => {
            format!("{edge} ({side}) {:.0}", offset * 1000.0)
        }
        Guidance::Odometry { dead_reckoned } => {
            format!("odometry {:.0} blind", dead_reckoned * 1000.0)
        }
    }
}

/// "east edge at 250" / "odometry 1200".
pub fn stop_text(s: &StopCondition) -> String {
    match s {
        StopCondition::EdgeAhead { edge, distance } => {
            format!("{edge} at {:.0}", distance * 1000.0)
        }
        StopCondition::Odometry { distance } => format!("odometry {:.0}", distance * 1000.0),
    }
}
