//! `interface: sim`: the driver on an in-memory bus with simulated drives that speak the
//! configured profile, whose wheels move a [`Plant`] (the simulator's crawler in a mission).
//! The bus's time advances by each command's `dt`, so the watchdogs run on mission time.

use crate::Crawler;
use crate::cia402::device::{Cia402Device, DriveSpec};
use crate::cia402::link::Cia402;
use crate::config::{Config, ProfileName, SimFault, SimFaultKind};
use crate::driver::{Link, Scorpion2};
use crate::frame_map::device::FrameMapCrawler;
use crate::frame_map::link::FrameMap;
use crate::memory::{IdealWheels, MemoryBus, Plant};
use planner_sdk::{Drive, DriveStatus, EncoderCounts, PluginError, WheelSpeeds};
use std::time::Duration;

/// Time step of the simulated bus.
pub const STEP: Duration = Duration::from_millis(1);

/// The profile's link for `cfg` (which must have passed its check).
pub(crate) fn link(cfg: &Config, crawler: Crawler) -> Box<dyn Link> {
    match cfg.profile {
        ProfileName::Cia402 => Box::new(Cia402::new(
            cfg.cia402.clone().expect("checked"),
            crawler.wheel_radius,
            crawler.counts_per_rev,
        )),
        ProfileName::FrameMap => Box::new(FrameMap::new(
            cfg.frame_map.clone().expect("checked"),
            crawler.counts_per_rev,
        )),
    }
}

/// An in-memory bus carrying the simulated drives `cfg` describes.
pub fn bus(cfg: &Config, crawler: Crawler, plant: Option<Box<dyn Plant>>) -> MemoryBus {
    let plant = plant.unwrap_or_else(|| Box::new(IdealWheels::new(crawler.wheel_radius)));
    let bus = MemoryBus::new(STEP, plant);
    let s = &cfg.sim;
    match cfg.profile {
        ProfileName::Cia402 => {
            for n in &cfg.cia402.as_ref().expect("checked").nodes {
                bus.attach(Box::new(Cia402Device::new(DriveSpec {
                    node: n.node_id,
                    side: n.side,
                    units: n.units(crawler.wheel_radius, crawler.counts_per_rev),
                    acceleration: s.acceleration_mm_s2 / 1000.0,
                    quick_stop_deceleration: s.quick_stop_deceleration_mm_s2 / 1000.0,
                    position_offset: s.position_offset,
                })));
            }
        }
        ProfileName::FrameMap => {
            bus.attach(Box::new(FrameMapCrawler::new(
                cfg.frame_map.clone().expect("checked"),
                crawler.counts_per_rev,
                s.acceleration_mm_s2 / 1000.0,
            )));
        }
    }
    bus
}

/// The driver on a simulated bus, advancing the bus's time by each command's `dt`.
pub struct Simulated {
    /// The driver.
    pub driver: Scorpion2,
    /// The bus (a handle onto the same bus the driver uses).
    pub bus: MemoryBus,
    fault: Option<(SimFault, usize)>,
    since_enable: Option<f64>,
}

impl Simulated {
    /// The driver and simulated drives for `cfg`.
    pub fn new(cfg: &Config, crawler: Crawler, plant: Option<Box<dyn Plant>>) -> Simulated {
        let bus = bus(cfg, crawler, plant);
        let driver = Scorpion2::new(
            Box::new(bus.clone()),
            Box::new(bus.clock()),
            link(cfg, crawler),
            crawler.counts_per_rev,
        );
        let fault = cfg.sim.fault.clone().map(|f| {
            let device = match (&cfg.cia402, f.node) {
                (Some(c), Some(n)) => c.nodes.iter().position(|x| x.node_id == n).unwrap_or(0),
                _ => 0,
            };
            (f, device)
        });
        Simulated {
            driver,
            bus,
            fault,
            since_enable: None,
        }
    }

    /// Lets `d` pass on the bus, injecting the configured fault when its time comes.
    pub fn pass(&mut self, d: Duration) {
        self.bus.advance(d);
        self.inject(d.as_secs_f64());
    }

    /// Injects the configured fault once its time has come.
    fn inject(&mut self, dt: f64) {
        let Some(t) = self.since_enable.as_mut() else {
            return;
        };
        *t += dt;
        let t = *t;
        let Some((f, n)) = self.fault.take_if(|(f, _)| t >= f.after_s) else {
            return;
        };
        let is_cia = self
            .bus
            .with_any_device(n, |d| d.downcast_mut::<Cia402Device>().is_some());
        match (f.kind, is_cia) {
            (SimFaultKind::BusOff, _) => self.bus.set_bus_off(true),
            (SimFaultKind::Quiet, true) => {
                self.bus.with_device(n, |d: &mut Cia402Device| d.go_quiet())
            }
            (SimFaultKind::Emergency, true) => self
                .bus
                .with_device(n, |d: &mut Cia402Device| d.emergency(f.code)),
            (SimFaultKind::Reboot, true) => {
                self.bus.with_device(n, |d: &mut Cia402Device| d.reboot())
            }
            (SimFaultKind::Quiet, false) => self
                .bus
                .with_device(n, |d: &mut FrameMapCrawler| d.go_quiet()),
            (_, false) => self
                .bus
                .with_device(n, |d: &mut FrameMapCrawler| d.fail(f.code as i64)),
        }
    }
}

impl Drive for Simulated {
    fn name(&self) -> &str {
        self.driver.name()
    }

    fn enable(&mut self) -> Result<(), PluginError> {
        self.driver.enable()?;
        self.since_enable.get_or_insert(0.0);
        Ok(())
    }

    fn command(&mut self, speeds: WheelSpeeds, dt: f64) -> Result<(), PluginError> {
        if dt.is_finite() && dt > 0.0 {
            self.pass(Duration::from_secs_f64(dt));
        }
        self.driver.command(speeds, dt)
    }

    fn encoders(&mut self) -> Result<EncoderCounts, PluginError> {
        self.driver.encoders()
    }

    fn stop(&mut self) -> Result<(), PluginError> {
        self.driver.stop()
    }

    fn estop(&mut self) -> Result<(), PluginError> {
        self.driver.estop()
    }

    fn status(&mut self) -> DriveStatus {
        self.driver.status()
    }

    fn reset(&mut self) -> Result<(), PluginError> {
        self.driver.reset()
    }
}
