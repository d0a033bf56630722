//! SocketCAN, through the `socketcan` crate: a raw CAN socket with error frames turned on (off
//! by default in the kernel, and bus-off would then go unnoticed), non-blocking sends (a full
//! transmit queue drops the frame instead of waiting), and receive with a timeout.

use crate::bus::{BusError, CanBus};
use crate::frame::{BusEvent, BusState, Frame};
use socketcan::{
    CanError, CanFrame, CanSocket, EmbeddedFrame, ErrorCause, ExtendedId, Id, Socket,
    SocketOptions, StandardId, errors::ControllerProblems,
};
use std::io::ErrorKind;
use std::time::Duration;

/// A SocketCAN interface (`can0`, `vcan0`, ...).
pub struct SocketBus {
    socket: CanSocket,
    name: String,
}

impl SocketBus {
    /// Opens `interface`.
    pub fn open(interface: &str) -> Result<SocketBus, BusError> {
        let socket = CanSocket::open(interface).map_err(|e| {
            BusError::Io(format!(
                "interface {interface} cannot be opened: {e} (does it exist and is it up? \
                 `ip link set {interface} up type can bitrate 500000 restart-ms 100`)"
            ))
        })?;
        let io = |what: &str, e: std::io::Error| BusError::Io(format!("{interface}: {what}: {e}"));
        socket
            .set_error_filter_accept_all()
            .map_err(|e| io("cannot enable error frames", e))?;
        socket
            .set_nonblocking(true)
            .map_err(|e| io("cannot make the socket non-blocking", e))?;
        Ok(SocketBus {
            socket,
            name: interface.to_string(),
        })
    }
}

fn state(e: CanError) -> BusState {
    let passive = ControllerProblems::RX_PASSIVE | ControllerProblems::TX_PASSIVE;
    for c in e.causes() {
        match c {
            ErrorCause::BusOff => return BusState::BusOff,
            ErrorCause::Restarted => return BusState::Restarted,
            ErrorCause::NoAck => return BusState::NoAck,
            ErrorCause::Controller(p) if p.intersects(passive) => return BusState::ErrorPassive,
            _ => {}
        }
    }
    BusState::Other(e.to_string())
}

impl CanBus for SocketBus {
    fn send(&mut self, frame: &Frame) -> Result<(), BusError> {
        let id: Id = if frame.extended {
            ExtendedId::new(frame.id)
                .ok_or_else(|| BusError::Io(format!("0x{:X} is not a 29-bit id", frame.id)))?
                .into()
        } else {
            StandardId::new(frame.id as u16)
                .filter(|_| frame.id <= 0x7FF)
                .ok_or_else(|| BusError::Io(format!("0x{:X} is not an 11-bit id", frame.id)))?
                .into()
        };
        let f = CanFrame::new(id, frame.data()).expect("at most 8 bytes");
        match self.socket.write_frame(&f) {
            Ok(()) => Ok(()),
            // ENOBUFS is how a full queue shows on a CAN socket; EAGAIN on a non-blocking one.
            Err(e) if e.kind() == ErrorKind::WouldBlock || e.raw_os_error() == Some(105) => {
                Err(BusError::TxFull(frame.to_string()))
            }
            Err(e) if e.raw_os_error() == Some(100) => Err(BusError::Down(self.name.clone())),
            Err(e) => Err(BusError::Io(format!("{}: send failed: {e}", self.name))),
        }
    }

    fn recv(&mut self, timeout: Duration) -> Result<Option<BusEvent>, BusError> {
        let r = if timeout.is_zero() {
            self.socket.read_frame()
        } else {
            self.socket.read_frame_timeout(timeout)
        };
        match r {
            Ok(CanFrame::Data(d)) => {
                let (id, extended) = match d.id() {
                    Id::Standard(s) => (s.as_raw() as u32, false),
                    Id::Extended(e) => (e.as_raw(), true),
                };
                Ok(Some(BusEvent::Frame(Frame::with_id(
                    id,
                    extended,
                    d.data(),
                ))))
            }
            Ok(CanFrame::Remote(_)) => Ok(None),
            Ok(CanFrame::Error(e)) => Ok(Some(BusEvent::State(state(e.into_error())))),
            // read_frame_timeout reports TimedOut, which ShouldRetry does not know.
            Err(e) if matches!(e.kind(), ErrorKind::TimedOut | ErrorKind::WouldBlock) => Ok(None),
            Err(e) if e.raw_os_error() == Some(100) => Err(BusError::Down(self.name.clone())),
            Err(e) => Err(BusError::Io(format!("{}: receive failed: {e}", self.name))),
        }
    }

    fn name(&self) -> &str {
        &self.name
    }
}
