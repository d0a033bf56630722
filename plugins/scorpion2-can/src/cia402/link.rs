//! The host side of the CiA 402 profile: bring-up (NMT reset, SDO configuration of heartbeats,
//! deadline and PDO mapping, NMT start, the power state machine to operation enabled), the
//! cyclic RPDO + SYNC + host heartbeat, and the watch on every node's heartbeat, emergencies,
//! boot-ups and statusword.

use super::emcy::{Emergency, code_text};
use super::sdo::{self, Reply};
use super::{DriveState, NmtState, cob, controlword, nmt};
use crate::driver::{Io, Link, Motion, NodeReport};
use crate::fault::DriveFault;
use crate::frame::{BusEvent, Frame};
use crate::units::{Side, Unwrap, VelocityUnit, WheelUnits};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::time::Duration;

/// One extra SDO write made at bring-up (vendor settings: current limits, ramps, ...).
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SdoWrite {
    /// Object index.
    pub index: u16,
    /// Sub-index.
    #[serde(default)]
    pub sub: u8,
    /// Value (two's complement for signed objects).
    pub value: u32,
    /// Size in bytes: 1, 2 or 4.
    pub size: u8,
}

/// One drive node.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct NodeConfig {
    /// CANopen node id, 1–127.
    pub node_id: u8,
    /// The side it drives.
    pub side: Side,
    /// Mounted mirrored: positive velocity drives the crawler backwards.
    #[serde(default)]
    pub invert: bool,
    /// Encoder counts per motor revolution (default: the mission's `encoder_counts_per_rev`).
    #[serde(default)]
    pub counts_per_rev: Option<f64>,
    /// Motor revolutions per wheel revolution.
    #[serde(default = "one")]
    pub gear_ratio: f64,
    /// Unit of the velocity objects 0x60FF / 0x606C.
    #[serde(default)]
    pub velocity_unit: VelocityUnit,
    /// Extra SDO writes made to this node at bring-up, in order.
    #[serde(default)]
    pub sdo: Vec<SdoWrite>,
}

fn one() -> f64 {
    1.0
}

impl NodeConfig {
    /// The node's units on wheels of `radius` m, with the mission's `counts_per_rev` unless the
    /// node gives its own.
    pub fn units(&self, radius: f64, counts_per_rev: f64) -> WheelUnits {
        WheelUnits {
            radius,
            counts_per_rev: self.counts_per_rev.unwrap_or(counts_per_rev),
            gear_ratio: self.gear_ratio,
            velocity_unit: self.velocity_unit,
            invert: self.invert,
        }
    }
}

/// The CiA 402 profile's settings.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Cia402Config {
    /// The drives, one per wheel or per side.
    pub nodes: Vec<NodeConfig>,
    /// The planner's own node id, which its heartbeat carries (0x700 + id).
    #[serde(default = "host_node")]
    pub host_node: u8,
    /// Heartbeat period of the planner and of every drive, ms.
    #[serde(default = "heartbeat_ms")]
    pub heartbeat_ms: u16,
    /// Silence after which a heartbeat counts as lost, ms: the planner's limit for the drives,
    /// and the drives' limit for the planner (object 0x1016).
    #[serde(default = "heartbeat_timeout_ms")]
    pub heartbeat_timeout_ms: u16,
    /// The drives zero their velocity and fault if no command arrives for this long, ms
    /// (RPDO deadline, object 0x1400:05).
    #[serde(default = "command_timeout_ms")]
    pub command_timeout_ms: u16,
    /// Wait for each SDO answer, ms.
    #[serde(default = "sdo_timeout_ms")]
    pub sdo_timeout_ms: u16,
    /// Wait for boot-up after NMT reset, and for the state machine to reach operation
    /// enabled, ms.
    #[serde(default = "enable_timeout_ms")]
    pub enable_timeout_ms: u16,
    /// Reset communication (NMT 0x82) at bring-up and wait for every node's boot-up.
    #[serde(default = "yes")]
    pub reset_on_start: bool,
    /// Write the PDO mapping (RPDO1 controlword + target velocity; TPDO1 statusword +
    /// position; TPDO2 velocity). Off for drives whose mapping is fixed in their firmware.
    #[serde(default = "yes")]
    pub map_pdos: bool,
    /// Profile acceleration written to 0x6083, wire units/s (none: the drive's own).
    #[serde(default)]
    pub profile_acceleration: Option<u32>,
    /// Quick-stop deceleration written to 0x6085, wire units/s (none: the drive's own).
    #[serde(default)]
    pub quick_stop_deceleration: Option<u32>,
}

fn host_node() -> u8 {
    0x7F
}
fn heartbeat_ms() -> u16 {
    100
}
fn heartbeat_timeout_ms() -> u16 {
    350
}
fn command_timeout_ms() -> u16 {
    250
}
fn sdo_timeout_ms() -> u16 {
    200
}
fn enable_timeout_ms() -> u16 {
    2000
}
fn yes() -> bool {
    true
}

impl Cia402Config {
    /// Checks the values; messages name the field (under `cia402.`).
    pub fn check(&self) -> Result<(), String> {
        if self.nodes.is_empty() {
            return Err("cia402.nodes: at least one drive node is needed".into());
        }
        for side in [Side::Left, Side::Right] {
            if !self.nodes.iter().any(|n| n.side == side) {
                return Err(format!("cia402.nodes: no node drives the {side} side"));
            }
        }
        for (i, n) in self.nodes.iter().enumerate() {
            if !(1..=127).contains(&n.node_id) {
                return Err(format!(
                    "cia402.nodes[{i}].node_id: {} is not a CANopen node id (1–127)",
                    n.node_id
                ));
            }
            if self.nodes[..i].iter().any(|m| m.node_id == n.node_id) {
                return Err(format!(
                    "cia402.nodes[{i}].node_id: node {} is listed twice",
                    n.node_id
                ));
            }
            if n.node_id == self.host_node {
                return Err(format!(
                    "cia402.nodes[{i}].node_id: {} is the planner's own host_node",
                    n.node_id
                ));
            }
            if !(n.gear_ratio.is_finite() && n.gear_ratio > 0.0) {
                return Err(format!(
                    "cia402.nodes[{i}].gear_ratio: {} must be a positive number",
                    n.gear_ratio
                ));
            }
            if let Some(c) = n.counts_per_rev
                && !(c.is_finite() && c > 0.0)
            {
                return Err(format!(
                    "cia402.nodes[{i}].counts_per_rev: {c} must be a positive number"
                ));
            }
            for (j, w) in n.sdo.iter().enumerate() {
                if ![1, 2, 4].contains(&w.size) {
                    return Err(format!(
                        "cia402.nodes[{i}].sdo[{j}].size: {} is not 1, 2 or 4 bytes",
                        w.size
                    ));
                }
            }
        }
        if !(1..=127).contains(&self.host_node) {
            return Err(format!(
                "cia402.host_node: {} is not a CANopen node id (1–127)",
                self.host_node
            ));
        }
        if self.heartbeat_ms == 0 {
            return Err("cia402.heartbeat_ms: 0 would turn the heartbeats off".into());
        }
        if self.heartbeat_timeout_ms <= self.heartbeat_ms {
            return Err(format!(
                "cia402.heartbeat_timeout_ms: {} must exceed heartbeat_ms ({}), or every beat is late",
                self.heartbeat_timeout_ms, self.heartbeat_ms
            ));
        }
        if self.command_timeout_ms == 0 {
            return Err(
                "cia402.command_timeout_ms: 0 would let the drives run on without commands".into(),
            );
        }
        Ok(())
    }
}

struct Node {
    cfg: NodeConfig,
    units: WheelUnits,
    nmt: Option<NmtState>,
    heartbeat: Option<Duration>,
    statusword: Option<u16>,
    position: Unwrap,
    velocity: i32,
    emergency: Option<Emergency>,
    up: bool,
}

impl Node {
    fn name(&self) -> String {
        format!("node {} ({})", self.cfg.node_id, self.cfg.side)
    }

    fn state(&self) -> Option<DriveState> {
        self.statusword.map(DriveState::from_statusword)
    }
}

/// The CiA 402 link.
pub struct Cia402 {
    cfg: Cia402Config,
    nodes: Vec<Node>,
    last_heartbeat_sent: Option<Duration>,
}

impl Cia402 {
    /// A link to the drives of `cfg`, on wheels of `radius` m with `counts_per_rev` encoders
    /// unless a node says otherwise.
    pub fn new(cfg: Cia402Config, radius: f64, counts_per_rev: f64) -> Cia402 {
        let nodes = cfg
            .nodes
            .iter()
            .map(|n| Node {
                units: n.units(radius, counts_per_rev),
                cfg: n.clone(),
                nmt: None,
                heartbeat: None,
                statusword: None,
                position: Unwrap::default(),
                velocity: 0,
                emergency: None,
                up: false,
            })
            .collect();
        Cia402 {
            cfg,
            nodes,
            last_heartbeat_sent: None,
        }
    }

    fn node_index(&self, id: u32, base: u32) -> Option<usize> {
        let n = id.checked_sub(base)?;
        self.nodes.iter().position(|x| x.cfg.node_id as u32 == n)
    }

    fn heartbeat_if_due(&mut self, io: &mut Io) -> Result<(), DriveFault> {
        let now = io.now();
        let period = Duration::from_millis(self.cfg.heartbeat_ms as u64);
        if self.last_heartbeat_sent.is_none_or(|t| now - t >= period) {
            self.last_heartbeat_sent = Some(now);
            io.send(Frame::new(
                cob::HEARTBEAT + self.cfg.host_node as u32,
                &[NmtState::Operational.byte()],
            ))?;
        }
        Ok(())
    }

    /// Waits until `done` holds or `deadline`, taking in every frame meanwhile.
    fn wait_for(
        &mut self,
        io: &mut Io,
        deadline: Duration,
        mut done: impl FnMut(&Cia402, &Frame) -> Option<Result<(), DriveFault>>,
    ) -> Option<Result<(), DriveFault>> {
        loop {
            if let Err(e) = self.heartbeat_if_due(io) {
                return Some(Err(e));
            }
            let now = io.now();
            if now >= deadline {
                return None;
            }
            let wait = (deadline - now).min(Duration::from_millis(10));
            match io.bus.recv(wait) {
                Ok(Some(BusEvent::Frame(f))) => {
                    if let Some(r) = done(self, &f) {
                        return Some(r);
                    }
                    if let Err(e) = self.handle(&BusEvent::Frame(f), io.now(), false) {
                        return Some(Err(e));
                    }
                }
                Ok(Some(BusEvent::State(s))) => {
                    if s == crate::frame::BusState::BusOff {
                        return Some(Err(DriveFault::Bus(s)));
                    }
                }
                Ok(None) => {}
                Err(e) => return Some(Err(DriveFault::Link(e))),
            }
        }
    }

    fn sdo_write(&mut self, io: &mut Io, i: usize, w: &SdoWrite) -> Result<(), DriveFault> {
        let node = self.nodes[i].cfg.node_id;
        io.send(sdo::download(node, w.index, w.sub, w.value, w.size))?;
        let deadline = io.now() + Duration::from_millis(self.cfg.sdo_timeout_ms as u64);
        let (index, sub) = (w.index, w.sub);
        let reply_id = cob::SDO_TX + node as u32;
        let r = self.wait_for(io, deadline, |link, f| {
            if f.id != reply_id {
                return None;
            }
            match sdo::reply(f, index, sub)? {
                Reply::Written => Some(Ok(())),
                Reply::Abort(code) => Some(Err(DriveFault::SdoAbort {
                    node: link.nodes[i].name(),
                    op: "write",
                    index,
                    sub,
                    code,
                    text: sdo::abort_text(code),
                })),
                Reply::Value(_) => None,
            }
        });
        r.unwrap_or_else(|| {
            Err(DriveFault::NoAnswer {
                node: self.nodes[i].name(),
                what: format!(
                    "no answer to the SDO write of 0x{index:04X}:{sub:02X} within {} ms",
                    self.cfg.sdo_timeout_ms
                ),
            })
        })
    }

    /// The SDO writes that configure node `i`, in order.
    fn configuration(&self, i: usize) -> Vec<SdoWrite> {
        let c = &self.cfg;
        let n = self.nodes[i].cfg.node_id as u32;
        let w = |index, sub, value, size| SdoWrite {
            index,
            sub,
            value,
            size,
        };
        let mut v = vec![
            w(0x1017, 0, c.heartbeat_ms as u32, 2),
            w(
                0x1016,
                1,
                ((c.host_node as u32) << 16) | c.heartbeat_timeout_ms as u32,
                4,
            ),
            w(0x6060, 0, 3, 1),
        ];
        if c.map_pdos {
            // CiA 301 §7.5.2: invalidate the PDO, clear its mapping, write the entries, set
            // their count, set the transmission type, validate the PDO again.
            let mut pdo = |comm: u16, cob_id: u32, entries: &[u32], transmission: u32| {
                let mapping = comm + 0x200;
                v.push(w(comm, 1, 0x8000_0000 | cob_id, 4));
                v.push(w(mapping, 0, 0, 1));
                for (k, e) in entries.iter().enumerate() {
                    v.push(w(mapping, k as u8 + 1, *e, 4));
                }
                v.push(w(mapping, 0, entries.len() as u32, 1));
                v.push(w(comm, 2, transmission, 1));
                v.push(w(comm, 1, cob_id, 4));
            };
            // RPDO1 acts on arrival (type 0xFF); the TPDOs answer every SYNC (type 1).
            pdo(0x1400, cob::RPDO1 + n, &[0x6040_0010, 0x60FF_0020], 0xFF);
            pdo(0x1800, cob::TPDO1 + n, &[0x6041_0010, 0x6064_0020], 1);
            pdo(0x1801, cob::TPDO2 + n, &[0x606C_0020], 1);
        }
        v.push(w(0x1400, 5, c.command_timeout_ms as u32, 2));
        if let Some(a) = c.profile_acceleration {
            v.push(w(0x6083, 0, a, 4));
        }
        if let Some(d) = c.quick_stop_deceleration {
            v.push(w(0x6085, 0, d, 4));
        }
        v.extend(self.nodes[i].cfg.sdo.iter().cloned());
        v
    }

    fn send_pdos(&mut self, io: &mut Io, per_node: &[(u16, i32)]) -> Result<(), DriveFault> {
        for (n, (cw, v)) in self.nodes.iter().zip(per_node) {
            let c = cw.to_le_bytes();
            let t = v.to_le_bytes();
            io.send(Frame::new(
                cob::RPDO1 + n.cfg.node_id as u32,
                &[c[0], c[1], t[0], t[1], t[2], t[3]],
            ))?;
        }
        io.send(Frame::new(cob::SYNC, &[]))?;
        self.heartbeat_if_due(io)
    }
}

impl Link for Cia402 {
    fn bring_up(&mut self, io: &mut Io, clear_faults: bool) -> Result<(), DriveFault> {
        for n in &mut self.nodes {
            n.up = false;
            n.statusword = None;
            n.position = Unwrap::default();
        }
        let limit = Duration::from_millis(self.cfg.enable_timeout_ms as u64);
        if self.cfg.reset_on_start {
            for n in &mut self.nodes {
                n.nmt = None;
            }
            io.send(Frame::new(cob::NMT, &[nmt::RESET_COMMUNICATION, 0]))?;
            let deadline = io.now() + limit;
            let r = self.wait_for(io, deadline, |link, f| {
                let i = link.node_index(f.id, cob::HEARTBEAT)?;
                let booted = f.data().first() == Some(&0);
                let others = link
                    .nodes
                    .iter()
                    .enumerate()
                    .all(|(j, n)| j == i || n.nmt == Some(NmtState::BootUp));
                (booted && others).then_some(Ok(()))
            });
            match r {
                Some(r) => r?,
                None => {
                    let missing: Vec<String> = self
                        .nodes
                        .iter()
                        .filter(|n| n.nmt != Some(NmtState::BootUp))
                        .map(Node::name)
                        .collect();
                    return Err(DriveFault::NoAnswer {
                        node: missing.join(", "),
                        what: format!(
                            "no boot-up message within {} ms of NMT reset communication (check power, wiring, bit rate and node id)",
                            self.cfg.enable_timeout_ms
                        ),
                    });
                }
            }
            for n in &mut self.nodes {
                n.nmt = Some(NmtState::PreOperational);
            }
        } else {
            io.send(Frame::new(cob::NMT, &[nmt::PRE_OPERATIONAL, 0]))?;
        }
        for i in 0..self.nodes.len() {
            for w in self.configuration(i) {
                self.sdo_write(io, i, &w)?;
            }
        }
        io.send(Frame::new(cob::NMT, &[nmt::START, 0]))?;
        for n in &mut self.nodes {
            n.nmt = Some(NmtState::Operational);
            n.heartbeat = Some(io.now());
        }
        // The power state machine, one transition per cycle, until every node is enabled.
        let deadline = io.now() + limit;
        let mut reset_sent = vec![false; self.nodes.len()];
        loop {
            let mut words = Vec::with_capacity(self.nodes.len());
            let mut all = true;
            for (i, n) in self.nodes.iter().enumerate() {
                let cw = match n.state() {
                    None => controlword::DISABLE_VOLTAGE,
                    Some(DriveState::OperationEnabled) => controlword::ENABLE_OPERATION,
                    Some(DriveState::Fault) if clear_faults => {
                        // Fault reset acts on the rising edge of bit 7: low first, then high.
                        let w = if reset_sent[i] {
                            controlword::FAULT_RESET
                        } else {
                            controlword::DISABLE_VOLTAGE
                        };
                        reset_sent[i] = true;
                        w
                    }
                    // Still decelerating from a fault: wait for it to settle into FAULT.
                    Some(DriveState::FaultReaction) => controlword::DISABLE_VOLTAGE,
                    Some(s @ DriveState::Fault) => {
                        return Err(DriveFault::DriveState {
                            node: n.name(),
                            state: s.to_string(),
                            statusword: n.statusword.unwrap_or(0),
                            hint: "; clear it with a reset (`planner drive check --reset`) once its cause is fixed",
                        });
                    }
                    Some(s) => s
                        .next_towards_enabled()
                        .unwrap_or(controlword::DISABLE_VOLTAGE),
                };
                all &= n.state() == Some(DriveState::OperationEnabled);
                words.push((cw, 0));
            }
            if all {
                break;
            }
            self.send_pdos(io, &words)?;
            let cycle_end = io.now() + Duration::from_millis(10);
            if let Some(r) = self.wait_for(io, cycle_end.min(deadline), |_, _| None) {
                r?;
            }
            if io.now() >= deadline {
                let n = self
                    .nodes
                    .iter()
                    .find(|n| n.state() != Some(DriveState::OperationEnabled))
                    .expect("a node is not enabled");
                return Err(DriveFault::NoAnswer {
                    node: n.name(),
                    what: format!(
                        "did not reach operation enabled within {} ms (last state: {})",
                        self.cfg.enable_timeout_ms,
                        n.state().map_or("no statusword".into(), |s| s.to_string())
                    ),
                });
            }
        }
        for n in &mut self.nodes {
            n.up = true;
            n.emergency = None;
        }
        Ok(())
    }

    fn send(&mut self, io: &mut Io, motion: Motion) -> Result<(), DriveFault> {
        let words: Vec<(u16, i32)> = self
            .nodes
            .iter()
            .map(|n| match motion {
                Motion::Run(l, r) => {
                    let v = match n.cfg.side {
                        Side::Left => l,
                        Side::Right => r,
                    };
                    (controlword::ENABLE_OPERATION, n.units.to_wire(v))
                }
                Motion::Halt => (controlword::ENABLE_OPERATION | controlword::HALT, 0),
                Motion::QuickStop => (controlword::QUICK_STOP, 0),
            })
            .collect();
        self.send_pdos(io, &words)
    }

    fn handle(&mut self, ev: &BusEvent, now: Duration, running: bool) -> Result<(), DriveFault> {
        let BusEvent::Frame(f) = ev else {
            return Ok(());
        };
        if f.extended {
            return Ok(());
        }
        let d = f.data();
        if let Some(i) = self.node_index(f.id, cob::HEARTBEAT)
            && let Some(&b) = d.first()
        {
            let n = &mut self.nodes[i];
            let state = NmtState::from_byte(b);
            n.heartbeat = Some(now);
            n.nmt = Some(state);
            if n.up && state == NmtState::BootUp {
                n.up = false;
                return Err(DriveFault::Rebooted { node: n.name() });
            }
            if n.up && state != NmtState::Operational {
                return Err(DriveFault::LeftOperational {
                    node: n.name(),
                    state: state.to_string(),
                });
            }
        } else if let Some(i) = self.node_index(f.id, cob::EMCY)
            && let Some(e) = Emergency::decode(d)
        {
            let n = &mut self.nodes[i];
            if e.code != 0 {
                n.emergency = Some(e);
                return Err(DriveFault::Emergency {
                    node: n.name(),
                    code: e.code,
                    text: code_text(e.code),
                    register: e.register,
                });
            }
        } else if let Some(i) = self.node_index(f.id, cob::TPDO1)
            && d.len() >= 6
        {
            let n = &mut self.nodes[i];
            let sw = u16::from_le_bytes([d[0], d[1]]);
            n.statusword = Some(sw);
            n.position
                .feed(i32::from_le_bytes([d[2], d[3], d[4], d[5]]) as i64, 32);
            let s = DriveState::from_statusword(sw);
            if n.up && matches!(s, DriveState::Fault | DriveState::FaultReaction) {
                return Err(DriveFault::DriveState {
                    node: n.name(),
                    state: s.to_string(),
                    statusword: sw,
                    hint: "",
                });
            }
            if n.up && running && s != DriveState::OperationEnabled {
                return Err(DriveFault::DriveState {
                    node: n.name(),
                    state: s.to_string(),
                    statusword: sw,
                    hint: " while it should be operation enabled",
                });
            }
        } else if let Some(i) = self.node_index(f.id, cob::TPDO2)
            && d.len() >= 4
        {
            self.nodes[i].velocity = i32::from_le_bytes([d[0], d[1], d[2], d[3]]);
        }
        Ok(())
    }

    fn watch(&mut self, now: Duration) -> Result<(), DriveFault> {
        let limit = Duration::from_millis(self.cfg.heartbeat_timeout_ms as u64);
        for n in &mut self.nodes {
            if let (true, Some(t)) = (n.up, n.heartbeat)
                && now.saturating_sub(t) > limit
            {
                n.up = false;
                return Err(DriveFault::NodeQuiet {
                    node: n.name(),
                    silent_ms: (now - t).as_millis() as u64,
                    limit_ms: limit.as_millis() as u64,
                });
            }
        }
        Ok(())
    }

    fn wheel_turns(&self) -> (f64, f64) {
        let mut sum = [(0.0, 0u32); 2];
        for n in &self.nodes {
            let s = &mut sum[n.cfg.side as usize];
            s.0 += n.units.turns(n.position.total());
            s.1 += 1;
        }
        let mean = |(t, k): (f64, u32)| if k == 0 { 0.0 } else { t / k as f64 };
        (mean(sum[0]), mean(sum[1]))
    }

    fn report(&self) -> Vec<NodeReport> {
        self.nodes
            .iter()
            .map(|n| NodeReport {
                name: n.name(),
                link: n.nmt.map_or("not heard".into(), |s| s.to_string()),
                state: match n.state() {
                    Some(s) => format!("{s} (0x{:04X})", n.statusword.unwrap_or(0)),
                    None => "no statusword".into(),
                },
                turns: n.units.turns(n.position.total()),
                speed: n.units.from_wire(n.velocity),
                last_fault: n
                    .emergency
                    .map(|e| format!("emergency 0x{:04X} ({})", e.code, code_text(e.code))),
            })
            .collect()
    }
}
