//! The resolved mission: every default applied, presets expanded into parameters, SI units.
//!
//! This is what the planner and the executor work from; nothing here is optional unless the
//! mission really leaves it open.

use super::file::{AstmStandard, BodyDirection, GridOrigin, Material, Preset};
use planner_sdk::beam::Beam;
use planner_sdk::math::Real;
use planner_sdk::{CameraMount, Intrinsics, PlateEdge, Pose2, Travel};
use serde::Serialize;

/// A mission ready to plan.
#[derive(Debug, Clone, Serialize)]
pub struct Mission {
    /// The mission's name.
    pub name: String,
    /// The folder of the mission file (plugin paths are relative to it).
    #[serde(skip)]
    pub dir: Option<std::path::PathBuf>,
    /// Free text.
    pub description: Option<String>,
    /// The plate.
    pub plate: Plate,
    /// The pattern and its shared options.
    pub pattern: PatternSpec,
    /// The crawler.
    pub crawler: Crawler,
    /// Localization back end and reach.
    pub localization: LocalizationSpec,
    /// Drive back end.
    pub drive: PluginRef,
    /// Probe back end and geometry.
    pub probe: Probe,
    /// Steering.
    pub control: Control,
    /// Safety limits.
    pub safety: Safety,
    /// Start pose.
    pub start: Start,
    /// The simulated world.
    pub simulation: Simulation,
    /// What the plate must meet.
    #[serde(skip)]
    pub acceptance: planner_standards::Criteria,
    /// The report's header.
    pub report: super::file::ReportFile,
    /// The run recording's settings.
    pub recording: super::file::RecordingFile,
}

impl Mission {
    /// A RealSense configuration of this mission with its files taken relative to the
    /// mission's folder.
    pub fn in_folder(
        &self,
        cfg: &planner_realsense::RealsenseConfig,
    ) -> planner_realsense::RealsenseConfig {
        match &self.dir {
            Some(d) => cfg.clone().relative_to(d),
            None => cfg.clone(),
        }
    }
}

/// The simulated world, SI units.
#[derive(Debug, Clone, Serialize)]
pub struct Simulation {
    /// Seed.
    pub seed: u64,
    /// Noise profile name.
    pub profile: String,
    /// True pitch minus nominal, radians.
    pub pitch_error: Real,
    /// True roll minus nominal, radians.
    pub roll_error: Real,
    /// True camera position minus nominal, to the crawler's left, m.
    pub camera_offset_error: Real,
    /// Radius of the plate's rounded top edges, m.
    pub edge_radius: Real,
    /// Bow along the plate's length, m.
    pub bow: Real,
    /// The camera's shake while driving, radians (standard deviation per axis and frame).
    pub vibration: Real,
    /// Right motor faster than left, fraction.
    pub motor_mismatch: Real,
    /// Wheel slip standard deviation, fraction.
    pub slip: Real,
    /// Thickness variation amplitude, m.
    pub thickness_variation: Real,
    /// Flaws.
    pub defects: Vec<SimDefect>,
    /// Frames blank from this time, s.
    pub blank_frames_after: Option<Real>,
    /// Drive silent from this time, s.
    pub drive_silent_after: Option<Real>,
    /// Unix time of the simulated run's start, ns (`simulation.start_utc`).
    pub start_unix_ns: u64,
}

/// A simulated flaw, m.
#[derive(Debug, Clone, Serialize)]
pub struct SimDefect {
    /// Lamination or inclusion.
    pub kind: super::file::DefectKindFile,
    /// Centre X, m.
    pub x: Real,
    /// Centre Y, m.
    pub y: Real,
    /// Diameter, m.
    pub diameter: Real,
    /// Depth below the top, m.
    pub depth: Real,
}

/// The plate, metres.
#[derive(Debug, Clone, Serialize)]
pub struct Plate {
    /// Identifier.
    pub id: String,
    /// Along X, m.
    pub length: Real,
    /// Along Y, m.
    pub width: Real,
    /// Nominal thickness, m.
    pub thickness: Real,
    /// Material.
    pub material: Material,
    /// Grade, if given.
    pub grade: Option<String>,
    /// Heat (cast) number, if given.
    pub heat_number: Option<String>,
    /// The corner marked as the plate's datum (the report's positions are from it).
    pub datum: super::file::Corner,
}

impl Plate {
    /// Plate-frame `(x, y)`, m, as distances from the datum corner along the length and the
    /// width, m.
    pub fn from_datum(&self, x: Real, y: Real) -> (Real, Real) {
        use super::file::Corner;
        match self.datum {
            Corner::SouthWest => (x, y),
            Corner::SouthEast => (self.length - x, y),
            Corner::NorthEast => (self.length - x, self.width - y),
            Corner::NorthWest => (x, self.width - y),
        }
    }

    /// Extent of the plate along a travel direction's axis, m.
    pub fn extent_along(&self, travel: Travel) -> Real {
        if travel.along_x() {
            self.length
        } else {
            self.width
        }
    }

    /// Extent across a travel direction's axis, m.
    pub fn extent_across(&self, travel: Travel) -> Real {
        if travel.along_x() {
            self.width
        } else {
            self.length
        }
    }

    /// Length of an edge, m.
    pub fn edge_length(&self, edge: PlateEdge) -> Real {
        if edge.runs_along_x() {
            self.length
        } else {
            self.width
        }
    }
}

/// The preset with its resolved parameters, metres.
#[derive(Debug, Clone, Serialize)]
#[serde(tag = "preset", rename_all = "kebab-case")]
pub enum Pattern {
    /// See `planner_plan::pattern::receipt_grid`.
    ReceiptGrid {
        /// Body lines at these ratios of the width.
        line_ratios: Vec<Real>,
        /// Edge lines at this offset from each long edge, m.
        edge_offset: Real,
        /// Gauge columns at these ratios of the length.
        gauge_ratios: Vec<Real>,
    },
    /// See `planner_plan::pattern::astm`.
    AstmA435Grid {
        /// Grid spacing, m.
        spacing: Real,
        /// Where the grid is measured from.
        origin: GridOrigin,
        /// Offset of the edge paths, m.
        edge_path_offset: Real,
        /// Standard whose scope applies.
        standard: AstmStandard,
    },
    /// See `planner_plan::pattern::astm`.
    AstmA435Transverse {
        /// Path spacing, m.
        spacing: Real,
        /// Offset of the edge paths, m.
        edge_path_offset: Real,
        /// Standard whose scope applies.
        standard: AstmStandard,
    },
    /// See `planner_plan::pattern::astm`.
    AstmA435Longitudinal {
        /// Path spacing, m.
        spacing: Real,
        /// Offset of the edge paths, m.
        edge_path_offset: Real,
        /// Standard whose scope applies.
        standard: AstmStandard,
    },
    /// See `planner_plan::pattern::en10160`.
    En10160 {
        /// Edge zone width, m.
        edge_zone: Real,
        /// Body line spacing, m.
        body_spacing: Real,
        /// Direction of the body lines.
        body_direction: BodyDirection,
    },
    /// Gauges only: the pattern's gauge grid, no lines.
    GaugeSurvey,
}

impl Pattern {
    /// The preset this came from.
    pub fn preset(&self) -> Preset {
        match self {
            Pattern::ReceiptGrid { .. } => Preset::ReceiptGrid,
            Pattern::AstmA435Grid { .. } => Preset::AstmA435Grid,
            Pattern::AstmA435Transverse { .. } => Preset::AstmA435Transverse,
            Pattern::AstmA435Longitudinal { .. } => Preset::AstmA435Longitudinal,
            Pattern::En10160 { .. } => Preset::En10160,
            Pattern::GaugeSurvey => Preset::GaugeSurvey,
        }
    }
}

/// The pattern plus the options every preset shares.
#[derive(Debug, Clone, Serialize)]
pub struct PatternSpec {
    /// The preset's geometry.
    pub pattern: Pattern,
    /// Extra gauge grid.
    pub gauges: Option<GaugeGrid>,
    /// Width of the edge bands whose coverage is reported, m.
    pub edge_band: Real,
    /// Least coverage of the plate area, fraction 0..1.
    pub min_coverage: Option<Real>,
}

/// A regular grid of gauges.
#[derive(Debug, Clone, Serialize)]
pub enum GaugeGrid {
    /// Spacing along X and Y, m.
    Spacing {
        /// [x, y] spacing, m.
        spacing: [Real; 2],
        /// Margin from the edges, m.
        margin: Real,
    },
    /// Counts along X and Y.
    Counts {
        /// [nx, ny].
        counts: [u32; 2],
        /// Margin from the edges, m.
        margin: Real,
    },
}

/// The depth camera as the planner models it.
#[derive(Debug, Clone, Serialize)]
pub struct Camera {
    /// Stream intrinsics.
    pub intrinsics: Intrinsics,
    /// Mount.
    pub mount: CameraMount,
    /// Furthest trusted depth, m.
    pub max_range: Real,
    /// How far the camera sees a plate reach beyond its edges (`planner calibrate`).
    pub edge_bleed: planner_depth_edge::EdgeBleed,
}

impl Camera {
    /// The camera as the localizer can use it on a plate `thickness` m thick: its range cut to
    /// where the plate still stands out of the floor in the depth noise.
    pub fn for_plate(&self, thickness: Real) -> Camera {
        let limit = planner_sdk::camera::plate_visible_to(thickness, self.intrinsics.fx);
        Camera {
            max_range: self.max_range.min(limit),
            ..self.clone()
        }
    }
}

/// The crawler, metres.
#[derive(Debug, Clone, Serialize)]
pub struct Crawler {
    /// Model name.
    pub model: String,
    /// Footprint along x, m, centred on the origin.
    pub footprint_length: Real,
    /// Footprint along y, m, centred on the origin.
    pub footprint_width: Real,
    /// Track width, m.
    pub track_width: Real,
    /// Wheel radius, m.
    pub wheel_radius: Real,
    /// Encoder counts per wheel revolution.
    pub encoder_counts_per_rev: u32,
    /// Highest wheel speed, m/s.
    pub max_speed: Real,
    /// Points beyond the footprint kept clear of the edges like its corners, crawler frame, m.
    pub outline: Vec<planner_sdk::math::Point2>,
    /// Camera.
    pub camera: Camera,
}

impl Crawler {
    /// Radius of the circle the footprint sweeps in a pivot turn about the origin, m.
    pub fn pivot_radius(&self) -> Real {
        0.5 * self.footprint_length.hypot(self.footprint_width)
    }
}

/// A plugin slot.
#[derive(Debug, Clone, Serialize)]
pub struct PluginRef {
    /// Built-in name or library path.
    pub plugin: String,
    /// The `config:` map as given (null when absent).
    pub config: serde_json::Value,
}

/// Where depth frames come from.
#[derive(Debug, Clone, Serialize, PartialEq)]
#[serde(rename_all = "snake_case")]
pub enum SourceSpec {
    /// The simulator's camera.
    Sim,
    /// A frame-source plugin library, by name or path, and its settings (null for none).
    Library {
        /// By name or path.
        name: String,
        /// Handed to the library as JSON.
        config: serde_json::Value,
    },
    /// A RealSense camera or recording (paths relative to the mission once loaded).
    Realsense(planner_realsense::RealsenseConfig),
}

impl SourceSpec {
    /// The source's name, for messages.
    pub fn name(&self) -> &str {
        match self {
            SourceSpec::Sim => "sim",
            SourceSpec::Library { name, .. } => name,
            SourceSpec::Realsense(_) => planner_realsense::NAME,
        }
    }
}

/// The localization slot and the planner's model of where it looks, metres.
#[derive(Debug, Clone, Serialize)]
pub struct LocalizationSpec {
    /// The plugin.
    pub plugin: PluginRef,
    /// Where the frames come from.
    pub source: SourceSpec,
    /// Nearest raster start, m.
    pub raster_start: Real,
    /// Raster length, m.
    pub raster_length: Real,
    /// Reach given in the mission, m (else derived from the camera).
    pub reach: Option<Real>,
    /// Longest dead-reckoned stretch, m.
    pub max_dead_reckoning: Real,
}

impl LocalizationSpec {
    /// Edge points the localizer needs for an estimate: the built-in one's `min_edge_points`
    /// (40 unless set); what a raster must offer in image rows.
    pub fn min_edge_points(&self) -> usize {
        let default = planner_depth_edge::Config::default().min_edge_points;
        if self.plugin.plugin != planner_depth_edge::NAME {
            return default;
        }
        self.plugin
            .config
            .get("min_edge_points")
            .and_then(|v| v.as_u64())
            .map_or(default, |n| n as usize)
    }
}

/// The probe slot and geometry, metres.
#[derive(Debug, Clone, Serialize)]
pub struct Probe {
    /// The plugin.
    pub plugin: PluginRef,
    /// Strip width of one pass, m.
    pub footprint_width: Real,
    /// The beam, in the plate's material.
    pub beam: Beam,
    /// Line spacing of a follow-up raster, m.
    pub follow_up_index: Real,
    /// The instrument's gate, of the full back wall (0..1).
    pub gate: Real,
    /// Probe centre forward of the origin, m.
    pub x: Real,
    /// Probe centre left of the origin, m.
    pub y: Real,
    /// Time per spot gauge, s.
    pub gauge_dwell: Real,
}

/// Steering, SI.
#[derive(Debug, Clone, Serialize)]
pub struct Control {
    /// T_x, m.
    pub lookahead: Real,
    /// v_s, m/s.
    pub set_speed: Real,
    /// K_p, (m/s) per radian.
    pub kp: Real,
    /// Loop rate, Hz.
    pub rate_hz: Real,
    /// Settling time after a pivot, s.
    pub turn_settle: Real,
    /// Wheel slip the fusion allows for, as a fraction of the distance driven.
    pub odometry_slip: Real,
    /// Fusion of odometry and edge estimates.
    pub fusion: super::file::FusionMode,
}

impl Control {
    /// Distance between successive line-scan samples at the set speed (one a tick), m.
    pub fn sample_spacing(&self) -> Real {
        self.set_speed / self.rate_hz
    }
}

/// Safety limits, SI.
#[derive(Debug, Clone, Serialize)]
pub struct Safety {
    /// Least footprint-to-edge distance, m.
    pub min_edge_clearance: Real,
    /// Refused frames before slowing.
    pub slow_after_refused_frames: u32,
    /// Refused frames before stopping.
    pub stop_after_refused_frames: u32,
    /// Control-loop watchdog, s.
    pub watchdog: Real,
}

/// Where the crawler starts.
#[derive(Debug, Clone, Serialize)]
pub struct Start {
    /// The edge it is put down beside.
    pub edge: PlateEdge,
    /// Its direction of travel.
    pub travel: Travel,
    /// Distance to that edge, m.
    pub offset: Real,
    /// Distance to the edge ahead, m.
    pub distance_to_edge_ahead: Real,
    /// The true pose in the plate frame (with the skew it was set down at).
    pub pose: Pose2,
}
