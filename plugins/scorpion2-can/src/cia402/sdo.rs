//! Expedited SDO transfers (CiA 301 §7.2.4): the frames of a download (write) or upload (read)
//! of up to four bytes, and the abort codes with their meaning.

use crate::frame::Frame;

use super::cob;

/// A write of `value` (`size` bytes) to object `index:sub` of `node`.
pub fn download(node: u8, index: u16, sub: u8, value: u32, size: u8) -> Frame {
    let cmd = match size {
        1 => 0x2F,
        2 => 0x2B,
        3 => 0x27,
        _ => 0x23,
    };
    let v = value.to_le_bytes();
    let i = index.to_le_bytes();
    Frame::new(
        cob::SDO_RX + node as u32,
        &[cmd, i[0], i[1], sub, v[0], v[1], v[2], v[3]],
    )
}

/// A read of object `index:sub` of `node`.
pub fn upload(node: u8, index: u16, sub: u8) -> Frame {
    let i = index.to_le_bytes();
    Frame::new(
        cob::SDO_RX + node as u32,
        &[0x40, i[0], i[1], sub, 0, 0, 0, 0],
    )
}

/// What a server answered.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reply {
    /// Download confirmed.
    Written,
    /// Upload data (expedited).
    Value(u32),
    /// Transfer aborted with this code.
    Abort(u32),
}

/// Decodes a server reply about `index:sub`, or `None` if the frame is about something else.
pub fn reply(frame: &Frame, index: u16, sub: u8) -> Option<Reply> {
    let d = frame.data();
    if d.len() < 8 || u16::from_le_bytes([d[1], d[2]]) != index || d[3] != sub {
        return None;
    }
    let value = u32::from_le_bytes([d[4], d[5], d[6], d[7]]);
    match d[0] {
        0x60 => Some(Reply::Written),
        0x80 => Some(Reply::Abort(value)),
        c if c & 0xE0 == 0x40 => {
            // Expedited upload; bytes that carry no data are zeroed as the size field says.
            let unused = if c & 0x01 != 0 { (c >> 2) & 0x03 } else { 0 };
            let bits = 8 * (4 - unused as u32);
            let mask = if bits == 32 {
                u32::MAX
            } else {
                (1 << bits) - 1
            };
            Some(Reply::Value(value & mask))
        }
        _ => None,
    }
}

/// The server's confirmation of a download.
pub fn written(node: u8, index: u16, sub: u8) -> Frame {
    let i = index.to_le_bytes();
    Frame::new(
        cob::SDO_TX + node as u32,
        &[0x60, i[0], i[1], sub, 0, 0, 0, 0],
    )
}

/// The server's expedited upload answer of `size` bytes.
pub fn value(node: u8, index: u16, sub: u8, value: u32, size: u8) -> Frame {
    let cmd = 0x43 | ((4 - size.clamp(1, 4)) << 2);
    let i = index.to_le_bytes();
    let v = value.to_le_bytes();
    Frame::new(
        cob::SDO_TX + node as u32,
        &[cmd, i[0], i[1], sub, v[0], v[1], v[2], v[3]],
    )
}

/// The server's abort of a transfer.
pub fn abort(node: u8, index: u16, sub: u8, code: u32) -> Frame {
    let i = index.to_le_bytes();
    let c = code.to_le_bytes();
    Frame::new(
        cob::SDO_TX + node as u32,
        &[0x80, i[0], i[1], sub, c[0], c[1], c[2], c[3]],
    )
}

/// The meaning of an SDO abort code (CiA 301 table 22).
pub fn abort_text(code: u32) -> &'static str {
    match code {
        0x0503_0000 => "toggle bit not alternated",
        0x0504_0000 => "SDO protocol timed out",
        0x0504_0001 => "command specifier not valid or unknown",
        0x0504_0005 => "out of memory",
        0x0601_0000 => "unsupported access to an object",
        0x0601_0001 => "attempt to read a write-only object",
        0x0601_0002 => "attempt to write a read-only object",
        0x0602_0000 => "object does not exist in the object dictionary",
        0x0604_0041 => "object cannot be mapped to the PDO",
        0x0604_0042 => "the objects would exceed the PDO length",
        0x0604_0043 => "general parameter incompatibility",
        0x0604_0047 => "general internal incompatibility in the device",
        0x0606_0000 => "access failed due to a hardware error",
        0x0607_0010 => "data type does not match, length of service parameter does not match",
        0x0607_0012 => "data type does not match, length too high",
        0x0607_0013 => "data type does not match, length too low",
        0x0609_0011 => "sub-index does not exist",
        0x0609_0030 => "invalid value for parameter",
        0x0609_0031 => "value of parameter written too high",
        0x0609_0032 => "value of parameter written too low",
        0x0609_0036 => "maximum value is less than minimum value",
        0x060A_0023 => "resource not available: SDO connection",
        0x0800_0000 => "general error",
        0x0800_0020 => "data cannot be transferred or stored to the application",
        0x0800_0021 => "data cannot be transferred because of local control",
        0x0800_0022 => "data cannot be transferred in the present device state",
        0x0800_0023 => "object dictionary not present or its dynamic generation failed",
        0x0800_0024 => "no data available",
        _ => "unknown abort code",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn download_frames_have_the_cia301_bytes() {
        // Heartbeat producer 100 ms on node 5: 605#2B17100064000000.
        assert_eq!(
            download(5, 0x1017, 0, 100, 2).to_string(),
            "605#2B17100064000000"
        );
        // Modes of operation = 3 (profile velocity): one byte.
        assert_eq!(
            download(1, 0x6060, 0, 3, 1).to_string(),
            "601#2F60600003000000"
        );
        assert_eq!(
            download(2, 0x1016, 1, 0x007F_012C, 4).to_string(),
            "602#231610012C017F00"
        );
    }

    #[test]
    fn replies_decode_including_the_upload_size() {
        assert_eq!(
            reply(&written(5, 0x1017, 0), 0x1017, 0),
            Some(Reply::Written)
        );
        assert_eq!(reply(&written(5, 0x1017, 0), 0x1016, 1), None);
        let f = value(3, 0x6041, 0, 0x1237, 2);
        assert_eq!(f.data()[0], 0x4B);
        assert_eq!(reply(&f, 0x6041, 0), Some(Reply::Value(0x1237)));
        let a = abort(3, 0x6060, 0, 0x0609_0030);
        assert_eq!(reply(&a, 0x6060, 0), Some(Reply::Abort(0x0609_0030)));
        assert_eq!(abort_text(0x0609_0030), "invalid value for parameter");
    }
}
