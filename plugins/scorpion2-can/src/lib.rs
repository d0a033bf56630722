//! Drive back end `scorpion2-can`: the Scorpion 2 crawler (or any two-sided crawler) over CAN.
//!
//! The Scorpion 2's wire protocol is not public, so the protocol is configuration: a
//! [`cia402`] profile (CANopen drives in profile velocity mode) or a [`frame_map`] profile
//! (frames described signal by signal). One [`Scorpion2`] driver runs either profile over any
//! [`CanBus`]: SocketCAN ([`socket`], Linux) or the in-memory bus ([`memory`]) that tests and
//! `interface: sim` use, with simulated drives that have their own watchdogs.
//!
//! Safety, as robotics users expect of a CAN motor back end: a host heartbeat the drives watch
//! (they stop if the planner dies); a command deadline on the drives; every node's heartbeat
//! watched (one going quiet latches a fault and quick-stops the others); emergencies, SDO
//! aborts, reboots and bus-off latched with their own message; e-stop = quick stop, distinct
//! from halt; faults cleared only by an explicit reset; set-points cleared whenever the drives
//! are disabled; sends never block or retry.

pub mod bus;
pub mod cia402;
pub mod clock;
pub mod config;
pub mod driver;
pub mod fault;
pub mod frame;
pub mod frame_map;
pub mod memory;
pub mod rig;
pub mod sim;
#[cfg(target_os = "linux")]
pub mod socket;
pub mod units;

pub use bus::{BusError, CanBus};
pub use config::Config;
pub use driver::{NodeReport, Scorpion2};
pub use fault::DriveFault;
pub use frame::{BusEvent, BusState, Frame};
pub use memory::{MemoryBus, Plant};
pub use sim::Simulated;

use planner_sdk::{Drive, PluginError};

/// The plugin's name in missions.
pub const NAME: &str = "scorpion2-can";

/// What the mission says about the crawler that the drive needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crawler {
    /// Wheel radius, m.
    pub wheel_radius: f64,
    /// Encoder counts per wheel revolution the executor expects.
    pub counts_per_rev: f64,
}

/// How often [`Inspect::settle`] repeats the command.
const SETTLE_CYCLE: std::time::Duration = std::time::Duration::from_millis(20);

/// A CAN drive that can show its nodes: what `planner drive check` needs beyond driving.
pub trait Inspect: Drive {
    /// The nodes' states and feedback.
    fn report(&self) -> Vec<NodeReport>;
    /// Lets `d` pass taking in feedback and running the watchdogs (real time on a real bus,
    /// simulated time on `interface: sim`), without sending.
    fn elapse(&mut self, d: std::time::Duration) -> Result<(), PluginError>;
    /// Sends the last cycle's commands again.
    fn resend(&mut self) -> Result<(), PluginError>;
    /// Lets `d` pass repeating the last command every cycle, so the drives' deadline stays fed.
    fn settle(&mut self, d: std::time::Duration) -> Result<(), PluginError> {
        let mut left = d;
        while !left.is_zero() {
            let step = left.min(SETTLE_CYCLE);
            self.elapse(step)?;
            self.resend()?;
            left -= step;
        }
        Ok(())
    }
    /// Bus warnings seen (error-passive, controller restarts).
    fn warnings(&self) -> Vec<String>;
}

impl Inspect for Scorpion2 {
    fn report(&self) -> Vec<NodeReport> {
        Scorpion2::report(self)
    }

    fn elapse(&mut self, d: std::time::Duration) -> Result<(), PluginError> {
        self.wait(d)
    }

    fn resend(&mut self) -> Result<(), PluginError> {
        self.repeat()
    }

    fn warnings(&self) -> Vec<String> {
        Scorpion2::warnings(self).to_vec()
    }
}

impl Inspect for Simulated {
    fn report(&self) -> Vec<NodeReport> {
        self.driver.report()
    }

    fn elapse(&mut self, d: std::time::Duration) -> Result<(), PluginError> {
        self.pass(d);
        self.driver.poll()
    }

    fn resend(&mut self) -> Result<(), PluginError> {
        self.driver.repeat()
    }

    fn warnings(&self) -> Vec<String> {
        self.driver.warnings().to_vec()
    }
}

/// The driver on a SocketCAN interface.
#[cfg(target_os = "linux")]
pub fn on_socket(cfg: &Config, crawler: Crawler) -> Result<Scorpion2, PluginError> {
    let bus =
        socket::SocketBus::open(&cfg.interface).map_err(|e| PluginError::Init(e.to_string()))?;
    Ok(Scorpion2::new(
        Box::new(bus),
        Box::new(clock::WallClock::new()),
        sim::link(cfg, crawler),
        crawler.counts_per_rev,
    ))
}

/// The drive a mission's `config:` text describes; `plant` moves the simulated drives' wheels
/// when the interface is `sim` (ideal wheels when `None`).
pub fn open(
    config_json: &str,
    crawler: Crawler,
    plant: Option<Box<dyn Plant>>,
) -> Result<Box<dyn Inspect>, PluginError> {
    let cfg = Config::from_json(config_json).map_err(PluginError::Config)?;
    if cfg.interface == "sim" {
        return Ok(Box::new(Simulated::new(&cfg, crawler, plant)));
    }
    #[cfg(target_os = "linux")]
    {
        Ok(Box::new(on_socket(&cfg, crawler)?))
    }
    #[cfg(not(target_os = "linux"))]
    {
        Err(PluginError::Init(format!(
            "interface {}: SocketCAN exists only on Linux (use interface: sim here)",
            cfg.interface
        )))
    }
}
