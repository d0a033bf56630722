//! A simulated CiA 402 velocity drive: NMT with boot-up and heartbeat producer, a host-heartbeat
//! consumer and an RPDO deadline (its own watchdogs), an SDO server over a small object
//! dictionary, synchronous TPDOs, the power state machine with halt and quick stop, ramped
//! velocity, and injectable faults (emergency, going quiet, rebooting, SDO aborts).

use super::emcy::Emergency;
use super::{DriveState, NmtState, cob, controlword, nmt, sdo};
use crate::frame::Frame;
use crate::memory::Device;
use crate::units::{Side, WheelUnits};
use std::any::Any;
use std::collections::BTreeMap;
use std::time::Duration;

/// What the simulated drive is.
#[derive(Debug, Clone, Copy)]
pub struct DriveSpec {
    /// CANopen node id.
    pub node: u8,
    /// The side it turns.
    pub side: Side,
    /// Its units.
    pub units: WheelUnits,
    /// Profile acceleration, m/s² at the wheel surface.
    pub acceleration: f64,
    /// Quick-stop deceleration, m/s².
    pub quick_stop_deceleration: f64,
    /// Encoder reading at power-on (drives rarely start at zero).
    pub position_offset: i64,
}

#[derive(Clone, Copy)]
struct Entry {
    value: u32,
    writable: bool,
}

/// The simulated drive.
pub struct Cia402Device {
    spec: DriveSpec,
    od: BTreeMap<(u16, u8), Entry>,
    nmt: NmtState,
    booted: bool,
    state: DriveState,
    last_controlword: u16,
    target: i32,
    velocity: f64,
    position: i64,
    last_tick: Duration,
    last_heartbeat: Duration,
    host_heartbeat: Option<Duration>,
    last_rpdo: Option<Duration>,
    pending: Vec<Frame>,
    quiet: bool,
    sdo_failure: Option<(u16, u8, u32)>,
    /// Every controlword received, for tests.
    pub controlwords: Vec<u16>,
}

impl Cia402Device {
    /// A drive that boots when time first passes.
    pub fn new(spec: DriveSpec) -> Cia402Device {
        let mut d = Cia402Device {
            spec,
            od: BTreeMap::new(),
            nmt: NmtState::BootUp,
            booted: false,
            state: DriveState::SwitchOnDisabled,
            last_controlword: 0,
            target: 0,
            velocity: 0.0,
            position: spec.position_offset,
            last_tick: Duration::ZERO,
            last_heartbeat: Duration::ZERO,
            host_heartbeat: None,
            last_rpdo: None,
            pending: Vec::new(),
            quiet: false,
            sdo_failure: None,
            controlwords: Vec::new(),
        };
        d.reset_dictionary();
        d
    }

    fn reset_dictionary(&mut self) {
        let n = self.spec.node as u32;
        let rw = |value| Entry {
            value,
            writable: true,
        };
        let ro = |value| Entry {
            value,
            writable: false,
        };
        let entries = [
            ((0x1000, 0), ro(0x0002_0192)),
            ((0x1001, 0), ro(0)),
            ((0x1016, 0), ro(1)),
            ((0x1016, 1), rw(0)),
            ((0x1017, 0), rw(0)),
            ((0x1018, 1), ro(0x0000_0A11)),
            ((0x1400, 1), rw(cob::RPDO1 + n)),
            ((0x1400, 2), rw(0xFF)),
            ((0x1400, 5), rw(0)),
            ((0x1600, 0), rw(2)),
            ((0x1600, 1), rw(0x6040_0010)),
            ((0x1600, 2), rw(0x60FF_0020)),
            ((0x1800, 1), rw(cob::TPDO1 + n)),
            ((0x1800, 2), rw(1)),
            ((0x1801, 1), rw(cob::TPDO2 + n)),
            ((0x1801, 2), rw(1)),
            ((0x1A00, 0), rw(2)),
            ((0x1A00, 1), rw(0x6041_0010)),
            ((0x1A00, 2), rw(0x6064_0020)),
            ((0x1A01, 0), rw(1)),
            ((0x1A01, 1), rw(0x606C_0020)),
            ((0x603F, 0), ro(0)),
            ((0x6040, 0), rw(0)),
            ((0x6041, 0), ro(0)),
            ((0x605A, 0), rw(2)),
            ((0x6060, 0), rw(0)),
            ((0x6061, 0), ro(0)),
            ((0x6064, 0), ro(0)),
            ((0x606C, 0), ro(0)),
            ((0x6083, 0), rw(0)),
            ((0x6085, 0), rw(0)),
            ((0x60FF, 0), rw(0)),
        ];
        for (k, e) in entries {
            // Communication reset keeps the application's objects (0x6000 up), as on a drive.
            if k.0 < 0x6000 || !self.od.contains_key(&k) {
                self.od.insert(k, e);
            }
        }
    }

    fn get(&self, index: u16, sub: u8) -> u32 {
        self.od.get(&(index, sub)).map_or(0, |e| e.value)
    }

    /// The drive's power state.
    pub fn state(&self) -> DriveState {
        self.state
    }

    /// The NMT state.
    pub fn nmt(&self) -> NmtState {
        self.nmt
    }

    /// Actual velocity, wire units.
    pub fn velocity(&self) -> f64 {
        self.velocity
    }

    /// An object's value (0 when absent).
    pub fn object(&self, index: u16, sub: u8) -> u32 {
        self.get(index, sub)
    }

    /// Raises an emergency: fault reaction, then fault.
    pub fn emergency(&mut self, code: u16) {
        self.fault(code);
    }

    /// Stops sending and listening (a dead transceiver or a cut cable).
    pub fn go_quiet(&mut self) {
        self.quiet = true;
    }

    /// Power-cycles: boot-up message, pre-operational, communication settings lost.
    pub fn reboot(&mut self) {
        self.booted = false;
        self.state = DriveState::SwitchOnDisabled;
        self.target = 0;
        self.velocity = 0.0;
        self.host_heartbeat = None;
        self.last_rpdo = None;
        self.od.clear();
        self.reset_dictionary();
    }

    /// The next SDO access to `index:sub` is aborted with `code`.
    pub fn fail_sdo(&mut self, index: u16, sub: u8, code: u32) {
        self.sdo_failure = Some((index, sub, code));
    }

    fn fault(&mut self, code: u16) {
        if matches!(self.state, DriveState::Fault | DriveState::FaultReaction) {
            return;
        }
        self.state = if self.velocity != 0.0 {
            DriveState::FaultReaction
        } else {
            DriveState::Fault
        };
        self.target = 0;
        self.od.insert(
            (0x603F, 0),
            Entry {
                value: code as u32,
                writable: false,
            },
        );
        let e = Emergency {
            code,
            register: 0x01 | if code >> 12 == 8 { 0x10 } else { 0 },
            vendor: [0; 5],
        };
        self.pending.push(e.frame(self.spec.node));
    }

    fn host_node(&self) -> u8 {
        ((self.get(0x1016, 1) >> 16) & 0x7F) as u8
    }

    fn apply_controlword(&mut self, cw: u16) {
        use DriveState::*;
        let rising_reset = cw & 0x80 != 0 && self.last_controlword & 0x80 == 0;
        self.last_controlword = cw;
        self.controlwords.push(cw);
        let shutdown = cw & 0x87 == 0x06;
        let switch_on = cw & 0x8F == 0x07;
        let enable = cw & 0x8F == 0x0F;
        let disable_voltage = cw & 0x82 == 0x00;
        let quick_stop = cw & 0x86 == 0x02;
        self.state = match self.state {
            Fault if rising_reset => {
                self.od.insert(
                    (0x603F, 0),
                    Entry {
                        value: 0,
                        writable: false,
                    },
                );
                SwitchOnDisabled
            }
            Fault | FaultReaction => self.state,
            NotReady => SwitchOnDisabled,
            SwitchOnDisabled if shutdown => ReadyToSwitchOn,
            ReadyToSwitchOn if switch_on => SwitchedOn,
            ReadyToSwitchOn if disable_voltage || quick_stop => SwitchOnDisabled,
            SwitchedOn if enable => OperationEnabled,
            SwitchedOn if shutdown => ReadyToSwitchOn,
            SwitchedOn if disable_voltage || quick_stop => SwitchOnDisabled,
            OperationEnabled if quick_stop => QuickStopActive,
            OperationEnabled if switch_on => SwitchedOn,
            OperationEnabled if shutdown => ReadyToSwitchOn,
            OperationEnabled if disable_voltage => SwitchOnDisabled,
            QuickStopActive if disable_voltage => SwitchOnDisabled,
            s => s,
        };
        if self.state != OperationEnabled {
            // Leaving operation clears the set-point, so that enabling again never jumps.
            self.target = 0;
        }
    }

    fn sdo(&mut self, frame: &Frame, out: &mut Vec<Frame>) {
        let d = frame.data();
        if d.len() < 8 {
            return;
        }
        let node = self.spec.node;
        let index = u16::from_le_bytes([d[1], d[2]]);
        let sub = d[3];
        if let Some((i, s, code)) = self.sdo_failure
            && (i, s) == (index, sub)
        {
            self.sdo_failure = None;
            out.push(sdo::abort(node, index, sub, code));
            return;
        }
        let Some(entry) = self.od.get(&(index, sub)).copied() else {
            let code = if self.od.keys().any(|k| k.0 == index) {
                0x0609_0011
            } else {
                0x0602_0000
            };
            out.push(sdo::abort(node, index, sub, code));
            return;
        };
        match d[0] & 0xE0 {
            0x20 => {
                if !entry.writable {
                    out.push(sdo::abort(node, index, sub, 0x0601_0002));
                    return;
                }
                let unused = if d[0] & 0x01 != 0 { (d[0] >> 2) & 3 } else { 0 };
                let bytes = 4 - unused as usize;
                let mut v = [0u8; 4];
                v[..bytes].copy_from_slice(&d[4..4 + bytes]);
                let value = u32::from_le_bytes(v);
                // Only profile velocity mode is implemented.
                if (index, sub) == (0x6060, 0) && value != 3 {
                    out.push(sdo::abort(node, index, sub, 0x0609_0030));
                    return;
                }
                self.od.insert(
                    (index, sub),
                    Entry {
                        value,
                        writable: true,
                    },
                );
                if (index, sub) == (0x6060, 0) {
                    self.od.insert(
                        (0x6061, 0),
                        Entry {
                            value,
                            writable: false,
                        },
                    );
                }
                if (index, sub) == (0x6040, 0) {
                    self.apply_controlword(value as u16);
                }
                out.push(sdo::written(node, index, sub));
            }
            0x40 => {
                let value = match index {
                    0x6041 => self.state.statusword() as u32,
                    0x6064 => self.position as i32 as u32,
                    0x606C => self.velocity.round() as i32 as u32,
                    _ => entry.value,
                };
                out.push(sdo::value(node, index, sub, value, 4));
            }
            _ => out.push(sdo::abort(node, index, sub, 0x0504_0001)),
        }
    }

    fn boot(&mut self, now: Duration, out: &mut Vec<Frame>) {
        self.booted = true;
        self.nmt = NmtState::PreOperational;
        self.last_heartbeat = now;
        out.push(Frame::new(cob::HEARTBEAT + self.spec.node as u32, &[0x00]));
    }

    fn accel_wire(&self, a: f64) -> f64 {
        // Wire units per second per (m/s²): the unit conversion of a speed, taken per second.
        (self.spec.units.to_wire(1.0) as f64).abs() * a
    }
}

impl Device for Cia402Device {
    fn receive(&mut self, now: Duration, frame: &Frame, out: &mut Vec<Frame>) {
        if self.quiet || !self.booted || frame.extended {
            return;
        }
        // An emergency raised since the last tick goes out before any answer, as on a drive.
        out.append(&mut self.pending);
        let node = self.spec.node as u32;
        let d = frame.data();
        match frame.id {
            cob::NMT if d.len() >= 2 && (d[1] == 0 || d[1] as u32 == node) => match d[0] {
                nmt::START => self.nmt = NmtState::Operational,
                nmt::STOP => {
                    self.nmt = NmtState::Stopped;
                    if self.state == DriveState::OperationEnabled {
                        self.apply_controlword(controlword::QUICK_STOP);
                    }
                }
                nmt::PRE_OPERATIONAL => self.nmt = NmtState::PreOperational,
                nmt::RESET_NODE => {
                    self.reboot();
                    self.boot(now, out);
                }
                nmt::RESET_COMMUNICATION => {
                    self.host_heartbeat = None;
                    self.last_rpdo = None;
                    self.reset_dictionary();
                    self.boot(now, out);
                }
                _ => {}
            },
            cob::SYNC if d.is_empty() && self.nmt == NmtState::Operational => {
                let sw = self.state.statusword().to_le_bytes();
                let p = (self.position as i32).to_le_bytes();
                out.push(Frame::new(
                    cob::TPDO1 + node,
                    &[sw[0], sw[1], p[0], p[1], p[2], p[3]],
                ));
                let v = (self.velocity.round() as i32).to_le_bytes();
                out.push(Frame::new(cob::TPDO2 + node, &v));
            }
            id if id == cob::SDO_RX + node => self.sdo(frame, out),
            id if id == cob::RPDO1 + node && self.nmt == NmtState::Operational && d.len() >= 6 => {
                self.last_rpdo = Some(now);
                self.apply_controlword(u16::from_le_bytes([d[0], d[1]]));
                if self.state == DriveState::OperationEnabled {
                    self.target = i32::from_le_bytes([d[2], d[3], d[4], d[5]]);
                }
            }
            id if id == cob::HEARTBEAT + self.host_node() as u32 && self.host_node() != 0 => {
                self.host_heartbeat = Some(now);
            }
            _ => {}
        }
    }

    fn tick(&mut self, now: Duration, out: &mut Vec<Frame>) {
        let dt = (now - self.last_tick).as_secs_f64();
        self.last_tick = now;
        if !self.quiet {
            if !self.booted {
                self.boot(now, out);
            }
            out.append(&mut self.pending);
            let period = Duration::from_millis(self.get(0x1017, 0) as u64);
            if !period.is_zero() && now - self.last_heartbeat >= period {
                self.last_heartbeat = now;
                out.push(Frame::new(
                    cob::HEARTBEAT + self.spec.node as u32,
                    &[self.nmt.byte()],
                ));
            }
        }
        // The drive's own watchdogs run whether or not it can talk.
        let consumer = Duration::from_millis((self.get(0x1016, 1) & 0xFFFF) as u64);
        if let Some(t) = self.host_heartbeat
            && !consumer.is_zero()
            && now - t > consumer
        {
            self.host_heartbeat = None;
            self.fault(0x8130);
        }
        let deadline = Duration::from_millis(self.get(0x1400, 5) as u64);
        if let Some(t) = self.last_rpdo
            && !deadline.is_zero()
            && self.state == DriveState::OperationEnabled
            && now - t > deadline
        {
            self.last_rpdo = None;
            self.fault(0x8250);
        }
        if self.quiet {
            self.pending.clear();
        }
        let (goal, rate) = match self.state {
            DriveState::OperationEnabled if self.last_controlword & controlword::HALT == 0 => {
                (self.target as f64, self.spec.acceleration)
            }
            DriveState::OperationEnabled => (0.0, self.spec.acceleration),
            DriveState::QuickStopActive | DriveState::FaultReaction => {
                (0.0, self.spec.quick_stop_deceleration)
            }
            _ => {
                self.velocity = 0.0;
                (0.0, 0.0)
            }
        };
        let step = self.accel_wire(rate) * dt;
        self.velocity += (goal - self.velocity).clamp(-step, step);
        if self.velocity == 0.0 {
            match self.state {
                DriveState::QuickStopActive => self.state = DriveState::SwitchOnDisabled,
                DriveState::FaultReaction => self.state = DriveState::Fault,
                _ => {}
            }
        }
    }

    fn wheel_speeds(&self) -> [(Side, f64); 2] {
        let v = self.spec.units.from_wire(self.velocity.round() as i32);
        let other = match self.spec.side {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        };
        [(self.spec.side, v), (other, f64::NAN)]
    }

    fn set_wheel_turns(&mut self, left: f64, right: f64) {
        let turns = match self.spec.side {
            Side::Left => left,
            Side::Right => right,
        };
        self.position = self.spec.position_offset + self.spec.units.counts(turns);
    }

    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}
