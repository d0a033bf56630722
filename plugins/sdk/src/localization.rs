//! The localization plugin trait: one depth frame and its context in, an estimate or a refusal out.

use crate::camera::{CameraMount, DepthFrame, Intrinsics};
use crate::error::PluginError;
use crate::estimate::{EdgeEstimate, Localization};
use crate::frames::EdgeSide;
use crate::math::{Point3, Real};
use crate::regions::Regions;

/// Everything a localizer knows about the frame beyond its pixels.
#[derive(Debug, Clone, Copy)]
pub struct LocalizationContext<'a> {
    /// Where the camera sits on the crawler (nominal; the true pitch and roll may differ).
    pub mount: &'a CameraMount,
    /// Plate thickness, metres: the floor is this far below the plate top.
    pub plate_thickness: Real,
    /// Which side of the crawler the followed edge is on.
    pub edge_side: EdgeSide,
    /// Where to start the parallel-edge raster along crawler x, metres, if the leg says.
    pub raster_start: Option<Real>,
    /// The previous accepted estimate, if any.
    pub previous: Option<&'a EdgeEstimate>,
}

/// A localization back end: from one depth frame, where is the crawler relative to the edges?
pub trait Localizer {
    /// The plugin's name as missions refer to it.
    fn name(&self) -> &str;

    /// Called once before the first frame of a run.
    fn start(&mut self) -> Result<(), PluginError> {
        Ok(())
    }

    /// Called once after the last frame of a run (also after a stop).
    fn stop(&mut self) -> Result<(), PluginError> {
        Ok(())
    }

    /// Localizes one frame. An `Err` is a fault of the plugin itself (the run stops safely); a
    /// frame that cannot be trusted is `Ok(Localization::Refused(..))`.
    fn localize(
        &mut self,
        frame: &DepthFrame<'_>,
        context: &LocalizationContext<'_>,
    ) -> Result<Localization, PluginError>;

    /// The edge points the last frame's parallel-edge fit used, in the crawler frame (x
    /// forward, y left, on the plate's top surface), m: what a viewer draws to show the
    /// localizer's evidence. Empty when the plugin does not say (ABI 1.0 does not carry them).
    fn edge_points(&self) -> &[Point3] {
        &[]
    }

    /// The pixels the next [`Localizer::localize`] with this context will read of a frame with
    /// these intrinsics, if the localizer can say; it then reads no others, so a frame source
    /// may leave the rest unmade. `None` (the default): it may read any.
    fn regions(
        &mut self,
        intrinsics: &Intrinsics,
        context: &LocalizationContext<'_>,
    ) -> Option<&Regions> {
        let _ = (intrinsics, context);
        None
    }
}
