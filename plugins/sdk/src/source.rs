//! The frame source trait: where depth frames come from (a live camera, a recording, the
//! simulator).

use crate::camera::Intrinsics;
use crate::error::PluginError;
use crate::math::Real;
use crate::regions::Regions;

/// A source of depth frames.
pub trait FrameSource {
    /// The plugin's name.
    fn name(&self) -> &str;
    /// Opens the device or recording; called once before the first frame.
    fn start(&mut self) -> Result<(), PluginError> {
        Ok(())
    }
    /// Closes it; called once at the end of a run (also after a stop).
    fn stop(&mut self) -> Result<(), PluginError> {
        Ok(())
    }
    /// The stream's intrinsics (from the device, for a live camera).
    fn intrinsics(&self) -> Intrinsics;
    /// The frame for time `time_s`, or `None` when no frame came. The slice lives until the
    /// next call.
    fn frame(&mut self, time_s: Real) -> Result<Option<&[u16]>, PluginError>;
    /// The frame for time `time_s` where only the pixels `regions` holds are needed: the others
    /// may hold anything. A source that can make fewer pixels (the simulator) makes only those;
    /// the default sends the whole frame.
    fn frame_in(&mut self, time_s: Real, regions: &Regions) -> Result<Option<&[u16]>, PluginError> {
        let _ = regions;
        self.frame(time_s)
    }
}
