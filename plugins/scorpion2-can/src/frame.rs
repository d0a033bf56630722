//! CAN frames as the driver sees them (classic CAN, up to 8 data bytes), what a bus can report
//! besides frames (error states), and the candump text form used in logs and test failures.

use std::fmt;

/// A classic CAN data frame.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct Frame {
    /// Identifier: 11 bits, or 29 bits when `extended`.
    pub id: u32,
    /// 29-bit identifier.
    pub extended: bool,
    len: u8,
    data: [u8; 8],
}

impl Frame {
    /// A standard-id frame; `data` longer than 8 bytes is a programming error.
    pub fn new(id: u32, data: &[u8]) -> Frame {
        Frame::with_id(id, false, data)
    }

    /// A frame with a standard or extended id.
    pub fn with_id(id: u32, extended: bool, data: &[u8]) -> Frame {
        assert!(data.len() <= 8, "a classic CAN frame holds at most 8 bytes");
        let mut d = [0u8; 8];
        d[..data.len()].copy_from_slice(data);
        Frame {
            id,
            extended,
            len: data.len() as u8,
            data: d,
        }
    }

    /// The data bytes.
    pub fn data(&self) -> &[u8] {
        &self.data[..self.len as usize]
    }
}

impl fmt::Display for Frame {
    /// candump's compact form: `705#05`, extended ids with 8 hex digits.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.extended {
            write!(f, "{:08X}#", self.id)?;
        } else {
            write!(f, "{:03X}#", self.id)?;
        }
        for b in self.data() {
            write!(f, "{b:02X}")?;
        }
        Ok(())
    }
}

impl fmt::Debug for Frame {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(self, f)
    }
}

/// Error states a CAN controller reports (SocketCAN error frames).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BusState {
    /// The controller left the bus after too many errors; nothing is sent or received.
    BusOff,
    /// The controller was restarted after bus-off (kernel `restart-ms`).
    Restarted,
    /// Error counters passed the error-passive threshold.
    ErrorPassive,
    /// A frame went unacknowledged: nobody else is on the bus, or the wiring is open.
    NoAck,
    /// Any other error the controller reported, in its words.
    Other(String),
}

impl fmt::Display for BusState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BusState::BusOff => write!(f, "bus-off (the CAN controller left the bus)"),
            BusState::Restarted => write!(f, "controller restarted after bus-off"),
            BusState::ErrorPassive => write!(f, "error-passive (many bus errors)"),
            BusState::NoAck => write!(f, "no acknowledgement (no other node, or open wiring)"),
            BusState::Other(s) => write!(f, "{s}"),
        }
    }
}

/// What a bus delivers.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BusEvent {
    /// A data frame.
    Frame(Frame),
    /// An error frame.
    State(BusState),
}
