//! The run's observers that leave the process: the Foxglove recording `run.mcap` (written as the
//! run goes) and its replay through the executor, and the ROS 2 bridge (cargo feature `ros2`).
//! Each implements the executor's `Telemetry` trait and sees the same ticks.

mod background;
pub mod recording;
pub mod replay;
#[cfg(feature = "ros2")]
pub mod ros2;
