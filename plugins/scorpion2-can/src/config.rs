//! The `config:` map of `drive: {plugin: scorpion2-can}`: the interface, the wire profile and
//! its section, and the simulated drives' dynamics when the interface is `sim`.

use crate::cia402::link::Cia402Config;
use crate::frame_map::FrameMapConfig;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Which wire protocol the crawler speaks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub enum ProfileName {
    /// CANopen drives with the CiA 402 profile (section `cia402`).
    #[serde(rename = "cia402")]
    Cia402,
    /// Frames described field by field (section `frame_map`).
    #[serde(rename = "frame-map")]
    FrameMap,
}

/// The simulated drives on `interface: sim`.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SimDrives {
    /// Acceleration of the wheels, mm/s².
    #[serde(default = "acceleration")]
    pub acceleration_mm_s2: f64,
    /// Quick-stop deceleration, mm/s².
    #[serde(default = "deceleration")]
    pub quick_stop_deceleration_mm_s2: f64,
    /// The drives' encoder readings at power-on, counts (to exercise wrap-around).
    #[serde(default)]
    pub position_offset: i64,
    /// A fault to inject, to rehearse how a mission ends when the drives fail.
    #[serde(default)]
    pub fault: Option<SimFault>,
}

/// What goes wrong with the simulated drives, and when.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SimFault {
    /// Time after enable, s.
    pub after_s: f64,
    /// What happens.
    pub kind: SimFaultKind,
    /// Which device: the CiA 402 node id (default: the first node); ignored for frame-map.
    #[serde(default)]
    pub node: Option<u8>,
    /// Error code of an `emergency` (CiA 402) or the crawler's fault code (frame-map).
    #[serde(default = "overcurrent")]
    pub code: u16,
}

fn overcurrent() -> u16 {
    0x2310
}

/// Injectable faults.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, JsonSchema, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum SimFaultKind {
    /// The device stops sending and listening.
    Quiet,
    /// The device raises an emergency (or the crawler its fault flag).
    Emergency,
    /// The device power-cycles (CiA 402).
    Reboot,
    /// The planner's CAN controller goes bus-off.
    BusOff,
}

impl Default for SimDrives {
    fn default() -> Self {
        SimDrives {
            acceleration_mm_s2: acceleration(),
            quick_stop_deceleration_mm_s2: deceleration(),
            position_offset: 0,
            fault: None,
        }
    }
}

fn acceleration() -> f64 {
    1000.0
}
fn deceleration() -> f64 {
    3000.0
}

/// The whole configuration.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// SocketCAN interface (`can0`, `vcan0`), or `sim`: an in-memory bus with simulated drives
    /// speaking the same profile, moving the simulator's crawler.
    #[serde(default = "can0")]
    pub interface: String,
    /// The wire profile.
    pub profile: ProfileName,
    /// Settings of the `cia402` profile.
    #[serde(default)]
    pub cia402: Option<Cia402Config>,
    /// Settings of the `frame-map` profile.
    #[serde(default)]
    pub frame_map: Option<FrameMapConfig>,
    /// The simulated drives (interface `sim` only).
    #[serde(default)]
    pub sim: SimDrives,
}

fn can0() -> String {
    "can0".into()
}

impl Config {
    /// Parses the JSON text the host hands over and checks it; messages name the field.
    pub fn from_json(text: &str) -> Result<Config, String> {
        if matches!(text.trim(), "" | "null") {
            return Err(
                "config: the scorpion2-can drive needs a config map (interface, profile and its section)"
                    .into(),
            );
        }
        let c: Config = serde_json::from_str(text).map_err(|e| e.to_string())?;
        c.check()?;
        Ok(c)
    }

    /// Checks the values.
    pub fn check(&self) -> Result<(), String> {
        if self.interface.is_empty() {
            return Err("interface: empty (a SocketCAN interface such as can0, or sim)".into());
        }
        match (self.profile, &self.cia402, &self.frame_map) {
            (ProfileName::Cia402, Some(c), None) => c.check()?,
            (ProfileName::FrameMap, None, Some(f)) => f.check()?,
            (ProfileName::Cia402, _, Some(_)) => {
                return Err("frame_map: given, but profile is cia402".into());
            }
            (ProfileName::FrameMap, Some(_), _) => {
                return Err("cia402: given, but profile is frame-map".into());
            }
            (ProfileName::Cia402, None, _) => {
                return Err("cia402: profile cia402 needs a cia402 section (nodes, ...)".into());
            }
            (ProfileName::FrameMap, _, None) => {
                return Err(
                    "frame_map: profile frame-map needs a frame_map section (command, feedback, ...)"
                        .into(),
                );
            }
        }
        let s = &self.sim;
        for (name, v) in [
            ("sim.acceleration_mm_s2", s.acceleration_mm_s2),
            (
                "sim.quick_stop_deceleration_mm_s2",
                s.quick_stop_deceleration_mm_s2,
            ),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name}: {v} must be a positive number"));
            }
        }
        if let Some(f) = &s.fault {
            if !(f.after_s.is_finite() && f.after_s >= 0.0) {
                return Err(format!(
                    "sim.fault.after_s: {} must be a time ≥ 0 s",
                    f.after_s
                ));
            }
            if let (Some(n), Some(c)) = (f.node, &self.cia402)
                && !c.nodes.iter().any(|x| x.node_id == n)
            {
                return Err(format!("sim.fault.node: {n} is not one of cia402.nodes"));
            }
            if f.kind == SimFaultKind::Reboot && self.profile == ProfileName::FrameMap {
                return Err("sim.fault.kind: reboot exists only for cia402 drives".into());
            }
        }
        Ok(())
    }
}
