//! Frame source `realsense`: depth frames from an Intel RealSense D435/D435i, live or played back
//! from a `.bag` recording, with intrinsics and depth scale from the device.
//!
//! The camera code needs librealsense2 and sits behind the cargo feature `realsense`; without
//! it the configuration is still parsed and checked (so missions validate anywhere) and opening
//! the source says how to build with the camera.

#[cfg(feature = "realsense")]
pub mod camera;
pub mod config;

pub use config::RealsenseConfig;

use planner_sdk::{FrameSource, PluginError};

/// The source's name in missions.
pub const NAME: &str = "realsense";

/// Whether this build can talk to a camera.
pub const AVAILABLE: bool = cfg!(feature = "realsense");

/// A recording read frame by frame to its end (`planner localize --bag`).
pub trait Recording {
    /// The stream's intrinsics and depth scale, as recorded.
    fn intrinsics(&self) -> planner_sdk::Intrinsics;
    /// The next frame with its intrinsics, or `None` after the last.
    fn next_frame(&mut self) -> Result<Option<(planner_sdk::Intrinsics, &[u16])>, PluginError>;
    /// The recorded frame number of the frame last returned.
    fn frame_number(&self) -> u64;
}

/// Opens and starts the playback of `file`.
pub fn open_recording(file: &std::path::Path) -> Result<Box<dyn Recording>, PluginError> {
    let cfg = RealsenseConfig::playback(file);
    cfg.check().map_err(PluginError::Config)?;
    #[cfg(feature = "realsense")]
    {
        let mut s = camera::RealsenseSource::new(cfg)?;
        s.start()?;
        Ok(Box::new(s))
    }
    #[cfg(not(feature = "realsense"))]
    {
        Err(without_support())
    }
}

#[cfg(not(feature = "realsense"))]
fn without_support() -> PluginError {
    PluginError::Init(
        "this planner was built without RealSense support: rebuild it with `--features realsense` (librealsense2 needed; see the README)"
            .into(),
    )
}

/// The frame source `cfg` describes (checked first: a missing recording is named before the
/// SDK is touched).
pub fn open(cfg: RealsenseConfig) -> Result<Box<dyn FrameSource>, PluginError> {
    cfg.check().map_err(PluginError::Config)?;
    #[cfg(feature = "realsense")]
    {
        Ok(Box::new(camera::RealsenseSource::new(cfg)?))
    }
    #[cfg(not(feature = "realsense"))]
    {
        Err(without_support())
    }
}
