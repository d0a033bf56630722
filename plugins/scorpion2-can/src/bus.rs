//! The bus the driver talks through: a trait with a non-blocking send and a receive with a
//! timeout, so that the same driver runs on SocketCAN ([`crate::socket`]) and on the in-memory
//! bus of tests and simulation ([`crate::memory`]).

use crate::frame::{BusEvent, Frame};
use std::time::Duration;
use thiserror::Error;

/// Why the bus could not send or receive.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum BusError {
    /// The transmit queue is full; the frame was dropped (never retried for motion commands).
    #[error("CAN transmit queue full, frame {0} dropped")]
    TxFull(String),
    /// The interface is down or gone.
    #[error("CAN interface {0} is down")]
    Down(String),
    /// Anything else the operating system reported.
    #[error("CAN {0}")]
    Io(String),
}

/// A CAN bus endpoint.
pub trait CanBus {
    /// Queues one frame; never blocks and never retries.
    fn send(&mut self, frame: &Frame) -> Result<(), BusError>;
    /// The next frame or error state, waiting at most `timeout` (zero: only what is queued).
    fn recv(&mut self, timeout: Duration) -> Result<Option<BusEvent>, BusError>;
    /// The interface's name, for messages.
    fn name(&self) -> &str;
}
