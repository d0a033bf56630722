//! The RealSense source's settings, as a mission's `localization.source: {realsense: {...}}`
//! or `planner localize --bag` gives them, and their checks (done before the SDK is touched: it
//! reports a missing file or an impossible stream only when the pipeline starts).

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Depth modes of the D435/D435i depth stream (width, height) and their frame rates.
pub const DEPTH_MODES: &[((u32, u32), &[u32])] = &[
    ((1280, 720), &[6, 15, 30]),
    ((848, 480), &[6, 15, 30, 60, 90]),
    ((640, 480), &[6, 15, 30, 60, 90]),
    ((640, 360), &[6, 15, 30, 60, 90]),
    ((480, 270), &[6, 15, 30, 60, 90]),
    ((424, 240), &[6, 15, 30, 60, 90]),
];

/// The RealSense post-processing blocks, applied in Intel's recommended order (decimation,
/// spatial, temporal, hole filling). Absent: not applied.
#[derive(Debug, Clone, Default, Serialize, Deserialize, JsonSchema, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PostProcessing {
    /// Decimation magnitude, 2–8 (the image shrinks by this factor; intrinsics follow).
    #[serde(default)]
    pub decimation: Option<u8>,
    /// Edge-preserving spatial filter.
    #[serde(default)]
    pub spatial: Option<Spatial>,
    /// Temporal filter.
    #[serde(default)]
    pub temporal: Option<Temporal>,
    /// Hole filling.
    #[serde(default)]
    pub hole_filling: Option<HoleFilling>,
}

/// Spatial filter settings (the SDK's defaults when absent).
#[derive(Debug, Clone, Default, Serialize, Deserialize, JsonSchema, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Spatial {
    /// Smooth alpha, 0.25–1.
    #[serde(default)]
    pub alpha: Option<f32>,
    /// Smooth delta, 1–50.
    #[serde(default)]
    pub delta: Option<f32>,
    /// Iterations, 1–5.
    #[serde(default)]
    pub magnitude: Option<f32>,
    /// Hole filling passes, 0–5.
    #[serde(default)]
    pub holes_fill: Option<f32>,
}

/// Temporal filter settings.
#[derive(Debug, Clone, Default, Serialize, Deserialize, JsonSchema, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Temporal {
    /// Smooth alpha, 0–1.
    #[serde(default)]
    pub alpha: Option<f32>,
    /// Smooth delta, 1–100.
    #[serde(default)]
    pub delta: Option<f32>,
    /// Persistence mode, 0–8.
    #[serde(default)]
    pub persistence: Option<f32>,
}

/// How holes are filled.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, JsonSchema, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum HoleFilling {
    /// From the pixel to the left.
    FillFromLeft,
    /// The farthest of the neighbours.
    FarthestFromAround,
    /// The nearest of the neighbours.
    NearestFromAround,
}

/// The RealSense frame source.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RealsenseConfig {
    /// The camera's serial number (default: the first D400 found).
    #[serde(default)]
    pub serial: Option<String>,
    /// Play back this recording (`.bag`) instead of a live camera; relative to the mission.
    #[serde(default)]
    pub file: Option<PathBuf>,
    /// Record the live stream to this `.bag` file as well; relative to the mission.
    #[serde(default)]
    pub record: Option<PathBuf>,
    /// Depth stream width, pixels.
    #[serde(default = "width")]
    pub width: u32,
    /// Depth stream height, pixels.
    #[serde(default = "height")]
    pub height: u32,
    /// Frame rate, Hz.
    #[serde(default = "fps")]
    pub fps: u32,
    /// Depth units to set on a live camera, m (the D435 default is 0.001).
    #[serde(default)]
    pub depth_units: Option<f64>,
    /// Post-processing blocks.
    #[serde(default)]
    pub post_processing: PostProcessing,
    /// A live camera that sends no frame for this long is lost, ms.
    #[serde(default = "frame_timeout_ms")]
    pub frame_timeout_ms: u32,
}

fn width() -> u32 {
    848
}
fn height() -> u32 {
    480
}
fn fps() -> u32 {
    30
}
fn frame_timeout_ms() -> u32 {
    1000
}

impl Default for RealsenseConfig {
    fn default() -> Self {
        RealsenseConfig {
            serial: None,
            file: None,
            record: None,
            width: width(),
            height: height(),
            fps: fps(),
            depth_units: None,
            post_processing: PostProcessing::default(),
            frame_timeout_ms: frame_timeout_ms(),
        }
    }
}

impl RealsenseConfig {
    /// A playback of `file` with every other setting at its default.
    pub fn playback(file: impl Into<PathBuf>) -> RealsenseConfig {
        RealsenseConfig {
            file: Some(file.into()),
            ..RealsenseConfig::default()
        }
    }

    /// Paths made relative to `dir` (the mission's folder).
    pub fn relative_to(mut self, dir: &Path) -> RealsenseConfig {
        for p in [&mut self.file, &mut self.record].into_iter().flatten() {
            if p.is_relative() {
                *p = dir.join(&*p);
            }
        }
        self
    }

    /// Checks the settings and, for a playback, that the file is there and is a recording.
    /// Messages name the field under `realsense.`.
    pub fn check(&self) -> Result<(), String> {
        if let Some(f) = &self.file {
            if self.record.is_some() {
                return Err(
                    "realsense.record: a playback cannot be recorded again; record a live camera"
                        .into(),
                );
            }
            if self.serial.is_some() {
                return Err("realsense.serial: a playback has no camera to choose".into());
            }
            if self.depth_units.is_some() {
                return Err(
                    "realsense.depth_units: a playback keeps the depth units it was recorded with"
                        .into(),
                );
            }
            let meta = std::fs::metadata(f)
                .map_err(|e| format!("realsense.file: {}: {e}", f.display()))?;
            if !meta.is_file() {
                return Err(format!("realsense.file: {}: not a file", f.display()));
            }
            let mut head = [0u8; 13];
            use std::io::Read;
            let n = std::fs::File::open(f)
                .and_then(|mut r| r.read(&mut head))
                .map_err(|e| format!("realsense.file: {}: {e}", f.display()))?;
            // A RealSense .bag is a ROS bag, version 2.0.
            if n < 13 || &head != b"#ROSBAG V2.0\n" {
                return Err(format!(
                    "realsense.file: {}: not a RealSense recording (a .bag starts with \"#ROSBAG V2.0\")",
                    f.display()
                ));
            }
        } else {
            match DEPTH_MODES
                .iter()
                .find(|(wh, _)| *wh == (self.width, self.height))
            {
                None => {
                    let modes: Vec<String> = DEPTH_MODES
                        .iter()
                        .map(|((w, h), _)| format!("{w}×{h}"))
                        .collect();
                    return Err(format!(
                        "realsense.width/height: {}×{} is not a D435 depth mode ({})",
                        self.width,
                        self.height,
                        modes.join(", ")
                    ));
                }
                Some((_, rates)) if !rates.contains(&self.fps) => {
                    return Err(format!(
                        "realsense.fps: {} Hz is not offered at {}×{} ({:?})",
                        self.fps, self.width, self.height, rates
                    ));
                }
                Some(_) => {}
            }
            if let Some(u) = self.depth_units
                && !(u.is_finite() && (1e-6..=0.01).contains(&u))
            {
                return Err(format!(
                    "realsense.depth_units: {u} m is outside the D435's 0.000001–0.01 m"
                ));
            }
            if let Some(r) = &self.record
                && let Some(dir) = r.parent().filter(|d| !d.as_os_str().is_empty())
                && !dir.is_dir()
            {
                return Err(format!(
                    "realsense.record: {}: the folder does not exist",
                    r.display()
                ));
            }
        }
        let p = &self.post_processing;
        if let Some(d) = p.decimation
            && !(2..=8).contains(&d)
        {
            return Err(format!(
                "realsense.post_processing.decimation: {d} is not 2–8"
            ));
        }
        if let Some(s) = &p.spatial {
            range("spatial.alpha", s.alpha, 0.25, 1.0)?;
            range("spatial.delta", s.delta, 1.0, 50.0)?;
            range("spatial.magnitude", s.magnitude, 1.0, 5.0)?;
            range("spatial.holes_fill", s.holes_fill, 0.0, 5.0)?;
        }
        if let Some(t) = &p.temporal {
            range("temporal.alpha", t.alpha, 0.0, 1.0)?;
            range("temporal.delta", t.delta, 1.0, 100.0)?;
            range("temporal.persistence", t.persistence, 0.0, 8.0)?;
        }
        if self.frame_timeout_ms < 100 {
            return Err(format!(
                "realsense.frame_timeout_ms: {} ms is shorter than a few frames",
                self.frame_timeout_ms
            ));
        }
        Ok(())
    }
}

fn range(name: &str, v: Option<f32>, lo: f32, hi: f32) -> Result<(), String> {
    match v {
        Some(x) if !(x.is_finite() && (lo..=hi).contains(&x)) => Err(format!(
            "realsense.post_processing.{name}: {x} is outside {lo}–{hi}"
        )),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_d435_default_mode() {
        let c = RealsenseConfig::default();
        assert_eq!((c.width, c.height, c.fps), (848, 480, 30));
        c.check().unwrap();
    }

    #[test]
    fn impossible_modes_and_missing_files_are_named_before_the_sdk_is_touched() {
        let c = RealsenseConfig {
            width: 800,
            ..RealsenseConfig::default()
        };
        assert!(
            c.check()
                .unwrap_err()
                .contains("800×480 is not a D435 depth mode")
        );
        let c = RealsenseConfig {
            width: 1280,
            height: 720,
            fps: 60,
            ..RealsenseConfig::default()
        };
        assert!(
            c.check()
                .unwrap_err()
                .contains("60 Hz is not offered at 1280×720")
        );
        let e = RealsenseConfig::playback("/nonexistent/run.bag")
            .check()
            .unwrap_err();
        assert!(
            e.starts_with("realsense.file: /nonexistent/run.bag:"),
            "{e}"
        );
        let not_bag = std::env::temp_dir().join(format!("not-a-bag-{}.bag", std::process::id()));
        std::fs::write(&not_bag, b"hello").unwrap();
        let e = RealsenseConfig::playback(&not_bag).check().unwrap_err();
        assert!(e.contains("not a RealSense recording"), "{e}");
        let _ = std::fs::remove_file(not_bag);
    }

    #[test]
    fn post_processing_ranges_are_checked() {
        let mut c = RealsenseConfig::default();
        c.post_processing.decimation = Some(9);
        assert!(c.check().unwrap_err().contains("decimation: 9"));
        c.post_processing.decimation = Some(2);
        c.post_processing.spatial = Some(Spatial {
            alpha: Some(0.1),
            ..Spatial::default()
        });
        assert!(c.check().unwrap_err().contains("spatial.alpha: 0.1"));
    }

    #[test]
    fn paths_are_taken_relative_to_the_mission() {
        let c = RealsenseConfig::playback("runs/a.bag").relative_to(Path::new("/m"));
        assert_eq!(c.file.unwrap(), Path::new("/m/runs/a.bag"));
    }
}
