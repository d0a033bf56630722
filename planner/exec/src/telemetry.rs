//! What the executor tells the run's observers as it goes: the Foxglove recording, the ROS 2
//! bridge, anything else that watches a run. One trait, called at the same points of the loop
//! for every observer, so that they all see the same run; each decides what to keep.

use super::Stop;
use planner_plan::plan::PlannedLeg;
use planner_sdk::math::{Point3, Real};
use planner_sdk::{DriveStatus, EdgeEstimate, EncoderCounts, Intrinsics, Pose2, ScanSample};

/// Log levels, as Foxglove's `Log` and ROS's `rcl_interfaces/Log` number them (÷10 for ROS).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    /// Information.
    Info = 2,
    /// A warning.
    Warning = 3,
    /// An error (a stop).
    Error = 4,
}

/// What one control tick did: the one record of it, handed to the run's CSV files and to every
/// observer alike, so that all of them see the same tick.
pub struct Tick<'a> {
    /// Run time, s.
    pub t: Real,
    /// Leg number.
    pub leg: usize,
    /// The leg's kind in words (`scan`, `transit`, …).
    pub kind: &'static str,
    /// The fused pose in the plate frame.
    pub pose: Pose2,
    /// Fused distance to the followed edge, skew, distance to the edge ahead, m / rad.
    pub state: (Real, Real, Real),
    /// Whether the leg localizes (an estimate or a refusal is expected every frame).
    pub localizing: bool,
    /// The localizer's estimate this tick, if it gave one.
    pub measurement: Option<&'a EdgeEstimate>,
    /// Why it refused this tick's frame, if it did.
    pub refused: Option<&'a str>,
    /// Wheel commands, m/s.
    pub cmd: (Real, Real),
    /// The drive's state, asked only when an observer watches.
    pub drive: Option<&'a DriveStatus>,
    /// The truth, in simulation.
    pub truth: Option<Truth>,
}

/// The simulator's ground truth at a tick (never known on hardware).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Truth {
    /// The true pose in the plate frame.
    pub pose: Pose2,
    /// The true distance to the followed edge and skew, m / rad.
    pub edge: (Real, Real),
    /// The footprint's true least clearance to the plate's edges, m.
    pub clearance: Real,
}

/// Depth pixels as the bytes of a little-endian 16UC1 image, as both Foxglove and ROS carry it.
pub fn depth_bytes(data: &[u16]) -> Vec<u8> {
    data.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// Points as packed little-endian x, y, z float32, 12 bytes a point (the layout of Foxglove's
/// and ROS's point clouds, and the precision viewers use).
pub fn xyz_f32_bytes(pts: impl ExactSizeIterator<Item = [Real; 3]>) -> Vec<u8> {
    let mut data = Vec::with_capacity(12 * pts.len());
    for p in pts {
        for v in p {
            data.extend_from_slice(&(v as f32).to_le_bytes());
        }
    }
    data
}

/// The drive's state in words: `ready`, `stopped`, `fault: …`.
pub fn drive_text(s: &DriveStatus) -> String {
    match s {
        DriveStatus::Ready => "ready".into(),
        DriveStatus::Stopped => "stopped".into(),
        DriveStatus::Fault(f) => format!("fault: {f}"),
        _ => "unknown".into(),
    }
}

/// Where the mission is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Planned, drive not enabled, waiting for a start command.
    Waiting,
    /// Driving its legs.
    Running,
    /// Every leg driven.
    Completed,
    /// Ended early (the stop says why).
    Stopped,
}

impl Phase {
    /// The word used on the wire and in files.
    pub fn as_str(self) -> &'static str {
        match self {
            Phase::Waiting => "waiting",
            Phase::Running => "running",
            Phase::Completed => "completed",
            Phase::Stopped => "stopped",
        }
    }
}

/// The mission's state when it changes (start, each leg, the end).
pub struct MissionState<'a> {
    /// Where the mission is.
    pub phase: Phase,
    /// The mission's name.
    pub mission: &'a str,
    /// The leg being driven (or the last one).
    pub leg: Option<usize>,
    /// Legs done.
    pub legs_done: usize,
    /// Legs in the plan (grows when follow-up scans are inserted).
    pub legs_total: usize,
    /// Why it ended, once it has.
    pub stop: Option<&'a Stop>,
}

impl MissionState<'_> {
    /// As JSON, the form both the recording and the ROS 2 bridge publish.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "state": self.phase.as_str(),
            "mission": self.mission,
            "leg": self.leg,
            "legs_done": self.legs_done,
            "legs_total": self.legs_total,
            "stop_kind": self.stop.map(|s| s.kind),
            "stop_message": self.stop.map(|s| s.message.as_str()),
        })
    }
}

/// An observer of a run. Calls arrive from the control loop: they must be quick and must not
/// fail the run (an observer that cannot keep up drops, and says so when closed).
pub trait Telemetry {
    /// What it is, for messages (`run.mcap`, `ROS 2`).
    fn name(&self) -> String;
    /// One control tick: pose, fused state, commands, drive state.
    fn tick(&mut self, k: &Tick<'_>);
    /// Asked before each frame is taken: whether it wants that frame whole (to record or
    /// publish the image). When no observer does, the frame source may make only the pixels
    /// the localizer reads, and [`Telemetry::frame`] is not called for it.
    fn wants_frame(&mut self) -> bool {
        false
    }
    /// A depth frame handed to the localizer, whole, with its calibration: each frame some
    /// observer wanted.
    fn frame(&mut self, _t: Real, _data: &[u16], _k: &Intrinsics) {}
    /// The edge points the localizer's fit used (crawler frame, plate surface).
    fn edge_points(&mut self, _t: Real, _pts: &[Point3]) {}
    /// The encoder counts read at a tick.
    fn encoders(&mut self, _t: Real, _e: &EncoderCounts) {}
    /// The localizer's answer for a frame: an estimate, or the reason it refused.
    fn estimate(
        &mut self,
        _t: Real,
        _leg: usize,
        _e: Option<&EdgeEstimate>,
        _refused: Option<&str>,
    ) {
    }
    /// A spot thickness reading at a plate position, m.
    fn gauge(&mut self, _t: Real, _id: &str, _at: (Real, Real), _thickness: Real) {}
    /// A line-scan sample at a plate position, m.
    fn scan(&mut self, _t: Real, _line: usize, _at: (Real, Real), _s: &ScanSample) {}
    /// A leg starting.
    fn leg(&mut self, _t: Real, _leg: &PlannedLeg, _kind: &str) {}
    /// The mission's state changed.
    fn mission(&mut self, _t: Real, _s: &MissionState<'_>) {}
    /// A log line.
    fn log(&mut self, _t: Real, _level: Level, _text: &str) {}
    /// Samples it could not pass on because its readers could not keep up; the run's log says
    /// how many when it ends.
    fn dropped(&self) -> u64 {
        0
    }
    /// Finishes (writes indexes, stops servers). Called once, after the run.
    fn close(&mut self) -> std::io::Result<()>;
}
