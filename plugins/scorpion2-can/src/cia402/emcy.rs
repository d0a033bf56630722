//! Emergency messages (CiA 301 §7.2.7): error code, error register, manufacturer bytes, and
//! what the error code classes mean.

use crate::frame::Frame;

use super::cob;

/// An emergency as received.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Emergency {
    /// Error code (0x0000: error reset / no error).
    pub code: u16,
    /// Error register (object 0x1001).
    pub register: u8,
    /// Manufacturer-specific bytes.
    pub vendor: [u8; 5],
}

impl Emergency {
    /// Decodes an EMCY frame's data.
    pub fn decode(data: &[u8]) -> Option<Emergency> {
        if data.len() < 3 {
            return None;
        }
        let mut vendor = [0; 5];
        for (i, b) in data.iter().skip(3).take(5).enumerate() {
            vendor[i] = *b;
        }
        Some(Emergency {
            code: u16::from_le_bytes([data[0], data[1]]),
            register: data[2],
            vendor,
        })
    }

    /// The EMCY frame of `node`.
    pub fn frame(&self, node: u8) -> Frame {
        let c = self.code.to_le_bytes();
        let v = self.vendor;
        Frame::new(
            cob::EMCY + node as u32,
            &[c[0], c[1], self.register, v[0], v[1], v[2], v[3], v[4]],
        )
    }
}

/// What an error code says (CiA 301 table 21 and the CiA 402 codes drives send most).
pub fn code_text(code: u16) -> &'static str {
    match code {
        0x0000 => "error reset or no error",
        0x2310 => "continuous over-current",
        0x2320 => "short circuit at the outputs",
        0x3210 => "DC link over-voltage",
        0x3220 => "DC link under-voltage",
        0x4210 => "excess temperature of the device",
        0x5530 => "data storage (EEPROM) error",
        0x7121 => "motor blocked",
        0x7305 => "incremental encoder 1 broken",
        0x8110 => "CAN overrun (objects lost)",
        0x8120 => "CAN in error-passive mode",
        0x8130 => "life guard or heartbeat error (the host's heartbeat stopped)",
        0x8140 => "recovered from bus-off",
        0x8210 => "PDO not processed due to a length error",
        0x8250 => "RPDO timeout (no command within the deadline)",
        0x8611 => "following error",
        0xFF00..=0xFFFF => "device-specific",
        _ => match code >> 12 {
            0x1 => "generic error",
            0x2 => "current",
            0x3 => "voltage",
            0x4 => "temperature",
            0x5 => "device hardware",
            0x6 => "device software",
            0x7 => "additional modules",
            0x8 => "monitoring",
            0x9 => "external error",
            0xF => "additional functions",
            _ => "unknown error code",
        },
    }
}
