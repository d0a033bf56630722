//! The writers for people: the plan as a terminal table and an SVG plate map, and a run's
//! report (`report.html`) with its map, verdict and figures. The plan's JSON, which machines
//! read, is the plan crate's own (`planner_plan::json`).

pub mod rebuild;
pub mod record;
pub mod report;
pub mod svg;
pub mod table;
pub mod view;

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
