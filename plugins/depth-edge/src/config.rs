//! The plugin's settings, from the mission's `config:` map (millimetres and degrees).
//! Table 3's values are the defaults.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Which edge extraction to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, JsonSchema, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    /// Row and column scans with support checks, edges placed on the levelled plate plane,
    /// a robust weighted line fit, and refusal when the figures say the answer is doubtful.
    #[default]
    Robust,
    /// The paper's raster (Section III.B): the outermost occupied section of each segment
    /// followed by an empty one, averaged in two halves.
    Paper,
}

/// Settings of the depth-edge localizer.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// Edge extraction mode.
    pub mode: Mode,
    /// Parallel edge: start of the raster along crawler x, mm (Table 3: 270). A leg may move it.
    pub raster_start_mm: f64,
    /// Parallel edge: segment width along x, mm (6).
    pub segment_mm: f64,
    /// Parallel edge: number of segments (100).
    pub segments: usize,
    /// Parallel edge (paper mode): section width outward, mm (Table 3: 0.05 m; the text's
    /// "5 mm" cannot be meant, since its loop over ten sections must reach an edge 200 mm
    /// away).
    pub section_mm: f64,
    /// Parallel edge (paper mode): sections outward (the algorithm's n = 1:10).
    pub sections: usize,
    /// Parallel edge: how far out to search when there is no previous estimate, mm.
    pub lateral_range_mm: f64,
    /// Robust mode: half-width of the search band around the predicted edge, mm.
    pub search_mm: f64,
    /// Edge ahead: start of its raster across the crawler's axis, mm (Table 3: −100).
    pub perpendicular_start_mm: f64,
    /// Edge ahead: segment width, mm (20 mm in Table 3's units, read as 2 mm × 100 segments).
    pub perpendicular_segment_mm: f64,
    /// Edge ahead: number of segments (100).
    pub perpendicular_segments: usize,
    /// Edge ahead: half-width of the window around the previous estimate, mm (100).
    pub perpendicular_range_mm: f64,
    /// Edge ahead (robust mode): how far either side of the crawler's axis it is looked for,
    /// mm (never closer than 30 mm to the followed edge).
    pub ahead_half_width_mm: f64,
    /// Edge ahead (robust mode): largest standard error of its distance, mm, beyond which it
    /// is not reported.
    pub max_ahead_error_mm: f64,
    /// Furthest depth trusted, mm.
    pub max_range_mm: f64,
    /// Largest plate tilt from the nominal mount accepted, degrees (the mount may be ±2° in
    /// pitch and ±1° in roll off; more means the plane found is not the plate).
    pub max_tilt_deg: f64,
    /// Fewest edge points for an estimate.
    pub min_edge_points: usize,
    /// Fewest edge points for a distance to the edge ahead.
    pub min_ahead_points: usize,
    /// Largest RMS residual of the edge line, mm.
    pub max_line_residual_mm: f64,
    /// Robust mode: largest standard error of the distance to the followed edge, mm, beyond
    /// which the frame is refused as no evidence at all. Every answer carries its standard
    /// errors and stays within 4 of them of the truth (measured on the calibrated profiles:
    /// within 20 mm wherever they are under 5 mm); a body line a metre off the edge has
    /// single frames good to some tens of millimetres, which the fusion weighs as such.
    pub max_edge_sigma_mm: f64,
    /// Largest fraction of pixels with no depth in the scanned region.
    pub max_missing_fraction: f64,
    /// Least fraction of edge points that must agree with the line.
    pub min_inlier_fraction: f64,
    /// How far the camera sees the plate reach beyond its edges (robust mode takes it off):
    /// measured once with `planner calibrate`, usually given in the camera file.
    pub edge_bleed: crate::EdgeBleed,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            mode: Mode::Robust,
            raster_start_mm: 270.0,
            segment_mm: 6.0,
            segments: 100,
            section_mm: 50.0,
            sections: 10,
            lateral_range_mm: 1500.0,
            search_mm: 120.0,
            perpendicular_start_mm: -100.0,
            perpendicular_segment_mm: 2.0,
            perpendicular_segments: 100,
            perpendicular_range_mm: 100.0,
            ahead_half_width_mm: 350.0,
            max_ahead_error_mm: 3.0,
            max_range_mm: 2000.0,
            max_tilt_deg: 5.0,
            min_edge_points: 40,
            min_ahead_points: 20,
            max_line_residual_mm: 3.0,
            max_edge_sigma_mm: 60.0,
            max_missing_fraction: 0.3,
            min_inlier_fraction: 0.6,
            edge_bleed: crate::EdgeBleed::default(),
        }
    }
}

impl Config {
    /// Parses the `config:` map given as JSON text (an empty text means every default).
    pub fn from_json(text: &str) -> Result<Config, String> {
        let c: Config = if text.trim().is_empty() || text.trim() == "null" {
            Config::default()
        } else {
            serde_json::from_str(text).map_err(|e| e.to_string())?
        };
        c.check()?;
        Ok(c)
    }

    /// Checks the values (NaN-safe), naming the field.
    pub fn check(&self) -> Result<(), String> {
        let positive = [
            ("raster_start_mm", self.raster_start_mm),
            ("segment_mm", self.segment_mm),
            ("section_mm", self.section_mm),
            ("lateral_range_mm", self.lateral_range_mm),
            ("search_mm", self.search_mm),
            ("perpendicular_segment_mm", self.perpendicular_segment_mm),
            ("perpendicular_range_mm", self.perpendicular_range_mm),
            ("ahead_half_width_mm", self.ahead_half_width_mm),
            ("max_ahead_error_mm", self.max_ahead_error_mm),
            ("max_range_mm", self.max_range_mm),
            ("max_tilt_deg", self.max_tilt_deg),
            ("max_line_residual_mm", self.max_line_residual_mm),
            ("max_edge_sigma_mm", self.max_edge_sigma_mm),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} = {v}: must be a positive number"));
            }
        }
        if !self.perpendicular_start_mm.is_finite() {
            return Err(format!(
                "perpendicular_start_mm = {}: must be a finite number",
                self.perpendicular_start_mm
            ));
        }
        for (name, v) in [
            ("max_missing_fraction", self.max_missing_fraction),
            ("min_inlier_fraction", self.min_inlier_fraction),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(format!("{name} = {v}: must lie in [0, 1]"));
            }
        }
        if self.segments == 0
            || self.sections < 2
            || self.perpendicular_segments == 0
            || self.min_edge_points < 2
            || self.min_ahead_points < 2
        {
            return Err("segments, perpendicular_segments must be at least 1, sections at least 2 and min_edge_points, min_ahead_points at least 2".into());
        }
        self.edge_bleed.check()
    }
}
