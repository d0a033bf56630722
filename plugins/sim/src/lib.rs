//! The simulator as plugins: one [`World`] (a plate on a floor with defects and a thickness map,
//! and the crawler's true pose) shared by three back ends chosen in the mission like any other:
//! [`SimDrive`] (4-wheel differential drive with motor mismatch, wheel slip and 1024-count
//! encoders), [`SimCamera`] (depth frames rendered from the true pose by the scene renderer) and
//! [`SimProbe`] (spot thickness and line-scan samples at the probe's true position). Ground
//! truth is read through [`TruthProbe`], which the engine hands to the report only.

pub mod world;

pub use world::{Defect, DefectKind, World, WorldConfig};

use planner_sdk::math::{Point2, Real};
use planner_sdk::{
    Drive, DriveStatus, EncoderCounts, FrameSource, GaugeReading, Intrinsics, PluginError, Pose2,
    Probe, Regions, ScanSample, WheelSpeeds,
};
use std::sync::{Arc, Mutex, MutexGuard};

/// The world as the three back ends share it: each runs on a thread of its own.
pub type SharedWorld = Arc<Mutex<World>>;

/// A new shared world.
pub fn shared(world: World) -> SharedWorld {
    Arc::new(Mutex::new(world))
}

/// The world, even after a back end panicked while holding it (its state is still the last
/// step's: every step completes before it is published).
pub fn lock(w: &SharedWorld) -> MutexGuard<'_, World> {
    w.lock().unwrap_or_else(|e| e.into_inner())
}

/// The simulated drive.
pub struct SimDrive {
    world: SharedWorld,
    enabled: bool,
}

impl SimDrive {
    /// A drive moving the crawler of `world`.
    pub fn new(world: SharedWorld) -> Self {
        SimDrive {
            world,
            enabled: false,
        }
    }
}

impl Drive for SimDrive {
    fn name(&self) -> &str {
        "sim"
    }

    fn enable(&mut self) -> Result<(), PluginError> {
        self.enabled = true;
        Ok(())
    }

    fn command(&mut self, speeds: WheelSpeeds, dt: Real) -> Result<(), PluginError> {
        let mut w = lock(&self.world);
        if w.drive_silent() {
            return Err(PluginError::Fault(
                "drive stopped answering (no feedback within the command timeout)".into(),
            ));
        }
        let s = if self.enabled {
            speeds
        } else {
            WheelSpeeds::default()
        };
        w.step(s, dt);
        Ok(())
    }

    fn encoders(&mut self) -> Result<EncoderCounts, PluginError> {
        let w = lock(&self.world);
        if w.drive_silent() {
            return Err(PluginError::Fault(
                "drive stopped answering (no encoder feedback)".into(),
            ));
        }
        Ok(w.encoders())
    }

    fn stop(&mut self) -> Result<(), PluginError> {
        lock(&self.world).hold();
        Ok(())
    }

    fn estop(&mut self) -> Result<(), PluginError> {
        self.enabled = false;
        lock(&self.world).hold();
        Ok(())
    }

    fn status(&mut self) -> DriveStatus {
        if lock(&self.world).drive_silent() {
            DriveStatus::Fault("drive stopped answering".into())
        } else if self.enabled {
            DriveStatus::Ready
        } else {
            DriveStatus::Stopped
        }
    }
}

/// The simulated depth camera.
pub struct SimCamera {
    world: SharedWorld,
    buffer: Vec<u16>,
}

impl SimCamera {
    /// A camera on the crawler of `world`.
    pub fn new(world: SharedWorld) -> Self {
        SimCamera {
            world,
            buffer: Vec::new(),
        }
    }
}

impl FrameSource for SimCamera {
    fn name(&self) -> &str {
        "sim"
    }

    fn intrinsics(&self) -> Intrinsics {
        lock(&self.world).intrinsics()
    }

    fn frame(&mut self, time_s: Real) -> Result<Option<&[u16]>, PluginError> {
        lock(&self.world).render(time_s, &mut self.buffer);
        Ok(Some(&self.buffer))
    }

    fn frame_in(&mut self, time_s: Real, regions: &Regions) -> Result<Option<&[u16]>, PluginError> {
        lock(&self.world).render_in(time_s, Some(regions), &mut self.buffer);
        Ok(Some(&self.buffer))
    }

    fn frame_into(
        &mut self,
        time_s: Real,
        regions: Option<&Regions>,
        out: &mut Vec<u16>,
    ) -> Result<bool, PluginError> {
        // Rendered where the caller wants it: a frame is 0.8 MB, copied ten times a second of
        // mission.
        lock(&self.world).render_in(time_s, regions, out);
        Ok(true)
    }
}

/// The simulated ultrasonic probe.
pub struct SimProbe {
    world: SharedWorld,
}

impl SimProbe {
    /// A probe on the crawler of `world`.
    pub fn new(world: SharedWorld) -> Self {
        SimProbe { world }
    }
}

impl Probe for SimProbe {
    fn name(&self) -> &str {
        "sim-ut"
    }

    fn sample(&mut self) -> Result<ScanSample, PluginError> {
        Ok(lock(&self.world).scan_sample())
    }

    fn gauge(&mut self) -> Result<GaugeReading, PluginError> {
        Ok(lock(&self.world).gauge())
    }
}

/// Ground truth for the report (the simulator's Vicon): never handed to the controller.
pub struct TruthProbe {
    world: SharedWorld,
}

impl TruthProbe {
    /// Truth of `world`.
    pub fn new(world: SharedWorld) -> Self {
        TruthProbe { world }
    }

    /// The crawler's true pose.
    pub fn pose(&self) -> Pose2 {
        lock(&self.world).pose()
    }

    /// Least distance from the true footprint to any plate edge, m (negative: off the plate).
    pub fn clearance(&self) -> Real {
        lock(&self.world).clearance()
    }

    /// Where the probe truly is, plate m.
    pub fn probe_point(&self) -> Point2 {
        lock(&self.world).probe_point()
    }
}
