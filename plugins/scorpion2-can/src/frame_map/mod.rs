//! The frame-map profile: a crawler whose CAN frames are described in the mission, not in code.
//! A command frame (wheel speeds, enable and e-stop flags, rolling counter), feedback frames
//! (encoder counts, speeds, fault flag and code), a host heartbeat frame, and which frames
//! prove the crawler is alive. Signals follow the DBC convention:
//! `physical = raw × scale + offset`, speeds in mm/s, encoder counts in wheel-encoder counts.

pub mod device;
pub mod field;
pub mod link;

pub use field::{Endian, Field, Flag};

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The frame the planner sends every cycle.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CommandFrame {
    /// CAN identifier.
    pub id: u32,
    /// 29-bit identifier.
    #[serde(default)]
    pub extended: bool,
    /// Data length, bytes.
    #[serde(default = "eight")]
    pub length: u8,
    /// Left wheel speed signal, mm/s (a negative scale inverts it).
    pub left_speed: Field,
    /// Right wheel speed signal, mm/s.
    pub right_speed: Field,
    /// Set while the planner wants the motors powered.
    #[serde(default)]
    pub enable: Option<Flag>,
    /// Set to e-stop (quick stop).
    #[serde(default)]
    pub estop: Option<Flag>,
    /// Set once to clear the crawler's latched fault.
    #[serde(default)]
    pub fault_reset: Option<Flag>,
    /// Rolling counter, incremented every frame so the crawler can tell a stuck sender.
    #[serde(default)]
    pub counter: Option<Field>,
}

/// A frame the crawler sends.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FeedbackFrame {
    /// CAN identifier.
    pub id: u32,
    /// 29-bit identifier.
    #[serde(default)]
    pub extended: bool,
    /// Data length, bytes.
    #[serde(default = "eight")]
    pub length: u8,
    /// How often the crawler sends it, ms.
    pub period_ms: u16,
    /// Left encoder, wheel-encoder counts (wrapping at the signal's width).
    #[serde(default)]
    pub left_counts: Option<Field>,
    /// Right encoder, counts.
    #[serde(default)]
    pub right_counts: Option<Field>,
    /// Left wheel speed, mm/s.
    #[serde(default)]
    pub left_speed: Option<Field>,
    /// Right wheel speed, mm/s.
    #[serde(default)]
    pub right_speed: Option<Field>,
    /// Set while the crawler has a latched fault.
    #[serde(default)]
    pub fault: Option<Flag>,
    /// The crawler's fault code.
    #[serde(default)]
    pub fault_code: Option<Field>,
    /// Set while the motors are powered.
    #[serde(default)]
    pub enabled: Option<Flag>,
}

/// The planner's heartbeat frame.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct HeartbeatFrame {
    /// CAN identifier.
    pub id: u32,
    /// 29-bit identifier.
    #[serde(default)]
    pub extended: bool,
    /// Period, ms.
    pub period_ms: u16,
    /// Its bytes.
    #[serde(default)]
    pub data: Vec<u8>,
}

/// The frame-map profile's settings.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FrameMapConfig {
    /// The command frame.
    pub command: CommandFrame,
    /// The feedback frames.
    pub feedback: Vec<FeedbackFrame>,
    /// The planner's heartbeat, if the crawler watches one.
    #[serde(default)]
    pub heartbeat: Option<HeartbeatFrame>,
    /// The frames whose absence means the crawler is gone (default: every feedback frame).
    #[serde(default)]
    pub alive: Vec<u32>,
    /// Silence after which a frame of `alive` counts as lost, ms.
    #[serde(default = "alive_timeout_ms")]
    pub alive_timeout_ms: u16,
    /// The crawler's own command timeout, ms: it stops if no command frame arrives for this
    /// long (a firmware property; the simulated crawler honours it).
    #[serde(default = "alive_timeout_ms")]
    pub command_timeout_ms: u16,
    /// Wait for the first feedback at bring-up, ms.
    #[serde(default = "enable_timeout_ms")]
    pub enable_timeout_ms: u16,
    /// Encoder counts per wheel revolution (default: the mission's).
    #[serde(default)]
    pub counts_per_rev: Option<f64>,
}

fn eight() -> u8 {
    8
}
fn alive_timeout_ms() -> u16 {
    250
}
fn enable_timeout_ms() -> u16 {
    1000
}

impl FrameMapConfig {
    /// The frames that prove the crawler alive.
    pub fn alive_ids(&self) -> Vec<u32> {
        if self.alive.is_empty() {
            self.feedback.iter().map(|f| f.id).collect()
        } else {
            self.alive.clone()
        }
    }

    /// Checks that every signal fits its frame and the frames make sense; messages name the
    /// field (under `frame_map.`).
    pub fn check(&self) -> Result<(), String> {
        let c = &self.command;
        check_id("frame_map.command", c.id, c.extended)?;
        check_len("frame_map.command", c.length)?;
        let mut used = Vec::new();
        c.left_speed
            .check("frame_map.command.left_speed", c.length, &mut used)?;
        c.right_speed
            .check("frame_map.command.right_speed", c.length, &mut used)?;
        for (name, f) in [
            ("enable", &c.enable),
            ("estop", &c.estop),
            ("fault_reset", &c.fault_reset),
        ] {
            if let Some(f) = f {
                f.check(&format!("frame_map.command.{name}"), c.length, &mut used)?;
            }
        }
        if let Some(f) = &c.counter {
            f.check("frame_map.command.counter", c.length, &mut used)?;
        }
        if self.feedback.is_empty() {
            return Err("frame_map.feedback: at least one feedback frame is needed".into());
        }
        let mut left = false;
        let mut right = false;
        for (i, f) in self.feedback.iter().enumerate() {
            let at = format!("frame_map.feedback[{i}]");
            check_id(&at, f.id, f.extended)?;
            check_len(&at, f.length)?;
            if f.id == c.id {
                return Err(format!("{at}.id: 0x{:X} is the command frame's id", f.id));
            }
            if f.period_ms == 0 {
                return Err(format!("{at}.period_ms: 0 is not a period"));
            }
            let mut used = Vec::new();
            for (name, s) in [
                ("left_counts", &f.left_counts),
                ("right_counts", &f.right_counts),
                ("left_speed", &f.left_speed),
                ("right_speed", &f.right_speed),
                ("fault_code", &f.fault_code),
            ] {
                if let Some(s) = s {
                    s.check(&format!("{at}.{name}"), f.length, &mut used)?;
                }
            }
            for (name, s) in [("fault", &f.fault), ("enabled", &f.enabled)] {
                if let Some(s) = s {
                    s.check(&format!("{at}.{name}"), f.length, &mut used)?;
                }
            }
            left |= f.left_counts.is_some();
            right |= f.right_counts.is_some();
        }
        if !(left && right) {
            return Err(
                "frame_map.feedback: no frame carries left_counts and right_counts (odometry needs both encoders)"
                    .into(),
            );
        }
        for id in &self.alive {
            if !self.feedback.iter().any(|f| f.id == *id) {
                return Err(format!(
                    "frame_map.alive: 0x{id:X} is not one of the feedback frames"
                ));
            }
        }
        for f in &self.feedback {
            if self.alive_ids().contains(&f.id) && f.period_ms >= self.alive_timeout_ms {
                return Err(format!(
                    "frame_map.alive_timeout_ms: {} ms is not longer than frame 0x{:X}'s period ({} ms)",
                    self.alive_timeout_ms, f.id, f.period_ms
                ));
            }
        }
        if let Some(h) = &self.heartbeat {
            check_id("frame_map.heartbeat", h.id, h.extended)?;
            if h.data.len() > 8 {
                return Err(format!(
                    "frame_map.heartbeat.data: {} bytes do not fit a CAN frame",
                    h.data.len()
                ));
            }
            if h.period_ms == 0 {
                return Err("frame_map.heartbeat.period_ms: 0 is not a period".into());
            }
        }
        if let Some(c) = self.counts_per_rev
            && !(c.is_finite() && c > 0.0)
        {
            return Err(format!(
                "frame_map.counts_per_rev: {c} must be a positive number"
            ));
        }
        Ok(())
    }
}

fn check_id(at: &str, id: u32, extended: bool) -> Result<(), String> {
    let max = if extended { 0x1FFF_FFFF } else { 0x7FF };
    if id > max {
        return Err(format!(
            "{at}.id: 0x{id:X} does not fit a {} identifier (max 0x{max:X})",
            if extended { "29-bit" } else { "11-bit" }
        ));
    }
    Ok(())
}

fn check_len(at: &str, len: u8) -> Result<(), String> {
    if len == 0 || len > 8 {
        return Err(format!("{at}.length: {len} is not 1–8 bytes"));
    }
    Ok(())
}
