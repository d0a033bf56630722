//! CANopen (CiA 301) with the CiA 402 drive profile in profile velocity mode: the wire format
//! shared by the host side ([`link`]) and the simulated drive ([`device`]).
//!
//! Identifiers are the CiA 301 predefined connection set: NMT 0x000, SYNC 0x080, EMCY
//! 0x080+node, TPDO1/2 0x180/0x280+node, RPDO1 0x200+node, SDO 0x600/0x580+node, heartbeat
//! 0x700+node. The process data this crate maps (and configures by SDO when asked):
//! RPDO1 = controlword (0x6040, u16) + target velocity (0x60FF, i32);
//! TPDO1 = statusword (0x6041, u16) + position actual (0x6064, i32);
//! TPDO2 = velocity actual (0x606C, i32). TPDOs are synchronous (sent on every SYNC).

pub mod device;
pub mod emcy;
pub mod link;
pub mod sdo;

/// NMT commands (byte 0 of an 0x000 frame).
pub mod nmt {
    /// Start remote node (to operational).
    pub const START: u8 = 0x01;
    /// Stop remote node.
    pub const STOP: u8 = 0x02;
    /// Enter pre-operational.
    pub const PRE_OPERATIONAL: u8 = 0x80;
    /// Reset node (application).
    pub const RESET_NODE: u8 = 0x81;
    /// Reset communication.
    pub const RESET_COMMUNICATION: u8 = 0x82;
}

/// NMT states as heartbeats carry them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NmtState {
    /// Boot-up message (the node has just (re)started).
    BootUp,
    /// Stopped.
    Stopped,
    /// Operational: PDOs flow.
    Operational,
    /// Pre-operational: SDO only.
    PreOperational,
    /// A byte no state has.
    Unknown(u8),
}

impl NmtState {
    /// From a heartbeat's byte.
    pub fn from_byte(b: u8) -> NmtState {
        match b & 0x7F {
            0x00 => NmtState::BootUp,
            0x04 => NmtState::Stopped,
            0x05 => NmtState::Operational,
            0x7F => NmtState::PreOperational,
            other => NmtState::Unknown(other),
        }
    }

    /// As a heartbeat's byte.
    pub fn byte(self) -> u8 {
        match self {
            NmtState::BootUp => 0x00,
            NmtState::Stopped => 0x04,
            NmtState::Operational => 0x05,
            NmtState::PreOperational => 0x7F,
            NmtState::Unknown(b) => b,
        }
    }
}

impl std::fmt::Display for NmtState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            NmtState::BootUp => write!(f, "boot-up"),
            NmtState::Stopped => write!(f, "stopped"),
            NmtState::Operational => write!(f, "operational"),
            NmtState::PreOperational => write!(f, "pre-operational"),
            NmtState::Unknown(b) => write!(f, "unknown NMT state 0x{b:02X}"),
        }
    }
}

/// Controlword commands (CiA 402 §6.3 device control).
pub mod controlword {
    /// Shutdown: to ready to switch on.
    pub const SHUTDOWN: u16 = 0x0006;
    /// Switch on.
    pub const SWITCH_ON: u16 = 0x0007;
    /// Enable operation.
    pub const ENABLE_OPERATION: u16 = 0x000F;
    /// Disable voltage.
    pub const DISABLE_VOLTAGE: u16 = 0x0000;
    /// Quick stop.
    pub const QUICK_STOP: u16 = 0x0002;
    /// Fault reset (acts on the rising edge of bit 7).
    pub const FAULT_RESET: u16 = 0x0080;
    /// Halt bit: decelerate and hold, staying enabled.
    pub const HALT: u16 = 0x0100;
}

/// The CiA 402 power state machine's states.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DriveState {
    /// Not ready to switch on.
    NotReady,
    /// Switch on disabled.
    SwitchOnDisabled,
    /// Ready to switch on.
    ReadyToSwitchOn,
    /// Switched on.
    SwitchedOn,
    /// Operation enabled: the motor follows the target velocity.
    OperationEnabled,
    /// Quick stop active.
    QuickStopActive,
    /// Fault reaction active.
    FaultReaction,
    /// Fault.
    Fault,
}

impl DriveState {
    /// Decodes a statusword.
    pub fn from_statusword(sw: u16) -> DriveState {
        if sw & 0x4F == 0x00 {
            DriveState::NotReady
        } else if sw & 0x4F == 0x40 {
            DriveState::SwitchOnDisabled
        } else if sw & 0x6F == 0x21 {
            DriveState::ReadyToSwitchOn
        } else if sw & 0x6F == 0x23 {
            DriveState::SwitchedOn
        } else if sw & 0x6F == 0x27 {
            DriveState::OperationEnabled
        } else if sw & 0x6F == 0x07 {
            DriveState::QuickStopActive
        } else if sw & 0x4F == 0x0F {
            DriveState::FaultReaction
        } else {
            DriveState::Fault
        }
    }

    /// The statusword bits of the state (voltage-enabled and remote bits set as a drive would).
    pub fn statusword(self) -> u16 {
        let remote = 0x0200;
        match self {
            DriveState::NotReady => remote,
            DriveState::SwitchOnDisabled => 0x0040 | remote,
            DriveState::ReadyToSwitchOn => 0x0031 | remote,
            DriveState::SwitchedOn => 0x0033 | remote,
            DriveState::OperationEnabled => 0x0037 | remote,
            DriveState::QuickStopActive => 0x0017 | remote,
            DriveState::FaultReaction => 0x001F | remote,
            DriveState::Fault => 0x0008 | remote,
        }
    }

    /// The controlword that moves a drive in this state one step towards operation enabled.
    pub fn next_towards_enabled(self) -> Option<u16> {
        match self {
            DriveState::SwitchOnDisabled | DriveState::NotReady => Some(controlword::SHUTDOWN),
            DriveState::ReadyToSwitchOn => Some(controlword::SWITCH_ON),
            DriveState::SwitchedOn => Some(controlword::ENABLE_OPERATION),
            DriveState::QuickStopActive => Some(controlword::ENABLE_OPERATION),
            _ => None,
        }
    }
}

impl std::fmt::Display for DriveState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            DriveState::NotReady => "not ready to switch on",
            DriveState::SwitchOnDisabled => "switch on disabled",
            DriveState::ReadyToSwitchOn => "ready to switch on",
            DriveState::SwitchedOn => "switched on",
            DriveState::OperationEnabled => "operation enabled",
            DriveState::QuickStopActive => "quick stop active",
            DriveState::FaultReaction => "fault reaction active",
            DriveState::Fault => "FAULT",
        })
    }
}

/// Function codes of the predefined connection set.
pub mod cob {
    /// NMT.
    pub const NMT: u32 = 0x000;
    /// SYNC.
    pub const SYNC: u32 = 0x080;
    /// Emergency, + node.
    pub const EMCY: u32 = 0x080;
    /// TPDO1, + node.
    pub const TPDO1: u32 = 0x180;
    /// RPDO1, + node.
    pub const RPDO1: u32 = 0x200;
    /// TPDO2, + node.
    pub const TPDO2: u32 = 0x280;
    /// SDO server → client, + node.
    pub const SDO_TX: u32 = 0x580;
    /// SDO client → server, + node.
    pub const SDO_RX: u32 = 0x600;
    /// Heartbeat / boot-up, + node.
    pub const HEARTBEAT: u32 = 0x700;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_state_decodes_from_its_own_statusword() {
        for s in [
            DriveState::NotReady,
            DriveState::SwitchOnDisabled,
            DriveState::ReadyToSwitchOn,
            DriveState::SwitchedOn,
            DriveState::OperationEnabled,
            DriveState::QuickStopActive,
            DriveState::FaultReaction,
            DriveState::Fault,
        ] {
            assert_eq!(DriveState::from_statusword(s.statusword()), s, "{s}");
        }
        // Values as drives send them, warning bit and manufacturer bits set.
        assert_eq!(
            DriveState::from_statusword(0x1637),
            DriveState::OperationEnabled
        );
        assert_eq!(DriveState::from_statusword(0x0218), DriveState::Fault);
    }
}
