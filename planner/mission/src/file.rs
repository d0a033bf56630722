//! The mission file as written: the serde + schemars shape of the YAML, before defaults.
//!
//! Every length is in millimetres and every angle in degrees, with the unit in the field's name.
//! Optional fields are `None` here; [`super::resolve`] applies the defaults that their doc
//! comments state, so `planner schema` shows users the same words.

pub use planner_standards::Material;
use schemars::JsonSchema;
use serde::Deserialize;

/// A receipt-inspection mission: which plate, which pattern, which crawler and plugins.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MissionFile {
    /// Name of the mission (default: the file's stem). Used for run folders and reports.
    #[serde(default, deserialize_with = "super::text::optional")]
    pub name: Option<String>,
    /// Free text for the people reading the plan.
    #[serde(default, deserialize_with = "super::text::optional")]
    pub description: Option<String>,
    /// The plate to inspect.
    pub plate: PlateFile,
    /// The inspection pattern: a preset and its parameters.
    pub pattern: PatternFile,
    /// The crawler's geometry and camera (default: the reference crawler).
    pub crawler: Option<CrawlerFile>,
    /// The localization back end and the planner's view of its reach.
    pub localization: Option<LocalizationFile>,
    /// The drive back end (default: `sim`).
    pub drive: Option<PluginFile>,
    /// The NDE probe back end and its geometry (default: `sim-ut`).
    pub probe: Option<ProbeFile>,
    /// The steering controller (the paper's target system).
    pub control: Option<ControlFile>,
    /// Safety limits the executor always enforces.
    pub safety: Option<SafetyFile>,
    /// Where the crawler is put down.
    pub start: StartFile,
    /// The simulated world, used by the `sim` back ends (ignored on hardware).
    pub simulation: Option<SimulationFile>,
    /// What the plate must meet, and how indications are counted.
    pub acceptance: Option<AcceptanceFile>,
    /// The report's header: who, where, to what, with what. Every field optional.
    pub report: Option<ReportFile>,
    /// What the run's Foxglove recording (`run.mcap`) holds.
    pub recording: Option<RecordingFile>,
}

/// The run recording's settings.
#[derive(Debug, Clone, Deserialize, JsonSchema, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RecordingFile {
    /// Record every Nth depth frame the localizer uses (1: all, 0: none; default 10). At the
    /// default 10 Hz control rate one 848×480 frame is about 0.31 MB compressed, so 1 gives
    /// ~190 MB per minute and 10 about 20 MB; `planner plan` estimates the mission's.
    #[serde(default = "sparse")]
    pub depth_image_every: u32,
}

/// One depth image in ten: what a yard's disk can take over a day of plates; every frame
/// (`planner replay`'s exact comparison) is an explicit choice.
fn sparse() -> u32 {
    10
}

impl Default for RecordingFile {
    fn default() -> Self {
        RecordingFile {
            depth_image_every: sparse(),
        }
    }
}

/// The report header an inspector signs.
#[derive(Debug, Clone, Default, Deserialize, JsonSchema, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct ReportFile {
    /// Report number.
    #[serde(default, deserialize_with = "super::text::optional")]
    pub report_id: Option<String>,
    /// Site or yard.
    #[serde(default, deserialize_with = "super::text::optional")]
    pub site: Option<String>,
    /// Customer.
    #[serde(default, deserialize_with = "super::text::optional")]
    pub customer: Option<String>,
    /// Purchase order.
    #[serde(default, deserialize_with = "super::text::optional")]
    pub purchase_order: Option<String>,
    /// UT standard with edition, e.g. "EN 10160:1999".
    #[serde(default, deserialize_with = "super::text::optional")]
    pub standard_edition: Option<String>,
    /// Procedure identifier.
    #[serde(default, deserialize_with = "super::text::optional")]
    pub procedure: Option<String>,
    /// Mill certificate number.
    #[serde(default, deserialize_with = "super::text::optional")]
    pub certificate_number: Option<String>,
    /// Rolling direction relative to the plate frame, e.g. "along X".
    #[serde(default, deserialize_with = "super::text::optional")]
    pub rolling_direction: Option<String>,
    /// Probe type, e.g. "twin-crystal".
    #[serde(default, deserialize_with = "super::text::optional")]
    pub probe_type: Option<String>,
    /// Probe frequency, MHz.
    pub probe_frequency_mhz: Option<f64>,
    /// Probe size, mm.
    pub probe_size_mm: Option<f64>,
    /// Couplant.
    #[serde(default, deserialize_with = "super::text::optional")]
    pub couplant: Option<String>,
    /// Operator's name.
    #[serde(default, deserialize_with = "super::text::optional")]
    pub operator: Option<String>,
    /// Operator's certification scheme, e.g. "PCN" or "ISO 9712".
    #[serde(default, deserialize_with = "super::text::optional")]
    pub certification_scheme: Option<String>,
    /// Operator's certification level.
    #[serde(default, deserialize_with = "super::text::optional")]
    pub certification_level: Option<String>,
    /// Operator's certificate number.
    #[serde(default, deserialize_with = "super::text::optional")]
    pub certification_number: Option<String>,
    /// The flaw detector: make, model and serial, e.g. "Olympus EPOCH 650, s/n 123456".
    #[serde(default, deserialize_with = "super::text::optional")]
    pub instrument: Option<String>,
    /// The probe: make, model and serial.
    #[serde(default, deserialize_with = "super::text::optional")]
    pub probe: Option<String>,
    /// The calibration or reference block, e.g. "EN ISO 2400 block 1, s/n 88".
    #[serde(default, deserialize_with = "super::text::optional")]
    pub calibration_block: Option<String>,
    /// Reference sensitivity (gain on the reference reflector), dB.
    pub reference_sensitivity_db: Option<f64>,
    /// Scanning sensitivity, dB (the reference plus the transfer correction and scanning gain).
    pub scanning_level_db: Option<f64>,
    /// Recording level, e.g. "50 % of the reference echo" or "DGS 5 mm".
    #[serde(default, deserialize_with = "super::text::optional")]
    pub recording_level: Option<String>,
    /// Surface condition, e.g. "as rolled, mill scale, dry".
    #[serde(default, deserialize_with = "super::text::optional")]
    pub surface_condition: Option<String>,
}

/// The requirement a run is evaluated against.
#[derive(Debug, Clone, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AcceptanceFile {
    /// `en10160` (default for the en10160 pattern), `a578` (default for the astm patterns) or
    /// `a435`; receipt-grid defaults to en10160.
    pub standard: Option<AcceptanceStandard>,
    /// EN 10160: the classes required, body/edge, e.g. `S2/E3` (default `S1/E1`).
    #[serde(default, deserialize_with = "super::text::optional")]
    pub class: Option<String>,
    /// A578: acceptance level `A`, `B` (default) or `C`.
    #[serde(default, deserialize_with = "super::text::optional")]
    pub level: Option<String>,
    /// Back-wall loss counted as complete, percent (default 95).
    pub complete_loss_percent: Option<f64>,
    /// EN 10160 window counting: `centroid` (default) or `overlap`.
    pub counting: Option<CountingFile>,
    /// EN 10160 window placement: `edges` (slid inside the plate, sides along its edges;
    /// default) or `free` (anywhere, sides along the edges).
    pub window: Option<WindowFile>,
    /// Gauge readings may lie this far below nominal, mm (default 0.3).
    pub thickness_minus_mm: Option<f64>,
    /// Gauge readings may lie this far above nominal, mm (default 1.0).
    pub thickness_plus_mm: Option<f64>,
    /// Scan around each indication found, during the run, to size it across the lines (ASTM
    /// A578 §7.3; default on, whatever the standard: off leaves indications seen on one line
    /// unsized, and the verdict not evaluated).
    pub follow_up: Option<bool>,
    /// Discontinuities whose sized outlines lie closer than this are one indication, mm
    /// (default 0: only samples next to each other are grouped). The standards' own grouping
    /// rules are not verified here, so none is assumed: give your order's or procedure's.
    pub group_within_mm: Option<f64>,
}

/// Standards a run can be evaluated against.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum AcceptanceStandard {
    /// EN 10160 classes.
    En10160,
    /// ASTM A578 levels.
    A578,
    /// ASTM A435.
    A435,
}

/// Window placement for EN 10160.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum WindowFile {
    /// Inside the plate, aligned to its edges.
    Edges,
    /// Anywhere.
    Free,
}

/// Window counting for EN 10160.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum CountingFile {
    /// By centre.
    Centroid,
    /// By any overlap.
    Overlap,
}

/// The simulated world the `sim`, `sim-ut` and `sim` camera back ends share.
#[derive(Debug, Clone, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SimulationFile {
    /// Seed of every random draw (default 1): the same seed gives the same run.
    pub seed: Option<u64>,
    /// Depth noise profile (default `steel-240lux`; also steel-2lux, steel-886lux,
    /// steel-1708lux, paper-210lux, aluminium-218lux, exact).
    #[serde(default, deserialize_with = "super::text::optional")]
    pub profile: Option<String>,
    /// True camera pitch minus the mount's, degrees (default 0.5).
    pub pitch_error_deg: Option<f64>,
    /// True camera roll minus the mount's, degrees (default -0.3).
    pub roll_error_deg: Option<f64>,
    /// True camera position minus the mount's, to the crawler's left, mm (default 0): a mount
    /// measured with a tape is a millimetre or two off.
    pub camera_offset_error_mm: Option<f64>,
    /// Radius of the plate's rounded top edges, mm (default 0: a sharp cut edge; as-rolled
    /// mill edges are rounded).
    pub edge_radius_mm: Option<f64>,
    /// Bow along the plate's length: its middle this far above the line between its ends, mm
    /// (default 0; negative sags).
    pub bow_mm: Option<f64>,
    /// The camera's shake while driving: each frame's yaw, pitch and roll off the mount by this
    /// much, degrees (standard deviation per axis, drawn per frame; default 0.23, fitted to the
    /// paper's skew error driving, Section IV.B; 0 for none).
    pub vibration_deg: Option<f64>,
    /// Right motor faster than left, percent (default 1).
    pub motor_mismatch_percent: Option<f64>,
    /// Standard deviation of wheel slip per tick, percent (default 0.5).
    pub slip_percent: Option<f64>,
    /// Amplitude of the smooth variation of the plate's thickness about nominal, mm (default 0.1).
    pub thickness_variation_mm: Option<f64>,
    /// Flaws in the plate.
    pub defects: Option<Vec<DefectFile>>,
    /// Fault injection: frames come back empty from this time on, s.
    pub blank_frames_after_s: Option<f64>,
    /// Fault injection: the drive stops answering from this time on, s.
    pub drive_silent_after_s: Option<f64>,
    /// When the simulated run starts, UTC, `YYYY-MM-DDTHH:MM:SSZ` (default
    /// 2026-01-01T00:00:00Z): its recording's clock, fixed so that identical runs record
    /// identical files.
    #[serde(default, deserialize_with = "super::text::optional")]
    pub start_utc: Option<String>,
}

/// A flaw in the simulated plate.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DefectFile {
    /// `lamination` or `inclusion`.
    pub kind: DefectKindFile,
    /// Centre X, mm.
    pub x_mm: f64,
    /// Centre Y, mm.
    pub y_mm: f64,
    /// Diameter, mm.
    pub diameter_mm: f64,
    /// Depth below the top surface, mm.
    pub depth_mm: f64,
}

/// Kinds of simulated flaw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum DefectKindFile {
    /// A planar separation: strong echo, back wall lost.
    Lamination,
    /// A small inclusion: an echo, most of the back wall kept.
    Inclusion,
}

/// How the executor fuses odometry and edge estimates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FusionMode {
    /// A Kalman filter over the edge-relative state, predicting with odometry.
    Kalman,
    /// Steer on the raw estimates, as the paper did.
    Off,
}

/// The plate as delivered.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PlateFile {
    /// The plate's identifier (as stamped or on the mill certificate).
    #[serde(deserialize_with = "super::text::required")]
    pub id: String,
    /// Length along the plate frame's X axis, mm (the longer side).
    pub length_mm: f64,
    /// Width along the plate frame's Y axis, mm.
    pub width_mm: f64,
    /// Nominal thickness, mm.
    pub thickness_mm: f64,
    /// Material.
    pub material: Material,
    /// Steel grade, e.g. S355J2+N.
    #[serde(default, deserialize_with = "super::text::optional")]
    pub grade: Option<String>,
    /// Heat (cast) number from the mill certificate.
    #[serde(default, deserialize_with = "super::text::optional")]
    pub heat_number: Option<String>,
    /// The corner marked on the plate as its datum, named in the plate frame (whose origin,
    /// south-west, is where the mission starts): the report gives positions from it. Default
    /// `south-west`.
    pub datum_corner: Option<Corner>,
}

/// The pattern presets. Each preset takes only its own parameters; see `PatternFile`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Preset {
    /// Line scans along the length at ratios of the width, edge lines, gauges at crossings.
    ReceiptGrid,
    /// ASTM A435/A578 grid: perpendicular lines on 225 mm centres plus edge paths.
    AstmA435Grid,
    /// ASTM A435/A578 parallel paths transverse to the major axis on ≤ 100 mm centres.
    AstmA435Transverse,
    /// ASTM A435/A578 parallel paths along the major axis on ≤ 75 mm centres.
    AstmA435Longitudinal,
    /// EN 10160: edge zones on every edge plus body lines at a required spacing.
    En10160,
    /// Spot thickness gauges only, on the `gauges:` grid (required): a thickness survey with
    /// a gauge that takes no line scans. It scans nothing, so no scanning standard is met.
    GaugeSurvey,
}

impl Preset {
    /// The name used in files and messages.
    pub fn name(self) -> &'static str {
        match self {
            Preset::ReceiptGrid => "receipt-grid",
            Preset::AstmA435Grid => "astm-a435-grid",
            Preset::AstmA435Transverse => "astm-a435-transverse",
            Preset::AstmA435Longitudinal => "astm-a435-longitudinal",
            Preset::En10160 => "en10160",
            Preset::GaugeSurvey => "gauge-survey",
        }
    }
}

/// Where ASTM grid lines are measured from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum GridOrigin {
    /// Lines placed symmetrically about the plate centre.
    Centre,
    /// Lines counted from the plate frame's origin corner.
    Corner,
}

/// Which ASTM standard an ASTM preset is run under (same geometry, different scope).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum AstmStandard {
    /// ASTM A435/A435M, straight-beam UT of steel plates.
    A435,
    /// ASTM A578/A578M, straight-beam UT of plain and clad steel plates.
    A578,
}

/// Direction of EN 10160 body lines.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum BodyDirection {
    /// Along the plate's length (X).
    Longitudinal,
    /// Across the plate (Y).
    Transverse,
}

/// The inspection pattern. `preset` picks the geometry; the other fields are that preset's
/// parameters (a parameter another preset uses is an error). `gauges`, `edge_band_mm` and
/// `min_coverage_percent` apply to every preset.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PatternFile {
    /// The preset.
    pub preset: Preset,
    /// receipt-grid: positions of the body lines as ratios of the width, each in (0, 1)
    /// (default [0.25, 0.5, 0.75]).
    pub line_ratios: Option<Vec<f64>>,
    /// receipt-grid: offset of the edge lines from each long edge, mm (default 50).
    pub edge_offset_mm: Option<f64>,
    /// receipt-grid: gauges where the scan lines cross lines at these ratios of the length,
    /// each in (0, 1) (default [0.25, 0.5, 0.75]; empty for none).
    pub gauge_ratios: Option<Vec<f64>>,
    /// astm-*: line spacing, mm (grid default and maximum 225; transverse ≤ 100, default 100;
    /// longitudinal ≤ 75, default 75).
    pub spacing_mm: Option<f64>,
    /// astm-a435-grid: measure the grid from the plate `centre` (default) or the origin `corner`.
    pub origin: Option<GridOrigin>,
    /// astm-*: offset of the path along every edge, mm, at most 50 (default 50).
    pub edge_path_offset_mm: Option<f64>,
    /// astm-*: the standard whose scope applies, `a435` (default) or `a578`.
    pub standard: Option<AstmStandard>,
    /// en10160: width of the edge zone, mm (default by thickness: 50 below 50 mm, 75 from 50 to
    /// 100 mm, 100 above; unverified, override as the order requires).
    pub edge_zone_mm: Option<f64>,
    /// en10160: spacing of the body lines, mm. Required: the standard's figure is not verified.
    pub body_spacing_mm: Option<f64>,
    /// en10160: direction of the body lines, `longitudinal` (default) or `transverse`.
    pub body_direction: Option<BodyDirection>,
    /// Width of the band along each edge whose coverage is reported, mm (default: the
    /// en10160 edge zone; 50 for astm-*; twice `edge_offset_mm` for receipt-grid).
    pub edge_band_mm: Option<f64>,
    /// Extra spot gauges on a regular grid.
    pub gauges: Option<GaugeGridFile>,
    /// The least fraction of the plate area the scans must cover, percent (default none).
    pub min_coverage_percent: Option<f64>,
}

/// A regular grid of spot gauges: give either `spacing_mm` or `counts`.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GaugeGridFile {
    /// Spacing along X and Y, mm: one number for both, or `[x, y]`.
    pub spacing_mm: Option<OneOrTwo>,
    /// Number of gauges along X and Y: `[nx, ny]`.
    pub counts: Option<[u32; 2]>,
    /// Distance of the outermost gauges from the edges, mm (default 100).
    pub margin_mm: Option<f64>,
}

/// One number for both axes, or one per axis.
#[derive(Debug, Clone, Copy, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum OneOrTwo {
    /// The same value along X and Y.
    One(f64),
    /// `[x, y]`.
    Two([f64; 2]),
}

impl OneOrTwo {
    /// The value along X and along Y.
    pub fn pair(self) -> [f64; 2] {
        match self {
            OneOrTwo::One(v) => [v, v],
            OneOrTwo::Two(p) => p,
        }
    }
}

/// The crawler's geometry.
#[derive(Debug, Clone, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CrawlerFile {
    /// Name of the crawler model, for reports (default "scorpion-2").
    #[serde(default, deserialize_with = "super::text::optional")]
    pub model: Option<String>,
    /// Length of the footprint along crawler x, centred on the origin, mm (default 280).
    pub footprint_length_mm: Option<f64>,
    /// Width of the footprint along crawler y, centred on the origin, mm (default 220).
    pub footprint_width_mm: Option<f64>,
    /// Distance between the left and right wheel contact lines, mm (default 200).
    pub track_width_mm: Option<f64>,
    /// Wheel radius, mm (default 30).
    pub wheel_radius_mm: Option<f64>,
    /// Encoder counts per wheel revolution (default 1024).
    pub encoder_counts_per_rev: Option<u32>,
    /// Highest wheel speed the drive accepts, mm/s (default 100).
    pub max_speed_mm_s: Option<f64>,
    /// Points of the crawler beyond its footprint that must stay clear of the edges like its
    /// corners (a mast, a cable boom), `[x, y]` in mm in the crawler frame (x forward, y left).
    /// Not the probe: it scans the edge zones, its arm overhangs the edge by design.
    #[serde(default)]
    pub outline_mm: Vec<[f64; 2]>,
    /// The depth camera.
    pub camera: Option<CameraFile>,
}

/// The depth camera: its stream and where it is mounted.
#[derive(Debug, Clone, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CameraFile {
    /// Depth stream intrinsics (default: D435i at 848×480, fx = fy = 426, centred).
    /// A live camera reports its own; these are what the planner plans with.
    pub intrinsics: Option<IntrinsicsFile>,
    /// Mount (default x 50, y 0, z 300 mm, pitch 30°, roll 0°, yaw 0°).
    pub mount: Option<MountFile>,
    /// Furthest depth the localizer trusts, mm (default 2000, where the D435 depth error stays
    /// within 35 mm).
    pub max_range_mm: Option<f64>,
    /// How far this camera sees a plate reach beyond its edges, px, as `planner calibrate`
    /// measured it (its `edge_bleed` block); the depth-edge localizer takes it off.
    pub edge_bleed: Option<planner_depth_edge::EdgeBleed>,
}

/// Pinhole intrinsics in the RealSense SDK's shape.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct IntrinsicsFile {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Focal length u, pixels.
    pub fx: f64,
    /// Focal length v, pixels.
    pub fy: f64,
    /// Principal point u, pixels.
    pub ppx: f64,
    /// Principal point v, pixels.
    pub ppy: f64,
    /// Metres per depth unit (default 0.001).
    pub depth_scale: Option<f64>,
}

/// Where the camera's optical centre sits in the crawler frame, and how it is turned.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MountFile {
    /// Forward of the crawler origin, mm.
    pub x_mm: f64,
    /// Left of the crawler origin, mm.
    pub y_mm: f64,
    /// Above the plate surface, mm.
    pub z_mm: f64,
    /// Pitch, degrees; positive looks down.
    pub pitch_deg: f64,
    /// Roll, degrees (default 0).
    pub roll_deg: Option<f64>,
    /// Yaw, degrees; positive looks left (default 0).
    pub yaw_deg: Option<f64>,
}

/// A plugin slot: which plugin and the free configuration handed to it.
#[derive(Debug, Clone, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PluginFile {
    /// A built-in plugin's name, or a path to a plugin library.
    #[serde(default, deserialize_with = "super::text::optional")]
    pub plugin: Option<String>,
    /// Configuration handed to the plugin as is; the plugin validates it.
    pub config: Option<serde_json::Value>,
}

/// A frame source: a name, a frame-source library with its settings, or the RealSense camera
/// with its settings.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum SourceFile {
    /// `sim`, or a frame-source plugin library by name or path (no settings).
    Named(String),
    /// A frame-source plugin library and the settings handed to it:
    /// `{plugin: libpng_replay.so, config: {folder: frames, ...}}`.
    Plugin {
        /// The library, by name or path.
        plugin: String,
        /// Its settings, handed over as JSON; the plugin validates them.
        #[serde(default)]
        config: Option<serde_json::Value>,
    },
    /// The RealSense camera (`realsense: {}` for the first camera at 848×480, 30 Hz).
    Realsense {
        /// Its settings.
        realsense: planner_realsense::RealsenseConfig,
    },
}

/// The localization slot, plus what the planner needs to know of where the localizer looks.
#[derive(Debug, Clone, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LocalizationFile {
    /// A built-in plugin's name, or a path to a plugin library (default `depth-edge`).
    #[serde(default, deserialize_with = "super::text::optional")]
    pub plugin: Option<String>,
    /// Configuration handed to the plugin as is.
    pub config: Option<serde_json::Value>,
    /// Where depth frames come from: `sim` (default, the simulator's camera), a frame-source
    /// plugin library by name or path, or `{realsense: {...}}` (a D435/D435i, live or a `.bag`).
    pub source: Option<SourceFile>,
    /// Nearest start of the parallel-edge raster ahead of the crawler origin, mm (default 270,
    /// the paper's Table 3). The planner moves it forward on legs far from their edge.
    pub raster_start_mm: Option<f64>,
    /// Length of the parallel-edge raster along crawler x, mm (default 600: 100 segments of 6 mm).
    pub raster_length_mm: Option<f64>,
    /// Largest distance from the followed edge the planner will plan with, mm (default: derived
    /// from the camera: the edge stays in view over the raster within the camera's range).
    pub reach_mm: Option<f64>,
    /// Longest stretch a leg may drive with no edge in view, holding heading on odometry, mm
    /// (default 1000).
    pub max_dead_reckoning_mm: Option<f64>,
}

/// The probe slot and its geometry.
#[derive(Debug, Clone, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ProbeFile {
    /// A built-in plugin's name, or a path to a plugin library (default `sim-ut`).
    #[serde(default, deserialize_with = "super::text::optional")]
    pub plugin: Option<String>,
    /// Configuration handed to the plugin as is.
    pub config: Option<serde_json::Value>,
    /// Width of the strip one pass of the probe covers, mm: at most the beam's −6 dB width at
    /// every depth of the plate (default: that width).
    pub footprint_width_mm: Option<f64>,
    /// The probe's centre frequency, MHz (default 2.25, the search unit of ASTM A435/A578).
    pub frequency_mhz: Option<f64>,
    /// The element's diameter (or side), mm (default 25, 1 in).
    pub element_mm: Option<f64>,
    /// Focal depth in the plate, mm, for a twin-crystal or focused probe (default: none, a flat
    /// element).
    pub focal_depth_mm: Option<f64>,
    /// Line spacing of the raster that sizes an indication across the scan lines, mm (default
    /// and most: half the strip, so that two lines fall within the beam; at most 15 by default).
    pub follow_up_index_mm: Option<f64>,
    /// The flaw detector's gate, percent of the full back-wall echo: weaker echoes are not
    /// reported (default 5, 2.5 times the simulator's noise).
    pub gate_percent: Option<f64>,
    /// Probe centre forward of the crawler origin, mm (default 0).
    pub x_mm: Option<f64>,
    /// Probe centre left of the crawler origin, mm; negative is an arm on the right (default 0).
    pub y_mm: Option<f64>,
    /// Time to take one spot-gauge reading, s (default 3).
    pub gauge_dwell_s: Option<f64>,
}

/// The paper's target-system steering (Section III.C).
#[derive(Debug, Clone, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ControlFile {
    /// Target look-ahead T_x, mm (default 150).
    pub lookahead_mm: Option<f64>,
    /// Set wheel speed v_s, mm/s (default 40).
    pub set_speed_mm_s: Option<f64>,
    /// Proportional gain K_p, (mm/s) per degree of heading error (default 15).
    pub kp_mm_s_per_deg: Option<f64>,
    /// Control loop rate, Hz (default 10).
    pub rate_hz: Option<f64>,
    /// Time allowed after each pivot turn to settle and re-acquire the edge, s (default 2).
    pub turn_settle_s: Option<f64>,
    /// `kalman` (default) or `off` (the paper: steer on raw estimates).
    pub fusion: Option<FusionMode>,
    /// Wheel slip the Kalman filter allows for in its odometry, percent of the distance driven
    /// (default 1): a property of the crawler on the plate, whatever the simulator does.
    pub odometry_slip_percent: Option<f64>,
}

/// Limits the executor enforces whatever the plan says.
#[derive(Debug, Clone, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SafetyFile {
    /// Least distance between the crawler's footprint and any plate edge, mm (default 20).
    pub min_edge_clearance_mm: Option<f64>,
    /// Consecutive refused frames before the crawler slows to half speed (default 5).
    pub slow_after_refused_frames: Option<u32>,
    /// Consecutive refused frames before the crawler stops (default 15).
    pub stop_after_refused_frames: Option<u32>,
    /// The control loop must run within this many ms, else the crawler stops (default 500).
    pub watchdog_ms: Option<f64>,
}

/// Where the crawler is put down. The plate frame's origin is the corner where the mission
/// starts (CONVENTIONS), so the crawler starts beside the `south` edge heading east or beside
/// the `west` edge heading north.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StartFile {
    /// The start corner; the plate frame's origin (default and only value: `south-west`).
    pub corner: Option<Corner>,
    /// The edge the crawler is put down beside: `south` (heading east) or `west` (heading north).
    pub edge: sdk::PlateEdge,
    /// Distance from the crawler origin to that edge, mm.
    pub offset_mm: f64,
    /// Distance from the crawler origin to the edge ahead, mm.
    pub distance_to_edge_ahead_mm: f64,
    /// How far the crawler was set down askew, degrees CCW (default 0; used by the simulator).
    pub skew_deg: Option<f64>,
}

/// A plate corner, named by the two edges that meet there.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, JsonSchema, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Corner {
    /// Where south and west meet: the plate frame's origin.
    #[default]
    SouthWest,
    /// Where south and east meet.
    SouthEast,
    /// Where north and east meet.
    NorthEast,
    /// Where north and west meet.
    NorthWest,
}

impl Corner {
    /// `south-west`, …
    pub fn name(self) -> &'static str {
        match self {
            Corner::SouthWest => "south-west",
            Corner::SouthEast => "south-east",
            Corner::NorthEast => "north-east",
            Corner::NorthWest => "north-west",
        }
    }
}

use planner_sdk as sdk;
