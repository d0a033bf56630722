//! The faults the driver latches, each with the message an integrator acts on.

use crate::bus::BusError;
use crate::frame::BusState;
use thiserror::Error;

/// A latched drive fault (or a bring-up failure).
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum DriveFault {
    /// A node's heartbeat stopped.
    #[error(
        "{node} went quiet: no heartbeat for {silent_ms} ms (limit {limit_ms} ms); the other drives were quick-stopped"
    )]
    NodeQuiet {
        /// Which node.
        node: String,
        /// How long it has been silent.
        silent_ms: u64,
        /// The limit.
        limit_ms: u64,
    },
    /// The crawler's feedback frames stopped (frame-map profile).
    #[error("crawler went quiet: no frame 0x{id:03X} for {silent_ms} ms (limit {limit_ms} ms)")]
    FeedbackQuiet {
        /// The frame that stopped.
        id: u32,
        /// How long it has been missing.
        silent_ms: u64,
        /// The limit.
        limit_ms: u64,
    },
    /// An emergency message.
    #[error("{node} emergency 0x{code:04X} ({text}), error register 0x{register:02X}")]
    Emergency {
        /// Which node.
        node: String,
        /// The error code.
        code: u16,
        /// Its meaning.
        text: &'static str,
        /// The error register.
        register: u8,
    },
    /// An SDO transfer was aborted.
    #[error(
        "{node} refused SDO {op} of object 0x{index:04X}:{sub:02X}: abort 0x{code:08X} ({text})"
    )]
    SdoAbort {
        /// Which node.
        node: String,
        /// "write" or "read".
        op: &'static str,
        /// Object index.
        index: u16,
        /// Sub-index.
        sub: u8,
        /// Abort code.
        code: u32,
        /// Its meaning.
        text: &'static str,
    },
    /// No answer in time during bring-up.
    #[error("{node}: {what}")]
    NoAnswer {
        /// Which node.
        node: String,
        /// What was awaited, and what to check.
        what: String,
    },
    /// A node sent a boot-up message while running.
    #[error("{node} rebooted mid-run (boot-up message): its configuration is lost")]
    Rebooted {
        /// Which node.
        node: String,
    },
    /// A node left the NMT operational state.
    #[error("{node} left operational (now {state})")]
    LeftOperational {
        /// Which node.
        node: String,
        /// Its NMT state.
        state: String,
    },
    /// A drive's power state is not what the driver commanded.
    #[error("{node} is in state {state} (statusword 0x{statusword:04X}){hint}")]
    DriveState {
        /// Which node.
        node: String,
        /// Decoded state.
        state: String,
        /// Raw statusword.
        statusword: u16,
        /// What to do.
        hint: &'static str,
    },
    /// The crawler reported a fault (frame-map profile).
    #[error("crawler reports a fault (code {code})")]
    Crawler {
        /// The crawler's fault code, 0 when it sends none.
        code: i64,
    },
    /// The CAN controller went bus-off or another bus error stopped traffic.
    #[error("CAN bus fault: {0}")]
    Bus(BusState),
    /// The interface failed.
    #[error("{0}")]
    Link(#[from] BusError),
    /// Frames could not be sent for several cycles in a row.
    #[error("CAN transmit failing: {0} cycles in a row dropped (bus unplugged or wrong bit rate?)")]
    TxStalled(u32),
}
