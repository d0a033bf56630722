//! One packet of the gauge's serial stream, as the Cygnus manuals' "Serial Data Format" chapter
//! gives it: `SOH status d d d d ETB` for a reading, `SOH status ETB` for none. The status byte
//! says the gauge type, resolution, units, range, echo count, calibration and whether there is
//! a reading; the four data bytes are ASCII digits, most significant first, leading zeros sent
//! as spaces, with the decimal point implied by units, resolution and range.

/// Start of a packet.
pub const SOH: u8 = 0x01;
/// End of a packet.
pub const ETB: u8 = 0x17;
/// The sound velocity the gauge scales its readings for, m/s.
pub const GAUGE_VELOCITY: f64 = 6400.0;
/// Millimetres in an inch.
pub const MM_PER_INCH: f64 = 25.4;

/// The status byte, bit by bit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Status {
    /// Bit 7: a Mark 2+ gauge.
    pub mark2: bool,
    /// Bit 6: high resolution.
    pub high_resolution: bool,
    /// Bit 5: imperial units (inches) rather than metric (mm).
    pub imperial: bool,
    /// Bit 4: the high range.
    pub high_range: bool,
    /// Bits 3-2: echoes found, 0-3 (multiple-echo mode measures through coatings).
    pub echoes: u8,
    /// Bit 1: calibrated remotely rather than at the gauge.
    pub remote_calibration: bool,
    /// Bit 0: no reading.
    pub no_reading: bool,
}

impl Status {
    /// The status of byte `b`.
    pub fn from_byte(b: u8) -> Status {
        let bit = |n: u8| b & (1 << n) != 0;
        Status {
            mark2: bit(7),
            high_resolution: bit(6),
            imperial: bit(5),
            high_range: bit(4),
            echoes: (b >> 2) & 0b11,
            remote_calibration: bit(1),
            no_reading: bit(0),
        }
    }

    /// The byte of this status.
    pub fn to_byte(self) -> u8 {
        u8::from(self.mark2) << 7
            | u8::from(self.high_resolution) << 6
            | u8::from(self.imperial) << 5
            | u8::from(self.high_range) << 4
            | (self.echoes & 0b11) << 2
            | u8::from(self.remote_calibration) << 1
            | u8::from(self.no_reading)
    }

    /// Digits after the implied decimal point: metric high resolution xxx.x (high range) or
    /// xx.xx (low); metric low resolution xxx.x in both ranges; imperial xx.xx (high) or
    /// x.xxx (low), in either resolution.
    pub fn decimals(self) -> u32 {
        match (self.imperial, self.high_resolution, self.high_range) {
            (false, true, true) => 1,
            (false, true, false) => 2,
            (false, false, _) => 1,
            (true, _, true) => 2,
            (true, _, false) => 3,
        }
    }

    /// The unit the digits count in, mm.
    pub fn unit_mm(self) -> f64 {
        if self.imperial { MM_PER_INCH } else { 1.0 }
    }
}

/// A packet read off the line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Packet {
    /// A reading: the value as displayed (in the gauge's units, scaled for 6400 m/s).
    Reading {
        /// The status byte.
        status: Status,
        /// The four digits as a number, before the decimal point is placed.
        digits: u16,
    },
    /// The gauge found no echo.
    NoReading {
        /// The status byte.
        status: Status,
    },
}

impl Packet {
    /// Its status byte.
    pub fn status(&self) -> Status {
        match self {
            Packet::Reading { status, .. } | Packet::NoReading { status } => *status,
        }
    }

    /// The reading as the gauge displays it, mm (inches converted), for 6400 m/s.
    pub fn displayed_mm(&self) -> Option<f64> {
        match self {
            Packet::Reading { status, digits } => {
                Some(f64::from(*digits) / 10f64.powi(status.decimals() as i32) * status.unit_mm())
            }
            Packet::NoReading { .. } => None,
        }
    }

    /// The thickness in a material of sound velocity `velocity`, m/s: the reading scaled from
    /// the gauge's 6400 m/s, in metres.
    pub fn thickness_m(&self, velocity: f64) -> Option<f64> {
        self.displayed_mm()
            .map(|mm| mm * velocity / GAUGE_VELOCITY / 1e3)
    }

    /// The packet's bytes, as the gauge sends them.
    pub fn encode(&self) -> Vec<u8> {
        match self {
            Packet::NoReading { status } => {
                let mut st = *status;
                st.no_reading = true;
                vec![SOH, st.to_byte(), ETB]
            }
            Packet::Reading { status, digits } => {
                let mut st = *status;
                st.no_reading = false;
                let mut out = vec![SOH, st.to_byte()];
                let text = format!("{:>4}", digits.min(&9999));
                out.extend_from_slice(text.as_bytes());
                out.push(ETB);
                out
            }
        }
    }
}

/// Why bytes that start with SOH are not a packet.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Malformed {
    /// The byte where ETB belongs is something else.
    NoEtb,
    /// A data byte is neither a digit nor a leading space.
    BadDigit,
}

/// The four data bytes as a number: ASCII digits, leading zeros as spaces; a space after a
/// digit, or four spaces, is not a number.
pub fn digits(data: &[u8; 4]) -> Result<u16, Malformed> {
    let mut value: u16 = 0;
    let mut started = false;
    for &b in data {
        match b {
            b' ' if !started => {}
            b'0'..=b'9' => {
                started = true;
                value = value * 10 + u16::from(b - b'0');
            }
            _ => return Err(Malformed::BadDigit),
        }
    }
    if started {
        Ok(value)
    } else {
        Err(Malformed::BadDigit)
    }
}

/// Parses a packet at the start of `bytes` (which begins with SOH): the packet and its length,
/// `Ok(None)` when more bytes are needed, or why it is not one.
pub fn parse(bytes: &[u8]) -> Result<Option<(Packet, usize)>, Malformed> {
    debug_assert_eq!(bytes.first(), Some(&SOH));
    let Some(&st) = bytes.get(1) else {
        return Ok(None);
    };
    let status = Status::from_byte(st);
    if status.no_reading {
        return match bytes.get(2) {
            None => Ok(None),
            Some(&ETB) => Ok(Some((Packet::NoReading { status }, 3))),
            Some(_) => Err(Malformed::NoEtb),
        };
    }
    if bytes.len() < 7 {
        // A byte that cannot be data ends the wait early.
        if bytes[2..].iter().any(|b| *b != b' ' && !b.is_ascii_digit()) {
            return Err(Malformed::BadDigit);
        }
        return Ok(None);
    }
    let data: [u8; 4] = bytes[2..6].try_into().expect("four bytes");
    let value = digits(&data)?;
    if bytes[6] != ETB {
        return Err(Malformed::NoEtb);
    }
    Ok(Some((
        Packet::Reading {
            status,
            digits: value,
        },
        7,
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn status(imperial: bool, high_resolution: bool, high_range: bool) -> Status {
        Status {
            mark2: true,
            high_resolution,
            imperial,
            high_range,
            echoes: 3,
            remote_calibration: false,
            no_reading: false,
        }
    }

    /// Every bit of the status byte, alone and together, reads back as set.
    #[test]
    fn every_status_byte_reads_back_bit_for_bit() {
        for b in 0..=255u8 {
            let s = Status::from_byte(b);
            assert_eq!(s.to_byte(), b);
        }
        let s = Status::from_byte(0b1110_1101);
        assert!(s.mark2 && s.high_resolution && s.imperial && !s.high_range);
        assert_eq!(s.echoes, 3);
        assert!(!s.remote_calibration && s.no_reading);
        let s = Status::from_byte(0b0001_0110);
        assert!(!s.mark2 && !s.high_resolution && !s.imperial && s.high_range);
        assert_eq!(s.echoes, 1);
        assert!(s.remote_calibration && !s.no_reading);
    }

    /// The manual's decimal-point table, on golden byte strings.
    #[test]
    fn the_decimal_point_follows_units_resolution_and_range() {
        // (status byte, data, displayed mm)
        let cases: &[(u8, &[u8; 4], f64)] = &[
            // metric, high resolution, high range: xxx.x
            (0b1101_1100, b"1234", 123.4),
            // metric, high resolution, low range: xx.xx
            (0b1100_1100, b"1234", 12.34),
            // metric, low resolution, high range: xxx.x
            (0b1001_1100, b" 125", 12.5),
            // metric, low resolution, low range: xxx.x
            (0b1000_1100, b" 125", 12.5),
            // imperial, high resolution, high range: xx.xx in
            (0b1111_1100, b"1050", 10.50 * 25.4),
            // imperial, high resolution, low range: x.xxx in
            (0b1110_1100, b" 500", 0.500 * 25.4),
            // imperial, low resolution, high range: xx.xx in
            (0b1011_1100, b" 472", 4.72 * 25.4),
            // imperial, low resolution, low range: x.xxx in
            (0b1010_1100, b"   5", 0.005 * 25.4),
        ];
        for (st, data, mm) in cases {
            let mut bytes = vec![SOH, *st];
            bytes.extend_from_slice(*data);
            bytes.push(ETB);
            let (p, n) = parse(&bytes).unwrap().unwrap();
            assert_eq!(n, 7);
            let got = p.displayed_mm().unwrap();
            assert!(
                (got - mm).abs() < 1e-9,
                "{st:#010b} {data:?}: {got} mm, not {mm}"
            );
            assert_eq!(p.encode(), bytes, "encodes back to the same bytes");
        }
    }

    #[test]
    fn a_no_reading_packet_is_three_bytes_and_has_no_value() {
        for b in (0..=255u8).filter(|b| b & 1 == 1) {
            let (p, n) = parse(&[SOH, b, ETB]).unwrap().unwrap();
            assert_eq!(n, 3);
            assert_eq!(
                p,
                Packet::NoReading {
                    status: Status::from_byte(b)
                }
            );
            assert_eq!(p.displayed_mm(), None);
            assert_eq!(p.encode(), vec![SOH, b, ETB]);
        }
    }

    #[test]
    fn readings_are_scaled_from_6400_m_s_to_the_material() {
        // 13.00 mm displayed at 6400 m/s is 13.00 × 5920 / 6400 = 12.025 mm of steel.
        let p = Packet::Reading {
            status: status(false, true, false),
            digits: 1300,
        };
        assert!((p.thickness_m(5920.0).unwrap() - 0.012_025).abs() < 1e-12);
        assert!((p.thickness_m(6400.0).unwrap() - 0.013).abs() < 1e-12);
    }

    #[test]
    fn leading_spaces_are_zeros_and_anything_else_is_not_a_number() {
        assert_eq!(digits(b"  12"), Ok(12));
        assert_eq!(digits(b"0012"), Ok(12));
        assert_eq!(digits(b"   0"), Ok(0));
        assert_eq!(digits(b"    "), Err(Malformed::BadDigit));
        assert_eq!(digits(b"1 23"), Err(Malformed::BadDigit));
        assert_eq!(digits(b"12.3"), Err(Malformed::BadDigit));
        assert_eq!(digits(b"12a3"), Err(Malformed::BadDigit));
    }

    #[test]
    fn a_packet_without_its_etb_or_with_bad_digits_is_malformed() {
        assert_eq!(
            parse(&[SOH, 0xCC, b'1', b'2', b'3', b'4', 0x00]),
            Err(Malformed::NoEtb)
        );
        assert_eq!(parse(&[SOH, 0xCD, 0x00]), Err(Malformed::NoEtb));
        assert_eq!(parse(&[SOH, 0xCC, b'1', 0x01]), Err(Malformed::BadDigit));
        assert_eq!(parse(&[SOH, 0xCC, b'1', b'2']), Ok(None));
        assert_eq!(parse(&[SOH]), Ok(None));
    }
}
