//! The executor: runs a plan leg by leg in closed loop. Per tick: read the encoders, predict,
//! get a frame, localize, fuse, check safety, steer with the target system, command the drive,
//! trigger the probe, and record. The same loop runs the simulator's back ends and hardware;
//! only the clock differs.
//!
//! Any stop (clearance, lost localization, a drive or plugin fault, the watchdog, an e-stop)
//! halts the crawler, ends the mission with its reason, and keeps everything recorded so far.
//! Every back end that talks to hardware or comes from a library runs on a thread of its own
//! and is called with a deadline (the built-in ones that are computation only run on the
//! loop's thread), and a supervisor thread beside the loop stops the drive if the loop itself
//! falls silent, so no single call can keep the crawler driving.

pub mod backends;
pub mod clock;
pub mod control;
pub mod depth_png;
pub mod eval;
pub mod fusion;
pub mod guard;
pub mod isolate;
pub mod records;
pub mod registry;
pub mod resume;
pub mod stats;
pub mod supervisor;
pub mod telemetry;
mod truth;

use backends::Backends;
use clock::Clock;
use control::TargetSystem;
use fusion::{EdgeState, Fusion, Noise};
use guard::{BlindDistance, Outline, TickTimer};
use isolate::CallError;
use planner_plan::legs::{direction, side_edges};
use planner_plan::plan::{Plan, PlannedLeg};
use planner_records::Fixed;
use planner_records::journal::Event;
use planner_records::rows::{GaugeRow, ScanRow};
use planner_sdk::math::{Point2, Real, Vector3};
use planner_sdk::{
    CameraMount, DepthFrame, EdgeEstimate, EdgeSide, EstimateQuality, Guidance, Intrinsics,
    LegKind, Localization, LocalizationContext, PluginError, Pose2, StopCondition, Travel,
    WheelSpeeds,
};
use records::Recorder;
use serde::Serialize;
use stats::Figures;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};
use supervisor::Supervisor;
use telemetry::{Level, MissionState, Phase, Tick, Truth};

/// Deadline of the lifecycle calls (a camera's pipeline start, a CAN bring-up with its boot-up
/// waits), on the wall clock.
const LIFECYCLE_DEADLINE: Duration = Duration::from_secs(30);
/// In simulation a call or a tick is held only by a stuck back end or a stalled machine, never
/// by the run's own pace: it is given this long on the wall clock (or ten watchdogs) before the
/// run is stopped, so that a loaded machine does not change a seeded run.
const SIMULATED_STALL: Duration = Duration::from_secs(5);
/// A run whose edge-following legs refused more than this share of their frames (outside the
/// expected blind stretch before an edge ahead) did not follow the edges it was planned to.
const MOST_FRAMES_REFUSED: Real = 0.5;

/// Past this distance beyond its raster start the edge ahead leaves too little plate for the
/// parallel-edge raster (180 mm of raster plus 20 mm short of the edge: nearer, a left edge's
/// rows fall towards the image's left band and a thick plate's corner hides the floor), m.
const BLIND_MARGIN: Real = 0.2;
/// Image rows, per edge point the localizer needs, a raster shortened before the edge ahead
/// must keep to be expected to answer (each row gives at most one point, and some rows none).
const BLIND_ROWS: Real = 1.5;

/// Where, before the edge ahead, the parallel-edge raster from `raster_start` no longer keeps
/// enough image rows to answer: distance to the edge ahead, m. Near the crawler the rows crowd
/// and [`BLIND_MARGIN`] holds; a far raster's rows are sparse, and it needs most of its length.
fn blind_from(plan: &Plan, raster_start: Real) -> Real {
    let m = &plan.mission;
    let view = planner_plan::view::View::new(&m.crawler.camera);
    let need = BLIND_ROWS * m.localization.min_edge_points() as Real;
    let length = m.localization.raster_length;
    let mut kept = BLIND_MARGIN - 0.02;
    while kept < length && view.rows(raster_start, raster_start + kept) < need {
        kept += 0.01;
    }
    raster_start + 0.02 + kept
}

/// Frames a resumption waits, standing, for the fix that shows where the crawler is.
const RELOCALIZE_FRAMES: usize = 20;

/// Why a run ended: its kind, as `summary.json` and the log write it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopKind {
    /// Every leg driven.
    Completed,
    /// The crawler's outline came within the minimum clearance of an edge.
    Clearance,
    /// Too many frames refused in a row, or too far driven blind.
    LocalizationLost,
    /// Every leg driven, but mostly without sight of the edges.
    LocalizationDegraded,
    /// The drive reported a fault.
    DriveFault,
    /// Another back end reported a fault or panicked.
    PluginFault,
    /// A tick or a back-end call overran its deadline, or the loop fell silent.
    Watchdog,
    /// An e-stop (Ctrl-C, a signal, a command).
    EStop,
    /// A controlled stop asked for from outside.
    StopCommand,
    /// A leg or pivot took far longer than planned.
    LegOverrun,
    /// The run's records could not be written.
    RecordError,
    /// Resuming, the crawler's re-localization disagreed with where the journal left it.
    NotWherePlaced,
}

impl StopKind {
    /// The kind's name.
    pub fn as_str(self) -> &'static str {
        match self {
            StopKind::Completed => "completed",
            StopKind::Clearance => "clearance",
            StopKind::LocalizationLost => "localization-lost",
            StopKind::LocalizationDegraded => "localization-degraded",
            StopKind::DriveFault => "drive-fault",
            StopKind::PluginFault => "plugin-fault",
            StopKind::Watchdog => "watchdog",
            StopKind::EStop => "e-stop",
            StopKind::StopCommand => "stop-command",
            StopKind::LegOverrun => "leg-overrun",
            StopKind::RecordError => "record-error",
            StopKind::NotWherePlaced => "not-where-placed",
        }
    }
}

impl std::fmt::Display for StopKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl Serialize for StopKind {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

impl PartialEq<&str> for StopKind {
    fn eq(&self, other: &&str) -> bool {
        self.as_str() == *other
    }
}

/// Why the run ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stop {
    /// What kind of stop.
    pub kind: StopKind,
    /// What happened, for people.
    pub message: String,
    /// The leg it happened on.
    pub leg: Option<usize>,
    /// Run time, s.
    pub time_s: Real,
    /// The part it came from, when it came from one.
    pub part: Option<Part>,
}

/// The parts of the crawler a stop can come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Part {
    /// The depth camera (or its recording).
    FrameSource,
    /// The localizer.
    Localizer,
    /// The drive.
    Drive,
    /// The NDE probe.
    Probe,
}

impl Part {
    /// The part in words.
    pub fn as_str(self) -> &'static str {
        match self {
            Part::FrameSource => "frame source",
            Part::Localizer => "localizer",
            Part::Drive => "drive",
            Part::Probe => "probe",
        }
    }

    /// The part as `summary.json` and the journal write it (`frame-source`): its serde name.
    pub fn key(self) -> &'static str {
        match self {
            Part::FrameSource => "frame-source",
            Part::Localizer => "localizer",
            Part::Drive => "drive",
            Part::Probe => "probe",
        }
    }
}

/// One spot gauge taken.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GaugeTaken {
    /// Gauge id in the layout.
    pub gauge: usize,
    /// Estimated plate position of the probe, m.
    pub at: Point2,
    /// Thickness read, m.
    pub thickness: Real,
    /// Run time, s.
    pub time_s: Real,
    /// Leg number.
    pub leg: usize,
    /// True probe position, m (simulation).
    pub true_at: Option<Point2>,
}

/// One line-scan indication.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IndicationSeen {
    /// Estimated plate position of the probe, m.
    pub at: Point2,
    /// Depth, m.
    pub depth: Real,
    /// Amplitude, 0..1.
    pub amplitude: Real,
    /// Back-wall amplitude, 0..1.
    pub back_wall: Real,
    /// Leg.
    pub leg: usize,
    /// Run time, s.
    pub time_s: Real,
}

/// Errors against ground truth (simulation), like the paper's Section IV.B.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TruthFigures {
    /// True distance to the followed edge minus the leg's target offset, mm.
    pub cross_track_error_mm: Figures,
    /// Estimated minus true distance to the followed edge, mm.
    pub edge_estimate_error_mm: Figures,
    /// Estimated minus true skew, degrees.
    pub skew_error_deg: Figures,
    /// Least true footprint-to-edge distance over the run, mm (negative: off the plate).
    pub min_clearance_mm: Real,
}

/// What a run did.
#[derive(Debug, Clone, Serialize)]
pub struct RunResult {
    /// Why it ended.
    pub stop: Stop,
    /// Legs completed.
    pub legs_done: usize,
    /// Legs in the plan.
    pub legs_total: usize,
    /// Scan legs completed.
    pub scan_legs_done: usize,
    /// Simulated (or wall) run time, s.
    pub run_time_s: Real,
    /// Wall-clock time the run took, s.
    pub wall_time_s: Real,
    /// Time spent waiting for the start command before it (not in the two above), s.
    pub waited_s: Real,
    /// Frames localized.
    pub frames: usize,
    /// Of which refused.
    pub refused_frames: usize,
    /// Gauges taken.
    pub gauges: Vec<GaugeTaken>,
    /// Indications seen.
    pub indications: Vec<IndicationSeen>,
    /// Estimated path of the crawler origin, m (one point per tick).
    pub path: Vec<Point2>,
    /// True path, m (simulation).
    pub true_path: Vec<Point2>,
    /// Where frames were refused, m (estimated).
    pub refused_at: Vec<Point2>,
    /// Ground-truth figures (simulation).
    pub truth: Option<TruthFigures>,
    /// Follow-up legs inserted during the run around indications.
    pub follow_up_legs: Vec<PlannedLeg>,
    /// Of which driven.
    pub follow_up_done: usize,
}

/// Progress reported every tick.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    /// Current leg number.
    pub leg: usize,
    /// Legs in the plan.
    pub legs: usize,
    /// Distance driven so far, m.
    pub driven: Real,
    /// Planned time left, s of mission time.
    pub time_left: Real,
    /// Mission time since the run started, s.
    pub elapsed: Real,
}

/// What the supervisor calls when the loop stays silent after the drive was stopped.
pub type OnStall = Arc<dyn Fn(&str) + Send + Sync>;

/// Options of a run, and the switches others (Ctrl-C, a signal, a ROS 2 command) turn while it
/// goes.
#[derive(Clone, Default)]
pub struct RunOptions {
    /// Set from outside to e-stop the run: the supervisor quick-stops the drive at once, the
    /// loop ends the run at its next tick.
    pub estop: Arc<AtomicBool>,
    /// Why the e-stop was asked for (a signal's name), when someone says.
    pub estop_cause: Arc<OnceLock<String>>,
    /// Called by the supervisor when the loop stayed silent after the drive was stopped (the
    /// command line ends the process).
    pub on_stall: Option<OnStall>,
    /// Set from outside to end the run with a controlled stop at the next tick.
    pub stop: Arc<AtomicBool>,
    /// When given, the run waits with the drive disabled until this is set (or a stop).
    pub start: Option<Arc<AtomicBool>>,
    /// What the run writes a second of mission time (its files and recording), bytes: each
    /// leg warns once when the disk has less free than the rest of the mission needs (0: no
    /// check).
    pub bytes_per_s: Real,
    /// Go on with a run an earlier session left unfinished, from the start of the leg it was
    /// in (`planner resume`).
    pub resume: Option<ResumeFrom>,
}

/// Where a resumed run goes on from: the legs as the run had queued them (follow-ups and
/// re-planning included), the one to drive first, and what was done before it.
#[derive(Debug, Clone)]
pub struct ResumeFrom {
    /// The legs as queued when the run was interrupted.
    pub queue: Vec<PlannedLeg>,
    /// Index in `queue` of the leg to drive first: the interrupted one, from its start.
    pub next: usize,
    /// The estimated pose where that leg starts (where the crawler is placed), plate frame.
    pub pose: Pose2,
    /// Legs, scan legs and follow-up legs done before it.
    pub done: (usize, usize, usize),
    /// Lines scanned before it (indices into the layout's lines).
    pub lines: Vec<usize>,
    /// Planned gauges taken before it (indices into the layout's gauges).
    pub gauges: Vec<usize>,
    /// How far the first fix may be from `pose` and still be where the crawler was placed:
    /// distance to the followed edge, m, and skew, radians.
    pub agree: (Real, Real),
}

impl std::fmt::Debug for RunOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunOptions")
            .field("estop", &self.estop)
            .field("estop_cause", &self.estop_cause.get())
            .field("stop", &self.stop)
            .field("start", &self.start)
            .finish_non_exhaustive()
    }
}

/// What a back-end call gave back instead of its answer.
enum Failed {
    /// The back end said no.
    Plugin(PluginError),
    /// It gave no answer (stuck, abandoned, panicked).
    Call(CallError),
}

impl std::fmt::Display for Failed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failed::Plugin(e) => e.fmt(f),
            Failed::Call(e) => e.fmt(f),
        }
    }
}

fn answered<R>(r: Result<Result<R, PluginError>, CallError>) -> Result<R, Failed> {
    match r {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(Failed::Plugin(e)),
        Err(e) => Err(Failed::Call(e)),
    }
}

/// The edge-relative frame of one leg.
#[derive(Debug, Clone, Copy)]
struct LegFrame {
    travel: Travel,
    along_extent: Real,
    across_extent: Real,
    /// The state's edge lies at cross = 0.
    edge_low: bool,
    /// Side of the crawler that edge is on.
    side: EdgeSide,
    /// Target distance to it, m.
    target: Real,
    /// Localize against it (with this raster start), or dead-reckon.
    localize: Option<Real>,
    /// Distance to the edge ahead within which refusals are expected ([`blind_from`]), m.
    blind_from: Real,
}

fn wrap(a: Real) -> Real {
    let mut a = a;
    while a > std::f64::consts::PI {
        a -= std::f64::consts::TAU;
    }
    while a <= -std::f64::consts::PI {
        a += std::f64::consts::TAU;
    }
    a
}

impl LegFrame {
    fn new(plan: &Plan, leg: &PlannedLeg) -> LegFrame {
        let p = &plan.mission.plate;
        let t = leg.travel;
        let (lo, _) = side_edges(t);
        let (along_extent, across_extent) = (p.extent_along(t), p.extent_across(t));
        let cross = planner_plan::transit::cross(t, leg.from);
        match leg.guidance {
            Guidance::ParallelEdge {
                edge,
                side,
                offset,
                raster_start,
            } => LegFrame {
                travel: t,
                along_extent,
                across_extent,
                edge_low: edge == lo,
                side,
                target: offset,
                localize: Some(raster_start),
                blind_from: blind_from(plan, raster_start),
            },
            Guidance::Odometry { .. } => LegFrame {
                travel: t,
                along_extent,
                across_extent,
                edge_low: true,
                side: t.side_of(lo).unwrap_or(EdgeSide::Right),
                target: cross,
                localize: None,
                blind_from: 0.0,
            },
        }
    }

    fn state_of(&self, pose: &Pose2) -> EdgeState {
        let (along, cross) = if self.travel.along_x() {
            (pose.x, pose.y)
        } else {
            (pose.y, pose.x)
        };
        EdgeState {
            e: if self.edge_low {
                cross
            } else {
                self.across_extent - cross
            },
            psi: wrap(pose.heading - self.travel.heading()),
            s: if direction(self.travel) > 0.0 {
                self.along_extent - along
            } else {
                along
            },
        }
    }

    fn pose_of(&self, x: &EdgeState) -> Pose2 {
        let cross = if self.edge_low {
            x.e
        } else {
            self.across_extent - x.e
        };
        let along = if direction(self.travel) > 0.0 {
            self.along_extent - x.s
        } else {
            x.s
        };
        let (px, py) = if self.travel.along_x() {
            (along, cross)
        } else {
            (cross, along)
        };
        Pose2::new(px, py, self.travel.heading() + x.psi)
    }
}

/// A leg's localization context, owned, to go to the localizer's thread.
#[derive(Clone, Copy)]
struct Context {
    mount: CameraMount,
    thickness: Real,
    side: EdgeSide,
    raster_start: Real,
    previous: EdgeEstimate,
}

impl Context {
    fn get(&self) -> LocalizationContext<'_> {
        LocalizationContext {
            mount: &self.mount,
            plate_thickness: self.thickness,
            edge_side: self.side,
            raster_start: Some(self.raster_start),
            previous: Some(&self.previous),
        }
    }
}

struct Runner<'a> {
    plan: &'a Plan,
    b: &'a mut Backends,
    rec: &'a mut Recorder,
    clock: &'a mut dyn Clock,
    opts: &'a RunOptions,
    progress: &'a mut dyn FnMut(&Progress),
    sup: Supervisor,
    t: Real,
    dt: Real,
    enc: planner_sdk::EncoderCounts,
    pose: Pose2,
    driven: Real,
    frames: usize,
    frames_in_part: usize,
    /// The last frame's pixels, handed to the source to fill and to the localizer to read, and
    /// back: a run allocates its frame once.
    frame: Vec<u16>,
    /// The last frame's intrinsics: what the localizer's regions for the next are made for.
    intrinsics: Option<Intrinsics>,
    refused_frames: usize,
    /// Frames on edge-following legs outside the blind stretch before an edge ahead, and of
    /// those the refused.
    sighted: (usize, usize),
    blind: BlindDistance,
    /// The probe is recording a line scan (between its start_scan and stop_scan), and the
    /// `scans.csv` row its segment began at.
    scan_open: bool,
    scan_first_row: u64,
    /// The disk's free space was found short (warned once).
    disk_warned: bool,
    timer: TickTimer,
    outline: Outline,
    result_gauges: Vec<GaugeTaken>,
    indications: Vec<IndicationSeen>,
    path: Vec<Point2>,
    refused_at: Vec<Point2>,
    /// Ground truth, in simulation only.
    truth: Option<truth::TruthSink>,
    wall_start: Instant,
    /// Run time of the start command (0 when the run did not wait for one).
    started: Real,
    time_left: Real,
    /// Where indications were found on planned scan legs, for follow-up scans.
    follow_up_at: Vec<planner_plan::plan::Flagged>,
    /// The follow-up legs inserted.
    follow_up_legs: Vec<PlannedLeg>,
}

type Halt = Stop;

/// How long a back-end call or a tick may take: the watchdog on the wall clock; in simulation,
/// a stall (see [`SIMULATED_STALL`]).
/// What the sense phase found at a tick.
struct Sensed {
    /// The localizer's estimate, if it gave one.
    meas: Option<EdgeEstimate>,
    /// Why it refused the frame, if it did.
    refused: Option<String>,
    /// The fused state after the fix.
    x: EdgeState,
}

/// Frames refused in a row on a leg, and the last reason given.
#[derive(Default)]
struct Refusals {
    run: u32,
    last: String,
}

fn call_deadline(wall: bool, watchdog: Real) -> Duration {
    let w = Duration::from_secs_f64(watchdog);
    if wall { w } else { SIMULATED_STALL.max(10 * w) }
}

impl Runner<'_> {
    /// A stop for cause: the drive quick-stops.
    fn halt(&mut self, kind: StopKind, message: String, leg: Option<usize>) -> Halt {
        self.halt_in(kind, message, leg, None)
    }

    /// The deadline of one back-end call.
    fn within(&self) -> Duration {
        call_deadline(self.clock.is_wall(), self.plan.mission.safety.watchdog)
    }

    /// A stop for cause in one part of the crawler: the drive quick-stops.
    fn halt_in(
        &mut self,
        kind: StopKind,
        message: String,
        leg: Option<usize>,
        part: Option<Part>,
    ) -> Halt {
        let stopped = self.b.drive.call("estop", self.within(), |d| d.estop());
        let message = match stopped {
            Err(e @ (CallError::Stuck { .. } | CallError::Abandoned { .. })) => format!(
                "{message}; the drive could not be told to stop ({e}): only its own command timeout stops it"
            ),
            _ => message,
        };
        self.stopped(kind, message, leg, part)
    }

    fn part_name(&self, part: Part) -> &str {
        match part {
            Part::FrameSource => self.b.source.name(),
            Part::Localizer => self.b.localizer.name(),
            Part::Drive => self.b.drive.name(),
            Part::Probe => self.b.probe.name(),
        }
    }

    /// A stop for a back end that returned an error, named in the message: a drive fault for
    /// the drive, a plugin fault for the others.
    fn fault(&mut self, part: Part, e: &dyn std::fmt::Display, leg: Option<usize>) -> Halt {
        let kind = match part {
            Part::Drive => StopKind::DriveFault,
            _ => StopKind::PluginFault,
        };
        let message = format!("{}: {e}", self.part_name(part));
        self.halt_in(kind, message, leg, Some(part))
    }

    /// A stop for a back-end call that failed: its error, or no answer in time (a watchdog
    /// stop naming the call; the back end is abandoned).
    fn failed(&mut self, part: Part, f: Failed, leg: Option<usize>) -> Halt {
        match f {
            Failed::Plugin(e) => self.fault(part, &e, leg),
            Failed::Call(e @ CallError::Panicked { .. }) => self.fault(part, &e, leg),
            Failed::Call(CallError::Interrupted { .. }) => self.estopped(leg),
            Failed::Call(e) => {
                let message = format!("{} {}: {e}", part.as_str(), self.part_name(part));
                self.halt_in(StopKind::Watchdog, message, leg, Some(part))
            }
        }
    }

    /// A stop asked for from outside: the drive brakes on its ramps rather than quick-stopping.
    fn controlled_stop(&mut self, leg: Option<usize>) -> Halt {
        let _ = self.b.drive.call("stop", self.within(), |d| d.stop());
        self.stopped(
            StopKind::StopCommand,
            "stop command received".into(),
            leg,
            None,
        )
    }

    /// An e-stop from outside (the supervisor has already quick-stopped the drive).
    fn estopped(&mut self, leg: Option<usize>) -> Halt {
        let why = self
            .opts
            .estop_cause
            .get()
            .cloned()
            .unwrap_or_else(|| "e-stop pressed".into());
        self.halt(StopKind::EStop, why, leg)
    }

    /// Logs a stop and says why the run ended.
    fn stopped(
        &mut self,
        kind: StopKind,
        message: String,
        leg: Option<usize>,
        part: Option<Part>,
    ) -> Halt {
        // On the wall clock the stop is stamped when it happened (a stuck call's deadline
        // after its tick), not at the tick it interrupted.
        if self.clock.is_wall() {
            self.t = self.t.max(self.clock.now());
        }
        let _ = self.rec.log(
            self.t,
            Level::Error,
            &format!(
                "STOP ({kind}) on leg {}: {message}",
                leg.map_or("-".into(), |l| l.to_string())
            ),
        );
        Stop {
            kind,
            message,
            leg,
            time_s: self.t,
            part,
        }
    }

    /// Tells the observers where the mission is.
    fn state(
        &mut self,
        phase: Phase,
        leg: Option<usize>,
        done: usize,
        total: usize,
        stop: Option<&Stop>,
    ) {
        let s = MissionState {
            phase,
            mission: &self.plan.mission.name,
            leg,
            legs_done: done,
            legs_total: total,
            stop,
        };
        let t = self.t;
        self.rec.notify(|o| o.mission(t, &s));
    }

    /// Waits, drive disabled, for the start switch (or a stop) when the run was told to.
    fn wait_for_start(&mut self) -> Result<(), Halt> {
        let Some(start) = self.opts.start.clone() else {
            return Ok(());
        };
        self.state(Phase::Waiting, None, 0, self.plan.legs.len(), None);
        let _ = self
            .rec
            .log(self.t, Level::Info, "waiting for a start command");
        // On the wall clock whatever the run's clock: nothing moves while waiting.
        while !start.load(Ordering::Relaxed) {
            if self.opts.estop.load(Ordering::Relaxed) {
                return Err(self.estopped(None));
            }
            if self.opts.stop.load(Ordering::Relaxed) {
                return Err(self.controlled_stop(None));
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        // The run goes on from now: on the wall clock, ticks are paced from the start command,
        // not from when the planner began waiting.
        self.t = self.clock.now();
        self.started = self.t;
        self.wall_start = Instant::now();
        let _ = self.rec.log(self.t, Level::Info, "start command received");
        Ok(())
    }

    /// Advances one tick: the watchdog, the clock, the e-stop, the encoders. Returns the wheel
    /// displacements.
    fn tick(&mut self, leg: usize) -> Result<(Real, Real), Halt> {
        let watchdog = self.plan.mission.safety.watchdog;
        // On the wall clock a tick's work must fit the watchdog; simulated ticks take no run
        // time, so a busy machine cannot change a seeded run.
        if let Some(work) = self.timer.work()
            && self.clock.is_wall()
            && work.as_secs_f64() > watchdog
        {
            return Err(self.halt(
                StopKind::Watchdog,
                format!(
                    "control loop took {:.0} ms (limit {:.0} ms)",
                    work.as_secs_f64() * 1e3,
                    watchdog * 1e3
                ),
                Some(leg),
            ));
        }
        if let Some(why) = self.sup.tripped() {
            return Err(self.halt(StopKind::Watchdog, why, Some(leg)));
        }
        self.t += self.dt;
        self.clock.wait_until(self.t);
        self.sup.beat();
        self.timer.wake();
        if self.opts.estop.load(Ordering::Relaxed) {
            return Err(self.estopped(Some(leg)));
        }
        if self.opts.stop.load(Ordering::Relaxed) {
            return Err(self.controlled_stop(Some(leg)));
        }
        let got = self
            .b
            .drive
            .call("encoders", self.within(), |d| d.encoders());
        let enc = answered(got).map_err(|f| self.failed(Part::Drive, f, Some(leg)))?;
        let t = self.t;
        self.rec.notify(|o| o.encoders(t, &enc));
        let m = &self.plan.mission.crawler;
        let per_count = std::f64::consts::TAU * m.wheel_radius / m.encoder_counts_per_rev as Real;
        let dl = (enc.left - self.enc.left) as Real * per_count;
        let dr = (enc.right - self.enc.right) as Real * per_count;
        self.enc = enc;
        Ok((dl, dr))
    }

    fn command(&mut self, w: WheelSpeeds, leg: usize) -> Result<(), Halt> {
        let dt = self.dt;
        let got = self
            .b
            .drive
            .call("command", self.within(), move |d| d.command(w, dt));
        answered(got).map_err(|f| self.failed(Part::Drive, f, Some(leg)))
    }

    fn probe_point(&self, pose: &Pose2) -> Point2 {
        let p = &self.plan.mission.probe;
        pose.to_plate(Point2::new(p.x, p.y))
    }

    /// The least clearance of the outline from the plate's edges at the estimated pose, or
    /// over a pivot by `turn` from it, at the worst heading the estimate's uncertainty allows.
    /// The position is taken as estimated: the plan's ring and stop distances already hold
    /// the clearance with the localizer's accuracy, and a fresh leg's filter starts from a
    /// nominal σ that says nothing of the crawler.
    fn clearance(&self, fusion: &Fusion, turn: Real) -> guard::Clearance {
        let p = &self.plan.mission.plate;
        guard::pivot_clearance(
            &self.outline,
            &self.pose,
            turn,
            (p.length, p.width),
            (0.0, 0.0),
            fusion.sigma().y,
        )
    }

    /// Pivots in place by `angle` radians (CCW positive), measured on the encoders.
    fn pivot(&mut self, angle: Real, leg: usize) -> Result<(), Halt> {
        let m = &self.plan.mission;
        let track = m.crawler.track_width;
        let v = m.control.set_speed.min(m.crawler.max_speed);
        let sign = angle.signum();
        let mut turned = 0.0;
        let half_step = v * self.dt / track;
        let limit = self.t + 4.0 * angle.abs() * track / (2.0 * v) + 10.0;
        while sign * turned < angle.abs() - half_step {
            let (dl, dr) = self.tick(leg)?;
            turned += (dr - dl) / track;
            self.command(
                WheelSpeeds {
                    left: -sign * v,
                    right: sign * v,
                },
                leg,
            )?;
            if self.t > limit {
                return Err(self.halt(
                    StopKind::LegOverrun,
                    format!("pivot of {:.0}° did not complete", angle.to_degrees()),
                    Some(leg),
                ));
            }
        }
        self.pose.heading += turned;
        Ok(())
    }

    fn localize(
        &mut self,
        lf: &LegFrame,
        fusion: &mut Fusion,
        leg: usize,
    ) -> Result<(Option<EdgeEstimate>, Option<String>), Halt> {
        let Some(raster_start) = lf.localize else {
            return Ok((None, None));
        };
        let m = &self.plan.mission;
        let x = fusion.state();
        let previous = EdgeEstimate {
            edge_side: lf.side,
            parallel_distance: x.e,
            skew: x.psi,
            perpendicular_distance: (x.s < self.plan.geometry.furthest_ahead).then_some(x.s),
            quality: EstimateQuality::default(),
        };
        let (t, within) = (self.t, self.within());
        let context = Context {
            mount: m.crawler.camera.mount,
            thickness: m.plate.thickness,
            side: lf.side,
            raster_start,
            previous,
        };
        // Unless an observer wants the image, the source need make only what the localizer
        // reads (the simulator then renders only that). Every observer is asked every frame:
        // the recording counts them so.
        let whole = self.rec.wants_frame();
        let regions = match self.intrinsics {
            Some(k) if !whole => {
                let got = self.b.localizer.call("regions", within, move |l| {
                    l.regions(&k, &context.get()).cloned()
                });
                got.map_err(|e| self.failed(Part::Localizer, Failed::Call(e), Some(leg)))?
                    .map(|r| (k, r))
            }
            _ => None,
        };
        let mut buffer = std::mem::take(&mut self.frame);
        let got = self.b.source.call("frame", within, move |s| {
            let k = s.intrinsics();
            // Regions made for other intrinsics would not be the localizer's.
            let part = regions
                .filter(|(made_for, _)| *made_for == k)
                .map(|(_, r)| r);
            // The localizer reads only its regions of a frame made in part: the rest of the
            // buffer is stale.
            s.frame_into(t, part.as_ref(), &mut buffer)
                .map(|got| (k, got, part.is_some(), buffer))
        });
        let (k, got, part, frame) =
            answered(got).map_err(|f| self.failed(Part::FrameSource, f, Some(leg)))?;
        if !got {
            self.frame = frame;
            return Ok((None, Some("no frame".into())));
        }
        if part {
            self.frames_in_part += 1;
        } else {
            self.rec.notify(|o| o.frame(t, &frame, &k));
        }
        self.intrinsics = Some(k);
        self.frames += 1;
        let got = self.b.localizer.call("localize", within, move |l| {
            let pixels = frame;
            let frame = DepthFrame {
                data: &pixels,
                intrinsics: &k,
                time_s: t,
            };
            let result = l.localize(&frame, &context.get());
            (result, l.edge_points().to_vec(), pixels)
        });
        let (result, points, pixels) =
            got.map_err(|e| self.failed(Part::Localizer, Failed::Call(e), Some(leg)))?;
        self.frame = pixels;
        self.rec.notify(|o| o.edge_points(t, &points));
        match result {
            Ok(Localization::Estimate(e)) => {
                fusion.update(&e);
                self.blind.fix();
                Ok((Some(e), None))
            }
            Ok(Localization::Refused(r)) => {
                self.refused_frames += 1;
                Ok((None, Some(r.reason)))
            }
            Err(e) => Err(self.fault(Part::Localizer, &e, Some(leg))),
        }
    }

    /// Resuming: before anything moves, the crawler localizes on the leg it is to drive and
    /// must be where the journal left it (within `agree`: distance to the edge, m; skew, rad);
    /// else the run stops naming both. A leg driven on odometry has no edge to check against:
    /// the crawler is taken to be where it was placed, and the log says so.
    fn placed_where_journaled(
        &mut self,
        leg: &PlannedLeg,
        agree: (Real, Real),
    ) -> Result<(), Halt> {
        let lf = LegFrame::new(self.plan, leg);
        if lf.localize.is_none() {
            let _ = self.rec.log(
                self.t,
                Level::Warning,
                &format!(
                    "resuming on leg {}, driven on odometry: no edge to re-localize against; the crawler is taken to be at ({:.0}, {:.0}) mm as placed",
                    leg.number,
                    self.pose.x * 1e3,
                    self.pose.y * 1e3
                ),
            );
            return Ok(());
        }
        let expected = lf.state_of(&self.pose);
        let mut fusion = self.leg_fusion(&lf);
        let mut last = String::from("no frame");
        for _ in 0..RELOCALIZE_FRAMES {
            let (fix, refused) = self.localize(&lf, &mut fusion, leg.number)?;
            if let Some(e) = fix {
                let (de, dpsi) = (
                    e.parallel_distance - expected.e,
                    wrap(e.skew - expected.psi),
                );
                if de.abs() > agree.0 || dpsi.abs() > agree.1 {
                    return Err(self.halt(
                        StopKind::NotWherePlaced,
                        format!(
                            "re-localized {:.0} mm from the {} edge at {:.2}° skew, where the journal left it {:.0} mm at {:.2}° (limits {:.0} mm, {:.1}°): place the crawler at ({:.0}, {:.0}) mm heading {:.1}°, the start of leg {}, and resume again",
                            e.parallel_distance * 1e3,
                            lf.side,
                            e.skew.to_degrees(),
                            expected.e * 1e3,
                            expected.psi.to_degrees(),
                            agree.0 * 1e3,
                            agree.1.to_degrees(),
                            self.pose.x * 1e3,
                            self.pose.y * 1e3,
                            self.pose.heading.to_degrees(),
                            leg.number
                        ),
                        Some(leg.number),
                    ));
                }
                let _ = self.rec.log(
                    self.t,
                    Level::Info,
                    &format!(
                        "re-localized before resuming: {:.1} mm from the edge ({:+.1} mm from the journal's), skew {:.2}° ({:+.2}°)",
                        e.parallel_distance * 1e3,
                        de * 1e3,
                        e.skew.to_degrees(),
                        dpsi.to_degrees()
                    ),
                );
                return Ok(());
            }
            if let Some(why) = refused {
                last = why;
            }
            self.t += self.dt;
            self.clock.wait_until(self.t);
        }
        Err(self.halt(
            StopKind::NotWherePlaced,
            format!(
                "no edge fix in {RELOCALIZE_FRAMES} frames before resuming (last: {last}): the crawler cannot be shown to be at the start of leg {}",
                leg.number
            ),
            Some(leg.number),
        ))
    }

    /// Starts every back end, in one place: the camera, the localizer and the probe, then the
    /// drive last, so that nothing moves until all that watches it is up.
    fn start_back_ends(&mut self) -> Result<(), Halt> {
        let got = self
            .b
            .source
            .call("start", LIFECYCLE_DEADLINE, |s| s.start());
        answered(got).map_err(|f| self.failed(Part::FrameSource, f, None))?;
        let got = self
            .b
            .localizer
            .call("start", LIFECYCLE_DEADLINE, |l| l.start());
        answered(got).map_err(|f| self.failed(Part::Localizer, f, None))?;
        let got = self
            .b
            .probe
            .call("start", LIFECYCLE_DEADLINE, |p| p.start());
        answered(got).map_err(|f| self.failed(Part::Probe, f, None))?;
        // A spot gauge cannot take the plan's line scans: say so before anything moves.
        let scans = self
            .b
            .probe
            .call("scans", LIFECYCLE_DEADLINE, |p| Ok(p.scans()));
        if !answered(scans).map_err(|f| self.failed(Part::Probe, f, None))?
            && let Some(leg) = self.plan.legs.iter().find(|l| l.probe_on)
        {
            return Err(self.halt(
                StopKind::PluginFault,
                format!(
                    "the probe {} takes no line scans, and the plan scans lines (leg {} first): use a scanning probe, or a pattern of gauges only",
                    self.b.probe.name(),
                    leg.number
                ),
                None,
            ));
        }
        let got = self
            .b
            .drive
            .call("enable", LIFECYCLE_DEADLINE, |d| d.enable());
        answered(got).map_err(|f| self.failed(Part::Drive, f, None))?;
        Ok(())
    }

    /// Stops every back end but the drive (stopped first, by whoever ended the run), whatever
    /// happened: an open scan is closed, then the probe, the localizer and the camera stand
    /// down in the reverse of their start. A failure here is logged; the stop's reason stands.
    fn stop_back_ends(&mut self) {
        let within = self.within();
        let scan = self
            .scan_open
            .then(|| answered(self.b.probe.call("stop_scan", within, |p| p.stop_scan())));
        let results = scan
            .map(|s| (self.b.probe.name().to_string(), s))
            .into_iter()
            .chain([
                (
                    self.b.probe.name().to_string(),
                    answered(self.b.probe.call("stop", within, |p| p.stop())),
                ),
                (
                    self.b.localizer.name().to_string(),
                    answered(self.b.localizer.call("stop", within, |l| l.stop())),
                ),
                (
                    self.b.source.name().to_string(),
                    answered(self.b.source.call("stop", within, |s| s.stop())),
                ),
            ])
            .collect::<Vec<_>>();
        for (name, result) in results {
            if let Err(e) = result {
                let _ = self.rec.log(
                    self.t,
                    Level::Warning,
                    &format!("{name}: could not stop: {e}"),
                );
            }
        }
    }

    /// Takes the gauge reading the crawler has dwelt for, and records it.
    fn take_gauge(&mut self, leg: &PlannedLeg, index: usize) -> Result<(), Halt> {
        let n = leg.number;
        let got = self.b.probe.call("gauge", self.within(), |p| p.gauge());
        // A dwell without a reading the run may claim is recorded as such; the run goes on.
        let (reading, rejected) = match got {
            Ok(Err(PluginError::Rejected(why))) => (None, Some(why)),
            other => (
                Some(answered(other).map_err(|f| self.failed(Part::Probe, f, Some(n)))?),
                None,
            ),
        };
        let g = &leg.gauges[index];
        let at = self.probe_point(&self.pose);
        let true_at = self.truth.as_ref().map(|t| t.probe_at());
        let planned = &self.plan.layout.gauges[g.gauge];
        let id = format!("G{}", g.gauge + 1);
        let row = GaugeRow {
            id: id.clone(),
            x_mm: Fixed::new(at.x * 1e3),
            y_mm: Fixed::new(at.y * 1e3),
            thickness_mm: reading.map(|r| Fixed::new(r.thickness * 1e3)),
            time_s: Fixed::new(self.t),
            leg: n,
            planned_x_mm: Fixed::new(planned.x * 1e3),
            planned_y_mm: Fixed::new(planned.y * 1e3),
            true_x_mm: true_at.map(|p| Fixed::new(p.x * 1e3)),
            true_y_mm: true_at.map(|p| Fixed::new(p.y * 1e3)),
            readings: reading.map(|r| r.readings),
            spread_mm: reading.map(|r| Fixed::new(r.spread * 1e3)),
            echoes: reading.and_then(|r| r.echoes),
            rejected: rejected.clone(),
        };
        self.record(|r| r.gauge(row))?;
        let event = Event::Gauge {
            time_s: to(self.t, 3),
            gauge: g.gauge + 1,
            leg: n,
            thickness_mm: reading.map(|r| to(r.thickness * 1e3, 3)),
            row: self.rec.rows().gauges,
        };
        self.record(|r| r.journal(event))?;
        let t = self.t;
        let Some(reading) = reading else {
            let why = rejected.unwrap_or_default();
            let _ = self.rec.log(
                t,
                Level::Warning,
                &format!("gauge {id} not measured: {why}"),
            );
            return Ok(());
        };
        self.rec
            .notify(|o| o.gauge(t, &id, (at.x, at.y), reading.thickness));
        self.result_gauges.push(GaugeTaken {
            gauge: g.gauge,
            at,
            thickness: reading.thickness,
            time_s: self.t,
            leg: n,
            true_at,
        });
        Ok(())
    }

    /// A leg's filter, started from the estimated pose in the leg's edge frame.
    fn leg_fusion(&self, lf: &LegFrame) -> Fusion {
        let m = &self.plan.mission;
        Fusion::new(
            m.control.fusion == planner_mission::file::FusionMode::Kalman,
            lf.side,
            lf.state_of(&self.pose),
            Vector3::new(0.01, 1.0f64.to_radians(), 0.02),
            Noise {
                slip: m.control.odometry_slip,
                ..Noise::default()
            },
        )
    }

    fn drive_leg(&mut self, leg: &PlannedLeg) -> Result<(), Halt> {
        let m = &self.plan.mission;
        let n = leg.number;
        let lf = LegFrame::new(self.plan, leg);
        let mut fusion = self.leg_fusion(&lf);
        if leg.turn_before_deg != 0.0 {
            // The whole sweep of the outline must stay clear, not only where it ends.
            let turn = leg.turn_before_deg.to_radians();
            let c = self.clearance(&fusion, turn);
            if c.distance < m.safety.min_edge_clearance {
                return Err(self.halt(
                    StopKind::Clearance,
                    format!(
                        "a pivot of {:.0}° here would bring the crawler within {:.0} mm of the {} edge (minimum {:.0} mm)",
                        leg.turn_before_deg,
                        c.distance * 1e3,
                        c.edge,
                        m.safety.min_edge_clearance * 1e3
                    ),
                    Some(n),
                ));
            }
            self.pivot(turn, n)?;
            fusion = self.leg_fusion(&lf);
        }
        let ts = TargetSystem {
            lookahead: m.control.lookahead,
            set_speed: m.control.set_speed,
            kp: m.control.kp,
            max_speed: m.crawler.max_speed,
        };
        let mut refusals = Refusals::default();
        // Settle after a pivot (and at the start): localize standing still before moving.
        let settle_ticks = if leg.turn_before_deg != 0.0 || n == 1 {
            (m.control.turn_settle / self.dt).round() as usize
        } else {
            0
        };
        let t0 = self.t;
        let start_driven = self.driven;
        let dir = direction(leg.travel);
        let along = |p: &Pose2| if leg.travel.along_x() { p.x } else { p.y };
        let mut next_gauge = 0;
        // Standing at a gauge: the run time its reading is due. The loop keeps ticking (and
        // the watchdog keeps being fed) while the probe settles.
        let mut dwell: Option<Real> = None;
        let mut tick_no = 0usize;
        let deadline = t0 + 3.0 * leg.duration + 30.0;
        loop {
            let sensed = self.sense(&lf, &mut fusion, &mut refusals, n)?;
            let x = sensed.x;
            let settling = tick_no < settle_ticks;
            tick_no += 1;
            // Safety, always on. A rule that trips stops the drive at once; the tick is still
            // recorded below, so that the record shows what the rule saw.
            let stop = self.guard(&fusion, &refusals, n);
            let stopping = stop.is_some();
            let done = !stopping
                && !settling
                && dwell.is_none()
                && match leg.stop {
                    StopCondition::EdgeAhead { distance, .. } => x.s <= distance,
                    StopCondition::Odometry { distance } => self.driven - start_driven >= distance,
                };
            // Gauge stops: stop, dwell while the loop keeps ticking, measure, go on.
            if let Some(due) = dwell
                && !stopping
                && self.t >= due - 1e-9
            {
                self.take_gauge(leg, next_gauge)?;
                next_gauge += 1;
                dwell = None;
            }
            if dwell.is_none()
                && !stopping
                && !settling
                && !done
                && next_gauge < leg.gauges.len()
                && dir * (along(&self.pose) - leg.gauges[next_gauge].along) >= 0.0
            {
                dwell = Some(self.t + m.probe.gauge_dwell.max(self.dt));
                let got = self
                    .b
                    .probe
                    .call("start_gauge", self.within(), |p| p.start_gauge());
                answered(got).map_err(|f| self.failed(Part::Probe, f, Some(n)))?;
            }
            let standing = dwell.is_some();
            let moving = !(stopping || done || settling || standing);
            self.probe_along(leg, moving, stopping)?;
            let cmd = if moving {
                let slow = refusals.run >= m.safety.slow_after_refused_frames;
                ts.command(lf.side, x.e, x.psi, lf.target, if slow { 0.5 } else { 1.0 })
            } else {
                WheelSpeeds::default()
            };
            // A stopped drive is told nothing more.
            if !stopping {
                self.command(cmd, n)?;
            }
            let truth = self.measure_truth(&lf, &x, settling);
            self.emit(leg, &lf, &sensed, cmd, truth)?;
            (self.progress)(&Progress {
                leg: n,
                legs: self.plan.legs.len(),
                driven: self.driven,
                time_left: (self.time_left - (self.t - t0)).max(0.0),
                elapsed: self.t - self.started,
            });
            if let Some(stop) = stop {
                return Err(stop);
            }
            if done {
                return Ok(());
            }
            if self.t > deadline {
                return Err(self.halt(
                    StopKind::LegOverrun,
                    format!(
                        "leg not finished after {:.0} s (planned {:.0} s)",
                        self.t - t0,
                        leg.duration
                    ),
                    Some(n),
                ));
            }
        }
    }

    /// Sense: the encoders' travel predicted, the frame localized and fused, the refusals in
    /// a row counted (not in the last stretch before the edge ahead, where the raster runs off
    /// the plate and refusals are expected), and the pose estimated.
    fn sense(
        &mut self,
        lf: &LegFrame,
        fusion: &mut Fusion,
        refusals: &mut Refusals,
        n: usize,
    ) -> Result<Sensed, Halt> {
        let m = &self.plan.mission;
        let (dl, dr) = self.tick(n)?;
        fusion.predict(dl, dr, m.crawler.track_width);
        self.driven += 0.5 * (dl + dr);
        // Blind driving counts where a fix is expected; legs planned on odometry are
        // bounded by the plan instead.
        if lf.localize.is_some() {
            self.blind.drive(0.5 * (dl + dr));
        }
        let (meas, refused) = self.localize(lf, fusion, n)?;
        let blind = lf.localize.is_some() && fusion.state().s < lf.blind_from;
        if lf.localize.is_some() && !blind && (meas.is_some() || refused.is_some()) {
            self.sighted.0 += 1;
            self.sighted.1 += usize::from(refused.is_some());
        }
        match &refused {
            Some(r) if !blind => {
                refusals.run += 1;
                refusals.last = r.clone();
            }
            Some(_) => {}
            None if meas.is_some() => refusals.run = 0,
            None => {}
        }
        let x = fusion.state();
        self.pose = lf.pose_of(&x);
        if refused.is_some() {
            self.refused_at.push(self.pose.point());
        }
        Ok(Sensed { meas, refused, x })
    }

    /// Guard: the safety rules that stop a leg (refused frames in a row, blind distance,
    /// clearance of the outline), the first that trips.
    fn guard(&mut self, fusion: &Fusion, refusals: &Refusals, n: usize) -> Option<Halt> {
        let safety = &self.plan.mission.safety;
        let max_blind = self.plan.mission.localization.max_dead_reckoning;
        let c = self.clearance(fusion, 0.0);
        if refusals.run >= safety.stop_after_refused_frames {
            Some(self.halt_in(
                StopKind::LocalizationLost,
                format!(
                    "{} consecutive frames refused (last: {})",
                    refusals.run, refusals.last
                ),
                Some(n),
                Some(Part::Localizer),
            ))
        } else if self.blind.exceeded(max_blind) {
            Some(self.halt_in(
                StopKind::LocalizationLost,
                format!(
                    "driven {:.0} mm since the last accepted fix of an edge (limit {:.0} mm, localization.max_dead_reckoning_mm)",
                    self.blind.since_fix() * 1e3,
                    max_blind * 1e3
                ),
                Some(n),
                Some(Part::Localizer),
            ))
        } else if c.distance < safety.min_edge_clearance {
            // Every corner of the outline, at the worst heading the estimate allows, must
            // stay clear of every edge of the plate.
            let min = safety.min_edge_clearance;
            Some(self.halt(
                StopKind::Clearance,
                format!(
                    "estimated {:.0} mm from the {} edge at the crawler's nearest corner, within the {:.0} mm minimum",
                    c.distance * 1e3,
                    c.edge,
                    min * 1e3
                ),
                Some(n),
            ))
        } else {
            None
        }
    }

    /// Act, the probe's part: a line scan is open while the crawler moves along a scanning
    /// leg with the probe inside the leg's window (start_scan where it enters, stop_scan where
    /// it leaves, stops or the leg ends), and sampled every tick it is.
    fn probe_along(&mut self, leg: &PlannedLeg, moving: bool, stopping: bool) -> Result<(), Halt> {
        let n = leg.number;
        // A streaming instrument is drained, and a silent one noticed, every tick.
        let got = self.b.probe.call("poll", self.within(), |p| p.poll());
        if let Err(f) = answered(got)
            && !stopping
        {
            return Err(self.failed(Part::Probe, f, Some(n)));
        }
        let probe_at = self.probe_point(&self.pose);
        let probe_along = if leg.travel.along_x() {
            probe_at.x
        } else {
            probe_at.y
        };
        let in_window = leg
            .covered
            .is_none_or(|(a, b)| probe_along >= a - 1e-9 && probe_along <= b + 1e-9);
        let sampling = leg.probe_on && moving && in_window;
        if sampling != self.scan_open {
            let within = self.within();
            let got = if sampling {
                self.b.probe.call("start_scan", within, |p| p.start_scan())
            } else {
                self.b.probe.call("stop_scan", within, |p| p.stop_scan())
            };
            self.scan_open = sampling;
            if let Err(f) = answered(got)
                && !stopping
            {
                return Err(self.failed(Part::Probe, f, Some(n)));
            }
            let rows = self.rec.rows().scans;
            if sampling {
                self.scan_first_row = rows + 1;
            } else if !stopping {
                // A segment cut short by a stop is not closed: the line is redone.
                let samples = (rows >= self.scan_first_row).then_some((self.scan_first_row, rows));
                let event = Event::ScanClosed {
                    time_s: to(self.t, 3),
                    leg: n,
                    line: leg.line.map(|l| l + 1),
                    first_row: samples.map(|s| s.0),
                    last_row: samples.map(|s| s.1),
                };
                self.record(|r| r.journal(event))?;
            }
        }
        if sampling {
            self.scan(leg, probe_at)?;
        }
        Ok(())
    }

    /// Measure: in simulation, the truth at this tick, from the truth sink (nothing the loop
    /// decides reads it).
    fn measure_truth(&mut self, lf: &LegFrame, x: &EdgeState, settling: bool) -> Option<Truth> {
        let counted = lf.localize.is_some() && !settling;
        self.truth.as_mut().map(|t| t.tick(lf, x, counted))
    }

    /// Emit: the tick's one record, to the run's files and to every observer.
    fn emit(
        &mut self,
        leg: &PlannedLeg,
        lf: &LegFrame,
        sensed: &Sensed,
        cmd: WheelSpeeds,
        truth: Option<Truth>,
    ) -> Result<(), Halt> {
        self.path.push(self.pose.point());
        // The drive is asked its state only for those who show it.
        let drive = self.rec.observed().then(|| {
            let got = self.b.drive.call("status", self.within(), |d| d.status());
            got.unwrap_or_else(|e| planner_sdk::DriveStatus::Fault(e.to_string()))
        });
        let x = sensed.x;
        let tick = Tick {
            t: self.t,
            leg: leg.number,
            kind: kind_name(leg.kind),
            pose: self.pose,
            state: (x.e, x.psi, x.s),
            localizing: lf.localize.is_some(),
            measurement: sensed.meas.as_ref(),
            refused: sensed.refused.as_deref(),
            cmd: (cmd.left, cmd.right),
            drive: drive.as_ref(),
            truth,
        };
        self.record(|r| r.tick(&tick))
    }

    /// Takes one line-scan sample at `probe_at`, records it, and queues a follow-up scan
    /// around a recordable indication.
    fn scan(&mut self, leg: &PlannedLeg, probe_at: Point2) -> Result<(), Halt> {
        let n = leg.number;
        let got = self.b.probe.call("sample", self.within(), |p| p.sample());
        let s = answered(got).map_err(|f| self.failed(Part::Probe, f, Some(n)))?;
        let true_probe = self.truth.as_ref().map(|t| t.probe_at());
        let row = ScanRow {
            time_s: Fixed::new(self.t),
            leg: n,
            line: leg.line.map_or(0, |l| l + 1),
            x_mm: Fixed::new(probe_at.x * 1e3),
            y_mm: Fixed::new(probe_at.y * 1e3),
            back_wall_percent: Fixed::new(s.back_wall * 100.0),
            indication_depth_mm: s.indication.map(|i| Fixed::new(i.depth * 1e3)),
            indication_amplitude_percent: s.indication.map(|i| Fixed::new(i.amplitude * 100.0)),
            true_x_mm: true_probe.map(|p| Fixed::new(p.x * 1e3)),
            true_y_mm: true_probe.map(|p| Fixed::new(p.y * 1e3)),
            thickness_mm: s.thickness.map(|t| Fixed::new(t * 1e3)),
            coupling_lost: s.coupling_lost,
        };
        self.record(|r| r.scan(row))?;
        let (t, line) = (self.t, leg.line.map_or(0, |l| l + 1));
        self.rec
            .notify(|o| o.scan(t, line, (probe_at.x, probe_at.y), &s));
        // Every indication the evaluation will size is followed up across the lines (an echo
        // above the instrument's gate, or a complete loss of back reflection); one run of
        // flagged samples on a line makes one follow-up, laid around the whole run.
        let flagged = s.flagged(self.plan.mission.acceptance.complete_loss);
        if flagged && !leg.follow_up && self.plan.mission.acceptance.follow_up {
            let spacing = self.plan.mission.control.sample_spacing();
            let joined = self.follow_up_at.last_mut().filter(|f| {
                (f.to - probe_at).norm() <= 2.0 * self.plan.mission.probe.footprint_width + spacing
            });
            match joined {
                Some(f) => f.to = probe_at,
                None => {
                    let _ = self.rec.log(
                        self.t,
                        Level::Info,
                        &format!(
                            "indication at ({:.0}, {:.0}) mm: follow-up scan queued to size it across the line",
                            probe_at.x * 1e3,
                            probe_at.y * 1e3
                        ),
                    );
                    self.follow_up_at.push(planner_plan::plan::Flagged {
                        from: probe_at,
                        to: probe_at,
                    });
                    let event = Event::Indication {
                        time_s: to(self.t, 3),
                        leg: n,
                        x_mm: to(probe_at.x * 1e3, 1),
                        y_mm: to(probe_at.y * 1e3, 1),
                    };
                    self.record(|r| r.journal(event))?;
                }
            }
        }
        if let Some(i) = s.indication {
            self.indications.push(IndicationSeen {
                at: probe_at,
                depth: i.depth,
                amplitude: i.amplitude,
                back_wall: s.back_wall,
                leg: n,
                time_s: self.t,
            });
        }
        Ok(())
    }

    /// A warning, once a run, when the disk holds less than the rest of the mission records.
    fn warn_of_disk(&mut self) {
        if self.disk_warned || self.opts.bytes_per_s <= 0.0 {
            return;
        }
        let need = self.time_left.max(0.0) * self.opts.bytes_per_s;
        if let Some(free) = self.rec.folder().free_bytes()
            && (free as Real) < need
        {
            self.disk_warned = true;
            let _ = self.rec.log(
                self.t,
                Level::Warning,
                &format!(
                    "{:.0} MB free on the disk of {}, less than the about {:.0} MB the rest of the mission records: it will stop, records kept, when the disk is full",
                    free as Real / 1e6,
                    self.rec.dir().display(),
                    need / 1e6
                ),
            );
        }
    }

    fn record(&mut self, f: impl FnOnce(&mut Recorder) -> std::io::Result<()>) -> Result<(), Halt> {
        if let Err(e) = f(self.rec) {
            return Err(self.halt(
                StopKind::RecordError,
                format!(
                    "cannot write the run's records in {}: {e}",
                    self.rec.dir().display()
                ),
                None,
            ));
        }
        Ok(())
    }
}

/// `v` to `decimals` places, as the journal records it (the record files' precision).
fn to(v: Real, decimals: i32) -> Real {
    let k = 10f64.powi(decimals);
    (v * k).round() / k
}

fn kind_name(k: LegKind) -> &'static str {
    match k {
        LegKind::Scan => "scan",
        LegKind::Gauge => "gauge",
        LegKind::Transit => "transit",
    }
}

/// What the log, the journal and the recording call a follow-up leg.
pub const FOLLOW_UP_KIND: &str = "scan, follow-up";

/// A leg's kind as the log, the journal and the recording name it.
pub fn leg_label(leg: &PlannedLeg) -> &'static str {
    if leg.follow_up {
        FOLLOW_UP_KIND
    } else {
        kind_name(leg.kind)
    }
}

/// Runs `plan` on `b`, recording into `rec`.
pub fn run(
    plan: &Plan,
    b: &mut Backends,
    rec: &mut Recorder,
    clock: &mut dyn Clock,
    opts: &RunOptions,
    progress: &mut dyn FnMut(&Progress),
) -> RunResult {
    let m = &plan.mission;
    let start = m.start.pose;
    // The loop must beat once a tick; on the wall clock a tick may wait dt for the clock and
    // then work for up to a watchdog.
    let dt = 1.0 / m.control.rate_hz;
    let silence = call_deadline(clock.is_wall(), m.safety.watchdog) + Duration::from_secs_f64(dt);
    let sup = Supervisor::start(
        b.drive.isolated().cloned(),
        opts.estop.clone(),
        silence,
        opts.on_stall.clone(),
    );
    // An e-stop ends a wait on a held camera, localizer or probe at once; the drive's calls
    // are never cut short (its stop must go through).
    b.source.interrupt_on(opts.estop.clone());
    b.localizer.interrupt_on(opts.estop.clone());
    b.probe.interrupt_on(opts.estop.clone());
    let mut r = Runner {
        plan,
        sup,
        t: clock.now(),
        dt,
        enc: Default::default(),
        // The crawler knows where it was put down, not how askew: the first fix tells. Resumed,
        // it was put down where the journal left it.
        pose: opts.resume.as_ref().map_or(
            Pose2::new(start.x, start.y, m.start.travel.heading()),
            |r| r.pose,
        ),
        driven: 0.0,
        frames: 0,
        frames_in_part: 0,
        frame: Vec::new(),
        intrinsics: None,
        refused_frames: 0,
        sighted: (0, 0),
        blind: BlindDistance::default(),
        scan_open: false,
        scan_first_row: 0,
        disk_warned: false,
        timer: TickTimer::default(),
        outline: Outline::new(
            m.crawler.footprint_length,
            m.crawler.footprint_width,
            &m.crawler.outline,
        ),
        result_gauges: Vec::new(),
        indications: Vec::new(),
        path: Vec::new(),
        refused_at: Vec::new(),
        truth: b.truth.take().map(truth::TruthSink::new),
        wall_start: Instant::now(),
        started: 0.0,
        time_left: plan.totals.duration,
        follow_up_at: Vec::new(),
        follow_up_legs: Vec::new(),
        b,
        rec,
        clock,
        opts,
        progress,
    };
    let _ = r.rec.log(
        r.t,
        Level::Info,
        &format!(
            "mission {} on plate {}: {} legs",
            m.name,
            m.plate.id,
            plan.legs.len()
        ),
    );
    let resume = opts.resume.clone();
    let (mut legs_done, mut scan_done, mut follow_ups) =
        resume.as_ref().map_or((0, 0, 0), |r| r.done);
    let mut done_lines: Vec<usize> = resume.as_ref().map_or_else(Vec::new, |r| r.lines.clone());
    let taken_before: Vec<usize> = resume.as_ref().map_or_else(Vec::new, |r| r.gauges.clone());
    let mut legs_total = resume.as_ref().map_or(plan.legs.len(), |r| r.queue.len());
    let mut last_leg = None;
    let outcome = (|| -> Result<(), Halt> {
        r.wait_for_start()?;
        r.start_back_ends()?;
        let got =
            r.b.drive
                .call("encoders", LIFECYCLE_DEADLINE, |d| d.encoders());
        r.enc = answered(got).map_err(|f| r.failed(Part::Drive, f, None))?;
        let (t, enc) = (r.t, r.enc);
        r.rec.notify(|o| o.encoders(t, &enc));
        r.sup.arm(true);
        let (mut queue, mut k) = match &resume {
            Some(r) => (r.queue.clone(), r.next),
            None => (plan.legs.clone(), 0),
        };
        if let Some(from) = &resume {
            r.time_left = queue[k..].iter().map(|l| l.duration).sum();
            if let Some(leg) = queue.get_mut(k) {
                // Placed facing the leg's way: its pivot was made by hand.
                leg.turn_before_deg = 0.0;
                r.placed_where_journaled(leg, from.agree)?;
            }
        }
        while k < queue.len() {
            let leg = queue[k].clone();
            let kind = leg_label(&leg);
            let _ = r.rec.log(
                r.t,
                Level::Info,
                &format!("leg {} ({kind}) {}", leg.number, leg.travel),
            );
            last_leg = Some(leg.number);
            let t = r.t;
            r.rec.notify(|o| o.leg(t, &leg, kind));
            r.state(
                Phase::Running,
                Some(leg.number),
                legs_done,
                queue.len(),
                None,
            );
            r.warn_of_disk();
            let event = Event::LegStarted {
                time_s: to(r.t, 3),
                leg: leg.number,
                kind: kind.to_string(),
                line: leg.line.map(|l| l + 1),
            };
            r.record(|rec| rec.journal(event))?;
            r.drive_leg(&leg)?;
            let event = Event::LegEnded {
                time_s: to(r.t, 3),
                leg: leg.number,
                line: leg.line.map(|l| l + 1),
                x_mm: to(r.pose.x * 1e3, 1),
                y_mm: to(r.pose.y * 1e3, 1),
                heading_deg: to(r.pose.heading.to_degrees(), 3),
                rows: r.rec.rows(),
            };
            r.record(|rec| rec.journal(event))?;
            r.time_left -= leg.duration;
            legs_done += 1;
            if leg.follow_up {
                follow_ups += 1;
            } else if leg.kind == LegKind::Scan {
                scan_done += 1;
            }
            k += 1;
            if leg.kind == LegKind::Scan
                && !leg.follow_up
                && let Some(line) = leg.line
            {
                done_lines.push(line);
            }
            // A recordable indication on the leg just driven: scan around it now (A578 §7.3),
            // then re-plan what is left of the mission from where the follow-up ends.
            if !r.follow_up_at.is_empty() && !leg.follow_up {
                let at = std::mem::take(&mut r.follow_up_at);
                let extra =
                    planner_plan::plan::follow_up(plan, &at, (r.pose.point(), leg.travel), k + 1);
                let after = extra
                    .last()
                    .map_or((r.pose.point(), leg.travel), |l| (l.to, l.travel));
                let taken: Vec<usize> = taken_before
                    .iter()
                    .copied()
                    .chain(r.result_gauges.iter().map(|g| g.gauge))
                    .collect();
                let rest = planner_plan::plan::replan_rest(
                    plan,
                    &done_lines,
                    &taken,
                    after,
                    k + 1 + extra.len(),
                );
                let _ = r.rec.log(
                    r.t,
                    Level::Info,
                    &format!(
                        "{} follow-up legs around {} indication(s); {} legs re-planned after them",
                        extra.len(),
                        at.len(),
                        rest.len()
                    ),
                );
                let mm = |v: Real| to(v * 1e3, 3);
                let event = Event::FollowUp {
                    time_s: to(r.t, 3),
                    after_leg: leg.number,
                    legs: extra.len(),
                    replanned: rest.len(),
                    around: at
                        .iter()
                        .map(|f| [mm(f.from.x), mm(f.from.y), mm(f.to.x), mm(f.to.y)])
                        .collect(),
                    from_mm: [mm(r.pose.x), mm(r.pose.y)],
                };
                r.record(|rec| rec.journal(event))?;
                r.time_left = extra.iter().chain(&rest).map(|l| l.duration).sum::<Real>();
                r.follow_up_legs.extend(extra.iter().cloned());
                queue.truncate(k);
                queue.extend(extra);
                queue.extend(rest);
            }
        }
        legs_total = queue.len();
        let _ = r.b.drive.call("stop", r.within(), |d| d.stop());
        // All legs driven, but mostly without sight of the edges they were to follow: the
        // run did not do what was planned, however it ended.
        let (sighted, refused) = r.sighted;
        if sighted > 0 && refused as Real > MOST_FRAMES_REFUSED * sighted as Real {
            return Err(r.halt_in(
                StopKind::LocalizationDegraded,
                format!(
                    "all {legs_total} legs driven, but {refused} of {sighted} frames on the edge-following legs were refused: the lines were driven mostly blind"
                ),
                None,
                Some(Part::Localizer),
            ));
        }
        Ok(())
    })();
    r.sup.arm(false);
    r.stop_back_ends();
    let stop = match outcome {
        Ok(()) => Stop {
            kind: StopKind::Completed,
            message: format!("all {} legs driven", legs_total),
            leg: None,
            time_s: r.t,
            part: None,
        },
        Err(s) => s,
    };
    let _ = r.rec.log(
        r.t,
        Level::Info,
        &format!(
            "frames: {} taken, {} of them asked for only the pixels the localizer reads",
            r.frames, r.frames_in_part
        ),
    );
    let _ = r.rec.log(
        r.t,
        Level::Info,
        &format!("end: {} ({})", stop.kind, stop.message),
    );
    // Best effort: after a record error the disk may take nothing more, and the journal's
    // last entry then says how far the run got.
    let _ = r.rec.journal(Event::Stop {
        time_s: to(r.t, 3),
        kind: stop.kind.to_string(),
        message: stop.message.clone(),
        leg: stop.leg,
        part: stop.part.map(|p| p.key().into()),
    });
    let phase = if stop.kind == StopKind::Completed {
        Phase::Completed
    } else {
        Phase::Stopped
    };
    r.state(
        phase,
        stop.leg.or(last_leg),
        legs_done,
        legs_total,
        Some(&stop),
    );
    let (truth, true_path) = r.truth.map(|t| t.finish()).unzip();
    RunResult {
        stop,
        legs_done,
        legs_total,
        scan_legs_done: scan_done,
        run_time_s: r.t - r.started,
        wall_time_s: r.wall_start.elapsed().as_secs_f64(),
        waited_s: r.started,
        frames: r.frames,
        refused_frames: r.refused_frames,
        gauges: r.result_gauges,
        indications: r.indications,
        path: r.path,
        true_path: true_path.unwrap_or_default(),
        refused_at: r.refused_at,
        truth,
        follow_up_legs: r.follow_up_legs,
        follow_up_done: follow_ups,
    }
}

#[cfg(test)]
mod tests {
    use super::Part;

    /// Refusals are expected where the raster, cut short before the edge ahead, keeps too few
    /// image rows for the localizer's edge points: near the crawler its rows crowd, and the
    /// 200 mm a raster needs holds; far ahead they are sparse, and it is most of the raster.
    #[test]
    fn the_blind_stretch_before_the_edge_ahead_grows_with_the_rasters_distance() {
        let m = planner_mission::load_str(
            "plate: {id: P, length_mm: 2000, width_mm: 1000, thickness_mm: 12, material: steel}
pattern: {preset: receipt-grid}
start: {edge: south, offset_mm: 200, distance_to_edge_ahead_mm: 1400}",
            std::path::Path::new("blind.yaml"),
        )
        .unwrap();
        let plan = planner_plan::plan(&m);
        let length = m.localization.raster_length;
        let near = super::blind_from(&plan, 0.27) - 0.27;
        let far = super::blind_from(&plan, 1.42) - 1.42;
        assert!((near - super::BLIND_MARGIN).abs() < 1e-9, "{near}");
        assert!(far > 0.6 * length && far <= length + 0.03, "{far}");
    }

    #[test]
    fn a_parts_key_is_its_serde_name() {
        for p in [Part::FrameSource, Part::Localizer, Part::Drive, Part::Probe] {
            assert_eq!(serde_json::to_value(p).unwrap(), p.key());
        }
    }
}
