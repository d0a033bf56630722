//! The drive plugin trait: wheel speeds in, encoder counts and status out.

use crate::error::PluginError;
use crate::math::Real;

/// Wheel speed set-points, m/s (positive drives forward).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelSpeeds {
    /// Left side.
    pub left: Real,
    /// Right side.
    pub right: Real,
}

/// Cumulative encoder counts of the two wheel encoders.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EncoderCounts {
    /// Left wheel, counts since enable.
    pub left: i64,
    /// Right wheel, counts since enable.
    pub right: i64,
}

/// What the drive reports about itself.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum DriveStatus {
    /// Enabled and following commands.
    Ready,
    /// Disabled or halted; commands are ignored.
    Stopped,
    /// A latched fault; cleared only by an explicit reset.
    Fault(String),
}

/// A drive back end (the simulator, the Scorpion 2 over CAN, ...).
pub trait Drive {
    /// The plugin's name.
    fn name(&self) -> &str;
    /// Powers the drive and makes it follow commands.
    fn enable(&mut self) -> Result<(), PluginError> {
        Ok(())
    }
    /// Sets the wheel speeds; must never block or retry. `dt` is the time since the last call, s.
    fn command(&mut self, speeds: WheelSpeeds, dt: Real) -> Result<(), PluginError>;
    /// The encoder counts now.
    fn encoders(&mut self) -> Result<EncoderCounts, PluginError>;
    /// Controlled stop: zero speed, drive stays enabled.
    fn stop(&mut self) -> Result<(), PluginError>;
    /// Emergency stop: quick stop and disable.
    fn estop(&mut self) -> Result<(), PluginError> {
        self.stop()
    }
    /// Clears a latched fault, so that [`Drive::enable`] may bring the drive up again. Faults
    /// never clear by themselves; only this call (the operator's decision) clears them.
    fn reset(&mut self) -> Result<(), PluginError> {
        Ok(())
    }
    /// The drive's state.
    fn status(&mut self) -> DriveStatus {
        DriveStatus::Ready
    }
}
