//! `summary.json`: what a run did, for machines (other tools read its `truth` figures). Written
//! by `planner run`, read back by `planner report`; its `format` names the version of this shape,
//! and a reader refuses a major version it does not know rather than guess at its fields.

use crate::document::DocumentError;
use serde::{Deserialize, Serialize};

/// The version of the summary's shape.
/// 2: `coverage.achieved_percent` is the results' one figure (the probe's samples as the
/// standards count them, coupling lost excluded), no longer the executor's own.
/// 3: `indications` counts the evaluation's indications (it counted samples, now
/// `indication_samples`); `frames.localized` no longer includes the refused, and `frames.total`
/// is their sum; `verdict` {status, reasons} is the evaluation's.
pub const SUMMARY_FORMAT: &str = "planner-run/3";

/// `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// [`SUMMARY_FORMAT`].
    pub format: String,
    /// The mission's name.
    pub mission: String,
    /// The plate's identifier.
    pub plate_id: String,
    /// When the run started, ISO 8601 UTC.
    pub started_utc: String,
    /// Every leg driven.
    pub completed: bool,
    /// How the run ended.
    pub stop: SummaryStop,
    /// Legs driven.
    pub legs_done: usize,
    /// Legs in the plan, follow-ups included.
    pub legs_total: usize,
    /// Scan legs driven.
    pub scan_legs_done: usize,
    /// Scan legs planned.
    pub scan_legs_total: usize,
    /// Follow-up scans around indications.
    pub follow_up_legs: FollowUps,
    /// Plate coverage.
    pub coverage: SummaryCoverage,
    /// Thickness gauges.
    pub gauges: SummaryGauges,
    /// Indications, as the evaluation sized them.
    pub indications: usize,
    /// Scan samples with an indication (3: before, `indications` counted these).
    #[serde(default)]
    pub indication_samples: Option<usize>,
    /// The evaluation's verdict (3).
    #[serde(default)]
    pub verdict: Option<SummaryVerdict>,
    /// Depth frames.
    pub frames: SummaryFrames,
    /// Mission time, s.
    pub run_time_s: f64,
    /// Wall-clock time, s.
    pub wall_time_s: f64,
    /// Time waiting for a start command, s.
    pub waited_s: f64,
    /// Mission time over wall time.
    pub speed_up: f64,
    /// Errors against ground truth, in simulation.
    pub truth: Option<SummaryTruth>,
}

/// How the run ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SummaryStop {
    /// `completed`, `localization-lost`, `watchdog`, …
    pub kind: String,
    /// What happened, for people.
    pub message: String,
    /// The leg it happened on.
    pub leg: Option<usize>,
    /// Run time, s.
    pub time_s: f64,
    /// The part it came from.
    pub part: Option<String>,
}

/// Follow-up scans.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FollowUps {
    /// Inserted during the run.
    pub inserted: usize,
    /// Driven.
    pub driven: usize,
}

/// Plate coverage, percent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SummaryCoverage {
    /// As planned.
    pub planned_percent: f64,
    /// As driven.
    pub achieved_percent: f64,
}

/// Thickness gauges.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SummaryGauges {
    /// Taken.
    pub taken: usize,
    /// Planned.
    pub planned: usize,
    /// Least reading, mm.
    pub min_thickness_mm: Option<f64>,
    /// Mean reading, mm.
    pub mean_thickness_mm: Option<f64>,
    /// Greatest reading, mm.
    pub max_thickness_mm: Option<f64>,
}

/// The verdict on the plate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SummaryVerdict {
    /// `meets`, `does-not-meet` or `not-evaluated`.
    pub status: String,
    /// Why it is not evaluated.
    pub reasons: Vec<String>,
}

/// Depth frames: localized + refused = total.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SummaryFrames {
    /// Localized (before 3: every frame taken, the refused included).
    pub localized: usize,
    /// Refused.
    pub refused: usize,
    /// Every frame taken (3).
    #[serde(default)]
    pub total: Option<usize>,
}

/// Errors against ground truth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SummaryTruth {
    /// True distance to the followed edge minus the leg's target, mm.
    pub cross_track_error_mm: ErrorFigures,
    /// Estimated minus true distance to the followed edge, mm.
    pub edge_estimate_error_mm: ErrorFigures,
    /// Estimated minus true skew, degrees.
    pub skew_error_deg: ErrorFigures,
    /// Least true footprint-to-edge distance, mm (negative: off the plate).
    pub min_clearance_mm: f64,
    /// Whether the footprint left the plate.
    pub left_plate: bool,
}

/// Statistics of an error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ErrorFigures {
    /// Samples.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Mean of absolute values.
    pub mean_abs: f64,
    /// Standard deviation.
    pub sd: f64,
    /// Root mean square.
    pub rmse: f64,
    /// Largest absolute value.
    pub max_abs: f64,
}

impl Summary {
    /// Reads `summary.json`, refusing a format this planner does not know. A summary of
    /// version 1 differs only in how its achieved coverage was computed, version 2 in what it
    /// counted (the fields 3 added are then empty).
    pub fn read(path: &std::path::Path) -> Result<Summary, DocumentError> {
        crate::document::read(path, SUMMARY_FORMAT, &["planner-run/1", "planner-run/2"])
    }
}
