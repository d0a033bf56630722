//! The workspace's integration tests, in one binary (each test binary links the whole engine):
//! most run the real `planner` binary on missions and read what it leaves behind; some drive
//! the engine's crates directly. The RealSense and ROS 2 tests are binaries of their own, built
//! only with their cargo features.

mod common;

mod acceptance;
mod can_drive;
mod eval;
mod instruments;
mod invalid_missions;
mod journal;
mod localize;
mod missions;
mod patterns;
mod plugins;
mod properties;
mod recording;
mod resume;
mod run;
mod verdict;
mod yard;
