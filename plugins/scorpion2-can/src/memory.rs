//! The in-memory bus: the driver on one end, simulated devices on the other, time moved by hand.
//!
//! Frames the host sends reach every device at once; what devices send is queued for the host.
//! Time passes only in [`MemoryBus::advance`] or while the host waits in `recv`, in fixed steps,
//! at each of which the devices run their timers and a [`Plant`] turns their wheel speeds into
//! motion. Faults are injected here (bus-off, a failing transmit queue) or on the devices.

use crate::bus::{BusError, CanBus};
use crate::clock::{Clock, ManualClock};
use crate::frame::{BusEvent, BusState, Frame};
use crate::units::Side;
use std::any::Any;
use std::cell::RefCell;
use std::collections::VecDeque;
use std::f64::consts::TAU;
use std::rc::Rc;
use std::time::Duration;

/// A simulated node on the bus.
pub trait Device: Any {
    /// A frame another node sent.
    fn receive(&mut self, now: Duration, frame: &Frame, out: &mut Vec<Frame>);
    /// Time has passed: send whatever is due.
    fn tick(&mut self, now: Duration, out: &mut Vec<Frame>);
    /// Wheel surface speeds this device drives now, m/s, per side it turns.
    fn wheel_speeds(&self) -> [(Side, f64); 2] {
        [(Side::Left, f64::NAN), (Side::Right, f64::NAN)]
    }
    /// The plant's wheel revolutions, for the device's encoders.
    fn set_wheel_turns(&mut self, _left: f64, _right: f64) {}
    /// For tests and fault injection.
    fn as_any_mut(&mut self) -> &mut dyn Any;
}

/// What the wheels move: the simulator's crawler, or ideal wheels.
pub trait Plant {
    /// Turns the wheels at these surface speeds for `dt` seconds.
    fn step(&mut self, left: f64, right: f64, dt: f64);
    /// Wheel revolutions since the start.
    fn wheel_turns(&self) -> (f64, f64);
}

/// Wheels that turn exactly as driven, with nothing on them.
pub struct IdealWheels {
    radius: f64,
    turns: (f64, f64),
}

impl IdealWheels {
    /// Wheels of this radius, m.
    pub fn new(radius: f64) -> IdealWheels {
        IdealWheels {
            radius,
            turns: (0.0, 0.0),
        }
    }
}

impl Plant for IdealWheels {
    fn step(&mut self, left: f64, right: f64, dt: f64) {
        self.turns.0 += left * dt / (TAU * self.radius);
        self.turns.1 += right * dt / (TAU * self.radius);
    }

    fn wheel_turns(&self) -> (f64, f64) {
        self.turns
    }
}

/// Who put a frame on the bus.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Origin {
    /// The driver under test.
    Host,
    /// Simulated device number `n` (in the order attached).
    Device(usize),
}

/// One frame seen on the bus.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Traffic {
    /// When.
    pub at: Duration,
    /// Who sent it.
    pub from: Origin,
    /// The frame.
    pub frame: Frame,
}

struct Hub {
    clock: ManualClock,
    step: Duration,
    devices: Vec<Box<dyn Device>>,
    to_host: VecDeque<BusEvent>,
    traffic: Vec<Traffic>,
    plant: Box<dyn Plant>,
    bus_off: bool,
    tx_full: bool,
}

impl Hub {
    fn deliver(&mut self, from: usize, out: Vec<Frame>) {
        let at = self.clock.now();
        for frame in out {
            self.traffic.push(Traffic {
                at,
                from: Origin::Device(from),
                frame,
            });
            if !self.bus_off {
                self.to_host.push_back(BusEvent::Frame(frame));
            }
        }
    }

    fn step_once(&mut self) {
        let dt = self.step.as_secs_f64();
        let mut sum = [(0.0, 0usize); 2];
        for d in &self.devices {
            for (side, v) in d.wheel_speeds() {
                if v.is_finite() {
                    let i = side as usize;
                    sum[i].0 += v;
                    sum[i].1 += 1;
                }
            }
        }
        let mean = |(s, n): (f64, usize)| if n == 0 { 0.0 } else { s / n as f64 };
        self.plant.step(mean(sum[0]), mean(sum[1]), dt);
        self.clock.advance(self.step);
        let now = self.clock.now();
        let (l, r) = self.plant.wheel_turns();
        for i in 0..self.devices.len() {
            let mut out = Vec::new();
            self.devices[i].set_wheel_turns(l, r);
            self.devices[i].tick(now, &mut out);
            self.deliver(i, out);
        }
    }
}

/// The host's end of an in-memory bus; clones share the bus (the test keeps one to look on).
#[derive(Clone)]
pub struct MemoryBus(Rc<RefCell<Hub>>);

impl MemoryBus {
    /// A bus whose time moves in steps of `step`, with `plant` under the wheels.
    pub fn new(step: Duration, plant: Box<dyn Plant>) -> MemoryBus {
        MemoryBus(Rc::new(RefCell::new(Hub {
            clock: ManualClock::new(),
            step,
            devices: Vec::new(),
            to_host: VecDeque::new(),
            traffic: Vec::new(),
            plant,
            bus_off: false,
            tx_full: false,
        })))
    }

    /// Attaches a device; returns its number.
    pub fn attach(&self, device: Box<dyn Device>) -> usize {
        let mut h = self.0.borrow_mut();
        h.devices.push(device);
        h.devices.len() - 1
    }

    /// The bus's clock (the driver's clock on this bus).
    pub fn clock(&self) -> ManualClock {
        self.0.borrow().clock.clone()
    }

    /// Lets `d` pass (rounded up to whole steps).
    pub fn advance(&self, d: Duration) {
        let step = self.0.borrow().step;
        let n = d.as_nanos().div_ceil(step.as_nanos().max(1));
        for _ in 0..n {
            self.0.borrow_mut().step_once();
        }
    }

    /// Runs `f` on device `n`, which must be a `T`.
    pub fn with_device<T: Device, R>(&self, n: usize, f: impl FnOnce(&mut T) -> R) -> R {
        let mut h = self.0.borrow_mut();
        let d = h.devices[n]
            .as_any_mut()
            .downcast_mut::<T>()
            .expect("device of another type");
        f(d)
    }

    /// Runs `f` on device `n`, whatever its type.
    pub fn with_any_device<R>(&self, n: usize, f: impl FnOnce(&mut dyn Any) -> R) -> R {
        let mut h = self.0.borrow_mut();
        f(h.devices[n].as_any_mut())
    }

    /// Takes the controller off the bus (error frame to the host, sends fail) or puts it back.
    pub fn set_bus_off(&self, off: bool) {
        let mut h = self.0.borrow_mut();
        h.bus_off = off;
        let state = if off {
            BusState::BusOff
        } else {
            BusState::Restarted
        };
        h.to_host.push_back(BusEvent::State(state));
    }

    /// Makes every send fail as if the transmit queue were full.
    pub fn set_tx_full(&self, full: bool) {
        self.0.borrow_mut().tx_full = full;
    }

    /// Everything sent so far, in order.
    pub fn traffic(&self) -> Vec<Traffic> {
        self.0.borrow().traffic.clone()
    }

    /// Frames the host sent with identifier `id`.
    pub fn sent(&self, id: u32) -> Vec<Frame> {
        self.0
            .borrow()
            .traffic
            .iter()
            .filter(|t| t.from == Origin::Host && t.frame.id == id)
            .map(|t| t.frame)
            .collect()
    }

    /// Forgets the traffic seen so far.
    pub fn clear_traffic(&self) {
        self.0.borrow_mut().traffic.clear();
    }

    /// The plant's wheel revolutions.
    pub fn wheel_turns(&self) -> (f64, f64) {
        self.0.borrow().plant.wheel_turns()
    }
}

impl CanBus for MemoryBus {
    fn send(&mut self, frame: &Frame) -> Result<(), BusError> {
        let mut h = self.0.borrow_mut();
        if h.bus_off {
            return Err(BusError::Down("memory".into()));
        }
        if h.tx_full {
            return Err(BusError::TxFull(frame.to_string()));
        }
        let at = h.clock.now();
        h.traffic.push(Traffic {
            at,
            from: Origin::Host,
            frame: *frame,
        });
        for i in 0..h.devices.len() {
            let mut out = Vec::new();
            h.devices[i].receive(at, frame, &mut out);
            h.deliver(i, out);
        }
        Ok(())
    }

    fn recv(&mut self, timeout: Duration) -> Result<Option<BusEvent>, BusError> {
        let (deadline, step) = {
            let h = self.0.borrow();
            (h.clock.now() + timeout, h.step)
        };
        loop {
            if let Some(e) = self.0.borrow_mut().to_host.pop_front() {
                return Ok(Some(e));
            }
            let now = self.0.borrow().clock.now();
            if now + step > deadline {
                return Ok(None);
            }
            self.0.borrow_mut().step_once();
        }
    }

    fn name(&self) -> &str {
        "memory"
    }
}
