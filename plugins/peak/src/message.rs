//! The MicroPulse's binary output messages, as its command reference (Peak NDT PNL1267, issue
//! 1.02) gives them: a header byte, a 24-bit total length (least significant byte first,
//! counting every byte of the message), a 16-bit sweep/test number (least significant first;
//! bottom 11 bits the test, top 5 the sweep), a dof byte (bits 0-4 the data format, bits 5-7
//! the gate in multi-gate mode), a channel byte, then the data: the A-scan's amplitudes (8-bit
//! in DOF 1, 16-bit little-endian in DOF 4), or peak indications (amplitude then a 16-bit time
//! base). A simple error is 0x06 and one character; an extended error carries the universal
//! header 0x2D, a 24-bit total length and its text.

/// An A-scan.
pub const ASCAN: u8 = 0x1A;
/// Normal peak indications.
pub const INDICATIONS: u8 = 0x1C;
/// Gain-reduced peak indications.
pub const INDICATIONS_REDUCED: u8 = 0x1D;
/// Loss of coupling ("LWL").
pub const LOSS_OF_COUPLING: u8 = 0x1E;
/// A simple error: one character follows.
pub const ERROR: u8 = 0x06;
/// An extended error message.
pub const EXTENDED_ERROR: u8 = 0x2D;

/// Bytes before a data message's data.
pub const DATA_HEADER: usize = 7;

/// Longest message accepted, bytes (an A-scan of 8192 16-bit points with its header, and
/// room): a length beyond it is a corrupt stream, not a message to wait for.
pub const MAX_MESSAGE: usize = 65_536;

/// Where a data message comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Source {
    /// The test number (DOF 1-6 report test 1 as 0).
    pub test: u16,
    /// The sweep number.
    pub sweep: u8,
    /// The data format (the DOF setting).
    pub format: u8,
    /// The gate, in multi-gate mode.
    pub gate: u8,
    /// The channel (0 but in full-matrix capture).
    pub channel: u8,
}

/// One output message.
#[derive(Debug, Clone, PartialEq)]
pub enum Message {
    /// An A-scan: amplitudes, full scale 255 (8-bit) or 65535 (16-bit).
    AScan {
        /// Its source.
        source: Source,
        /// The amplitudes, in order of time.
        amplitudes: Vec<u16>,
        /// Full scale of the amplitudes.
        full_scale: u16,
    },
    /// Peak indications: (amplitude, time base) per gate.
    Indications {
        /// Its source.
        source: Source,
        /// Whether the gain was reduced.
        reduced: bool,
        /// Amplitude and time base of each entry.
        peaks: Vec<(u8, u16)>,
    },
    /// The instrument lost the coupling.
    LossOfCoupling {
        /// Its source.
        source: Source,
    },
    /// An error: its character, or its text.
    Error(String),
}

/// Why bytes are not a message.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Malformed {
    /// The header byte is none the instrument sends.
    #[error("unknown message header {0:#04x}")]
    UnknownHeader(u8),
    /// The length field says less than a header, or more than any message.
    #[error("message {header:#04x} of impossible length {length}")]
    Length {
        /// The header byte.
        header: u8,
        /// The length it gave.
        length: usize,
    },
    /// The data do not fit the format (an odd byte in 16-bit data, a torn indication).
    #[error("message {header:#04x}: {why}")]
    Data {
        /// The header byte.
        header: u8,
        /// What is wrong.
        why: &'static str,
    },
}

fn u24(b: &[u8]) -> usize {
    usize::from(b[0]) | usize::from(b[1]) << 8 | usize::from(b[2]) << 16
}

fn source(b: &[u8]) -> Source {
    let st = u16::from_le_bytes([b[4], b[5]]);
    Source {
        test: st & 0x07FF,
        sweep: (st >> 11) as u8,
        format: b[6] & 0x1F,
        gate: b[6] >> 5,
        channel: b.get(7).copied().unwrap_or(0),
    }
}

/// Parses the message at the start of `bytes`: the message and its length, `Ok(None)` when
/// more bytes are needed, or why it is not one.
pub fn parse(bytes: &[u8]) -> Result<Option<(Message, usize)>, Malformed> {
    let Some(&header) = bytes.first() else {
        return Ok(None);
    };
    match header {
        ERROR => {
            return Ok(bytes
                .get(1)
                .map(|c| (Message::Error(format!("error '{}'", char::from(*c))), 2)));
        }
        ASCAN | INDICATIONS | INDICATIONS_REDUCED | LOSS_OF_COUPLING | EXTENDED_ERROR => {}
        other => return Err(Malformed::UnknownHeader(other)),
    }
    if bytes.len() < 4 {
        return Ok(None);
    }
    let length = u24(&bytes[1..4]);
    let least = if header == EXTENDED_ERROR {
        4
    } else {
        DATA_HEADER + 1
    };
    if length < least || length > MAX_MESSAGE {
        return Err(Malformed::Length { header, length });
    }
    if bytes.len() < length {
        return Ok(None);
    }
    let b = &bytes[..length];
    if header == EXTENDED_ERROR {
        return Ok(Some((
            Message::Error(String::from_utf8_lossy(&b[4..]).trim().to_string()),
            length,
        )));
    }
    let src = source(b);
    let data = &b[DATA_HEADER + 1..];
    let m = match header {
        ASCAN => match src.format {
            4 => {
                if !data.len().is_multiple_of(2) {
                    return Err(Malformed::Data {
                        header,
                        why: "16-bit A-scan data of an odd number of bytes",
                    });
                }
                Message::AScan {
                    source: src,
                    amplitudes: data
                        .chunks_exact(2)
                        .map(|c| u16::from_le_bytes([c[0], c[1]]))
                        .collect(),
                    full_scale: u16::MAX,
                }
            }
            _ => Message::AScan {
                source: src,
                amplitudes: data.iter().map(|a| u16::from(*a)).collect(),
                full_scale: 255,
            },
        },
        INDICATIONS | INDICATIONS_REDUCED => {
            if !data.len().is_multiple_of(3) {
                return Err(Malformed::Data {
                    header,
                    why: "peak indications not in whole (amplitude, time) entries",
                });
            }
            Message::Indications {
                source: src,
                reduced: header == INDICATIONS_REDUCED,
                peaks: data
                    .chunks_exact(3)
                    .map(|c| (c[0], u16::from_le_bytes([c[1], c[2]])))
                    .collect(),
            }
        }
        _ => Message::LossOfCoupling { source: src },
    };
    Ok(Some((m, length)))
}

/// The bytes of a data message (header, length, source, then `data`), as the instrument
/// sends them.
pub fn encode(header: u8, src: Source, data: &[u8]) -> Vec<u8> {
    let length = DATA_HEADER + 1 + data.len();
    let st = (src.test & 0x07FF) | u16::from(src.sweep & 0x1F) << 11;
    let mut out = Vec::with_capacity(length);
    out.push(header);
    out.extend_from_slice(&(length as u32).to_le_bytes()[..3]);
    out.extend_from_slice(&st.to_le_bytes());
    out.push((src.format & 0x1F) | (src.gate & 0x07) << 5);
    out.push(src.channel);
    out.extend_from_slice(data);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn src(format: u8) -> Source {
        Source {
            test: 1,
            sweep: 2,
            format,
            gate: 0,
            channel: 0,
        }
    }

    /// A golden 8-bit A-scan: header 0x1A, length 11 = 0x0B 00 00, test 1 of sweep 2 =
    /// 0x1001 (lsb first), dof 1, channel 0, three amplitudes.
    #[test]
    fn an_8_bit_ascan_is_read_from_its_bytes() {
        let bytes = [0x1A, 0x0B, 0x00, 0x00, 0x01, 0x10, 0x01, 0x00, 10, 200, 30];
        let (m, n) = parse(&bytes).unwrap().unwrap();
        assert_eq!(n, 11);
        assert_eq!(
            m,
            Message::AScan {
                source: src(1),
                amplitudes: vec![10, 200, 30],
                full_scale: 255
            }
        );
        assert_eq!(encode(ASCAN, src(1), &[10, 200, 30]), bytes);
    }

    #[test]
    fn a_16_bit_ascan_and_indications_and_loss_of_coupling_are_read() {
        let m = encode(ASCAN, src(4), &[0x34, 0x12, 0xFF, 0xFF]);
        assert_eq!(
            parse(&m).unwrap().unwrap().0,
            Message::AScan {
                source: src(4),
                amplitudes: vec![0x1234, 0xFFFF],
                full_scale: u16::MAX
            }
        );
        let m = encode(INDICATIONS_REDUCED, src(1), &[80, 0x10, 0x02]);
        assert_eq!(
            parse(&m).unwrap().unwrap().0,
            Message::Indications {
                source: src(1),
                reduced: true,
                peaks: vec![(80, 0x0210)]
            }
        );
        let m = encode(LOSS_OF_COUPLING, src(1), &[1]);
        assert_eq!(
            parse(&m).unwrap().unwrap().0,
            Message::LossOfCoupling { source: src(1) }
        );
        assert_eq!(
            parse(&[ERROR, b'C']).unwrap().unwrap(),
            (Message::Error("error 'C'".into()), 2)
        );
        let mut ext = vec![EXTENDED_ERROR, 9, 0, 0];
        ext.extend_from_slice(b"BAD\r\n");
        assert_eq!(
            parse(&ext).unwrap().unwrap(),
            (Message::Error("BAD".into()), 9)
        );
    }

    #[test]
    fn short_and_malformed_messages_are_told_apart() {
        let m = encode(ASCAN, src(1), &[1, 2, 3]);
        for cut in 0..m.len() {
            assert_eq!(parse(&m[..cut]), Ok(None), "cut at {cut}");
        }
        assert_eq!(parse(&[0x55]), Err(Malformed::UnknownHeader(0x55)));
        assert!(matches!(
            parse(&[ASCAN, 3, 0, 0, 0, 0, 0, 0]),
            Err(Malformed::Length { length: 3, .. })
        ));
        assert!(matches!(
            parse(&[ASCAN, 0xFF, 0xFF, 0xFF]),
            Err(Malformed::Length { .. })
        ));
        let odd = encode(ASCAN, src(4), &[1, 2, 3]);
        assert!(matches!(parse(&odd), Err(Malformed::Data { .. })));
    }

    proptest! {
        /// Any bytes: a message, a wait, or an error; never a panic.
        #[test]
        fn any_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..2048)) {
            let _ = parse(&bytes);
        }

        /// Every A-scan encodes and parses back to itself.
        #[test]
        fn ascans_round_trip(amps in proptest::collection::vec(any::<u8>(), 1..1500), test in 0u16..2048, sweep in 0u8..32) {
            let s = Source { test, sweep, format: 1, gate: 0, channel: 0 };
            let m = encode(ASCAN, s, &amps);
            let (back, n) = parse(&m).unwrap().unwrap();
            prop_assert_eq!(n, m.len());
            prop_assert_eq!(back, Message::AScan { source: s, amplitudes: amps.iter().map(|a| u16::from(*a)).collect(), full_scale: 255 });
        }
    }
}
