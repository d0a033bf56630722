//! The drive back end itself: one [`Scorpion2`] over a bus and a wire profile ([`Link`]),
//! implementing the SDK's drive trait. It owns what both profiles share: the latched fault and
//! its reset, halt versus quick stop, the set-point cleared whenever the drives are disabled,
//! draining the bus each cycle, and dropping (never retrying) frames the bus cannot take.

use crate::bus::{BusError, CanBus};
use crate::clock::Clock;
use crate::fault::DriveFault;
use crate::frame::{BusEvent, BusState, Frame};
use planner_sdk::{Drive, DriveStatus, EncoderCounts, PluginError, WheelSpeeds};
use std::time::Duration;

/// What the drives are told to do this cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Motion {
    /// Follow these wheel surface speeds, m/s.
    Run(f64, f64),
    /// Decelerate to zero and hold, staying enabled.
    Halt,
    /// Quick stop (the e-stop): fastest safe deceleration, then disabled.
    QuickStop,
}

/// The bus and the clock, as a profile uses them.
pub struct Io<'a> {
    /// The bus.
    pub bus: &'a mut dyn CanBus,
    /// The clock.
    pub clock: &'a dyn Clock,
    /// Frames dropped this cycle because the transmit queue was full.
    pub dropped: u32,
    /// Frames sent this cycle.
    pub sent: u32,
}

impl Io<'_> {
    /// Sends a frame; a full transmit queue drops it (counted), anything else is a fault.
    pub fn send(&mut self, f: Frame) -> Result<(), DriveFault> {
        match self.bus.send(&f) {
            Ok(()) => {
                self.sent += 1;
                Ok(())
            }
            Err(BusError::TxFull(_)) => {
                self.dropped += 1;
                Ok(())
            }
            Err(e) => Err(DriveFault::Link(e)),
        }
    }

    /// Now, on the driver's clock.
    pub fn now(&self) -> Duration {
        self.clock.now()
    }
}

/// One drive node (or the crawler) as `planner drive check` shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeReport {
    /// "node 1 (left)" or "crawler".
    pub name: String,
    /// NMT or link state.
    pub link: String,
    /// Power state.
    pub state: String,
    /// Wheel revolutions since enable.
    pub turns: f64,
    /// Wheel surface speed, m/s.
    pub speed: f64,
    /// Last emergency or fault, if any.
    pub last_fault: Option<String>,
}

/// A wire profile: how commands and feedback look on the bus.
pub trait Link {
    /// Brings the drives from whatever state to enabled at zero speed; may block until its
    /// deadlines. `clear_faults`: the user asked for a reset, so faults found are cleared.
    fn bring_up(&mut self, io: &mut Io, clear_faults: bool) -> Result<(), DriveFault>;
    /// Sends one cycle of commands (and the host heartbeat when due).
    fn send(&mut self, io: &mut Io, motion: Motion) -> Result<(), DriveFault>;
    /// Takes in one bus event. `running`: the drives are meant to be enabled.
    fn handle(&mut self, ev: &BusEvent, now: Duration, running: bool) -> Result<(), DriveFault>;
    /// Checks the liveness watchdogs.
    fn watch(&mut self, now: Duration) -> Result<(), DriveFault>;
    /// Wheel revolutions (left, right) as the encoders report them.
    fn wheel_turns(&self) -> (f64, f64);
    /// Node states for people.
    fn report(&self) -> Vec<NodeReport>;
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    Down,
    Running,
    Halted,
    QuickStopped,
}

/// Consecutive cycles with every frame dropped before the link counts as failed.
const TX_STALL_CYCLES: u32 = 3;

/// The Scorpion 2 drive back end.
pub struct Scorpion2 {
    bus: Box<dyn CanBus>,
    clock: Box<dyn Clock>,
    link: Box<dyn Link>,
    counts_per_rev: f64,
    mode: Mode,
    fault: Option<DriveFault>,
    clear_on_enable: bool,
    origin: (f64, f64),
    stalled: u32,
    warnings: Vec<String>,
    last: Motion,
}

impl Scorpion2 {
    /// A driver speaking `link` over `bus`; encoders are reported at `counts_per_rev` per wheel
    /// revolution.
    pub fn new(
        bus: Box<dyn CanBus>,
        clock: Box<dyn Clock>,
        link: Box<dyn Link>,
        counts_per_rev: f64,
    ) -> Scorpion2 {
        Scorpion2 {
            bus,
            clock,
            link,
            counts_per_rev,
            mode: Mode::Down,
            fault: None,
            clear_on_enable: false,
            origin: (0.0, 0.0),
            stalled: 0,
            warnings: Vec::new(),
            last: Motion::QuickStop,
        }
    }

    /// The latched fault.
    pub fn fault(&self) -> Option<&DriveFault> {
        self.fault.as_ref()
    }

    /// Bus warnings seen (error-passive, controller restarts), oldest first.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The nodes' states.
    pub fn report(&self) -> Vec<NodeReport> {
        self.link.report()
    }

    /// Clears a latched fault; the next [`Drive::enable`] brings the drives up again and resets
    /// faults on the drives themselves.
    pub fn reset_fault(&mut self) {
        self.fault = None;
        self.mode = Mode::Down;
        self.clear_on_enable = true;
    }

    /// Takes in what the bus has and runs the watchdogs, without sending. Useful while waiting.
    pub fn poll(&mut self) -> Result<(), PluginError> {
        let r = self.drain();
        self.check(r)
    }

    /// Waits `d` while taking in feedback (for `drive check`; never during a mission).
    pub fn wait(&mut self, d: Duration) -> Result<(), PluginError> {
        let end = self.clock.now() + d;
        loop {
            let now = self.clock.now();
            if now >= end {
                return self.poll();
            }
            let ev = self.bus.recv((end - now).min(Duration::from_millis(5)));
            let r = match ev {
                Ok(Some(ev)) => self.take(&ev),
                Ok(None) => Ok(()),
                Err(e) => Err(DriveFault::Link(e)),
            };
            self.check(r)?;
        }
    }

    fn take(&mut self, ev: &BusEvent) -> Result<(), DriveFault> {
        if let BusEvent::State(s) = ev {
            match s {
                BusState::BusOff => return Err(DriveFault::Bus(s.clone())),
                other => self.warnings.push(other.to_string()),
            }
        }
        let now = self.clock.now();
        self.link
            .handle(ev, now, matches!(self.mode, Mode::Running | Mode::Halted))
    }

    fn drain(&mut self) -> Result<(), DriveFault> {
        while let Some(ev) = self.bus.recv(Duration::ZERO)? {
            self.take(&ev)?;
        }
        self.link.watch(self.clock.now())
    }

    /// Latches the first fault and quick-stops every drive that still listens.
    fn check(&mut self, r: Result<(), DriveFault>) -> Result<(), PluginError> {
        if let Err(f) = r
            && self.fault.is_none()
        {
            self.fault = Some(f);
            let _ = self.cycle(Motion::QuickStop);
        }
        match &self.fault {
            Some(f) => Err(PluginError::Fault(f.to_string())),
            None => Ok(()),
        }
    }

    /// Sends the last cycle's commands again (keeps the drives' deadline fed while waiting).
    pub fn repeat(&mut self) -> Result<(), PluginError> {
        let r = self.drain();
        self.check(r)?;
        let r = self.cycle(self.last);
        self.check(r)
    }

    fn cycle(&mut self, motion: Motion) -> Result<(), DriveFault> {
        self.last = motion;
        let mut io = Io {
            bus: self.bus.as_mut(),
            clock: self.clock.as_ref(),
            dropped: 0,
            sent: 0,
        };
        self.link.send(&mut io, motion)?;
        if io.dropped > 0 && io.sent == 0 {
            self.stalled += 1;
            if self.stalled >= TX_STALL_CYCLES {
                return Err(DriveFault::TxStalled(self.stalled));
            }
        } else {
            self.stalled = 0;
        }
        Ok(())
    }

    fn encoder_counts(&self) -> EncoderCounts {
        let (l, r) = self.link.wheel_turns();
        EncoderCounts {
            left: ((l - self.origin.0) * self.counts_per_rev).round() as i64,
            right: ((r - self.origin.1) * self.counts_per_rev).round() as i64,
        }
    }
}

impl Drive for Scorpion2 {
    fn name(&self) -> &str {
        crate::NAME
    }

    fn enable(&mut self) -> Result<(), PluginError> {
        if let Some(f) = &self.fault {
            return Err(PluginError::Fault(format!(
                "{f} (latched: reset the drive before enabling it again)"
            )));
        }
        let clear = std::mem::take(&mut self.clear_on_enable);
        let r = {
            let mut io = Io {
                bus: self.bus.as_mut(),
                clock: self.clock.as_ref(),
                dropped: 0,
                sent: 0,
            };
            self.link.bring_up(&mut io, clear)
        };
        if let Err(f) = r {
            self.mode = Mode::Down;
            self.fault = Some(f.clone());
            let _ = self.cycle(Motion::QuickStop);
            return Err(PluginError::Init(f.to_string()));
        }
        self.mode = Mode::Running;
        self.last = Motion::Run(0.0, 0.0);
        self.origin = self.link.wheel_turns();
        Ok(())
    }

    fn command(&mut self, speeds: WheelSpeeds, _dt: f64) -> Result<(), PluginError> {
        let r = self.drain();
        self.check(r)?;
        let motion = match self.mode {
            Mode::Down => {
                return Err(PluginError::Runtime(
                    "drive not enabled: commands are refused".into(),
                ));
            }
            Mode::QuickStopped => Motion::QuickStop,
            Mode::Running | Mode::Halted => {
                self.mode = Mode::Running;
                Motion::Run(speeds.left, speeds.right)
            }
        };
        let r = self.cycle(motion);
        self.check(r)
    }

    fn encoders(&mut self) -> Result<EncoderCounts, PluginError> {
        let r = self.drain();
        self.check(r)?;
        Ok(self.encoder_counts())
    }

    fn stop(&mut self) -> Result<(), PluginError> {
        if self.mode == Mode::Running {
            self.mode = Mode::Halted;
        }
        let motion = if self.mode == Mode::Halted {
            Motion::Halt
        } else {
            Motion::QuickStop
        };
        let r = self.cycle(motion);
        self.check(r)
    }

    fn estop(&mut self) -> Result<(), PluginError> {
        self.mode = Mode::QuickStopped;
        // Sent even with a fault latched: stopping must not depend on the fault's cause.
        let r = self.cycle(Motion::QuickStop);
        self.check(r)
    }

    fn status(&mut self) -> DriveStatus {
        match (&self.fault, self.mode) {
            (Some(f), _) => DriveStatus::Fault(f.to_string()),
            (None, Mode::Running) => DriveStatus::Ready,
            (None, _) => DriveStatus::Stopped,
        }
    }

    fn reset(&mut self) -> Result<(), PluginError> {
        self.reset_fault();
        Ok(())
    }
}
