//! Signals inside a frame's bytes: integers of any width at any bit (Intel byte order) or
//! byte-aligned big-endian (Motorola), signed or not, scaled; and one-bit flags.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Byte order of a signal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(rename_all = "lowercase")]
pub enum Endian {
    /// Least significant byte first (Intel).
    #[default]
    Little,
    /// Most significant byte first (Motorola); byte-aligned signals only.
    Big,
}

/// A numeric signal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Field {
    /// First byte.
    pub byte: u8,
    /// First bit within that byte (0 = least significant); little-endian signals only.
    #[serde(default)]
    pub bit: u8,
    /// Width, bits.
    #[serde(default = "sixteen")]
    pub bits: u8,
    /// Two's complement.
    #[serde(default)]
    pub signed: bool,
    /// Byte order.
    #[serde(default)]
    pub endian: Endian,
    /// Physical units per raw unit (negative: inverted).
    #[serde(default = "unit")]
    pub scale: f64,
    /// Physical value at raw zero.
    #[serde(default)]
    pub offset: f64,
}

fn sixteen() -> u8 {
    16
}
fn unit() -> f64 {
    1.0
}

/// A one-bit flag.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Flag {
    /// Byte.
    pub byte: u8,
    /// Bit within the byte (0 = least significant).
    #[serde(default)]
    pub bit: u8,
}

impl Field {
    fn mask(&self) -> u64 {
        if self.bits >= 64 {
            u64::MAX
        } else {
            (1u64 << self.bits) - 1
        }
    }

    /// The bit positions (0–63, Intel numbering) the signal occupies.
    fn positions(&self) -> Vec<u32> {
        match self.endian {
            Endian::Little => {
                let start = self.byte as u32 * 8 + self.bit as u32;
                (start..start + self.bits as u32).collect()
            }
            Endian::Big => {
                let start = self.byte as u32 * 8;
                (start..start + self.bits as u32).collect()
            }
        }
    }

    /// Checks the signal fits `length` bytes and overlaps nothing in `used`.
    pub fn check(&self, at: &str, length: u8, used: &mut Vec<u32>) -> Result<(), String> {
        if self.bits == 0 || self.bits > 32 {
            return Err(format!("{at}.bits: {} is not 1–32", self.bits));
        }
        if self.bit > 7 {
            return Err(format!("{at}.bit: {} is not 0–7", self.bit));
        }
        if self.endian == Endian::Big && (self.bit != 0 || !self.bits.is_multiple_of(8)) {
            return Err(format!(
                "{at}: big-endian signals must start at bit 0 and be whole bytes (bits: {})",
                self.bits
            ));
        }
        if !(self.scale.is_finite() && self.scale != 0.0) {
            return Err(format!(
                "{at}.scale: {} must be a non-zero number",
                self.scale
            ));
        }
        if !self.offset.is_finite() {
            return Err(format!("{at}.offset: {} must be a number", self.offset));
        }
        claim(at, &self.positions(), length, used)
    }

    /// The raw value in `data`.
    pub fn raw(&self, data: &[u8]) -> i64 {
        let mut word = [0u8; 8];
        word[..data.len().min(8)].copy_from_slice(&data[..data.len().min(8)]);
        let v = match self.endian {
            Endian::Little => {
                (u64::from_le_bytes(word) >> (self.byte * 8 + self.bit)) & self.mask()
            }
            Endian::Big => {
                let n = self.bits as usize / 8;
                let b = self.byte as usize;
                word[b..b + n]
                    .iter()
                    .fold(0u64, |a, &x| (a << 8) | x as u64)
            }
        };
        if self.signed {
            crate::units::sign_extend(v, self.bits as u32)
        } else {
            v as i64
        }
    }

    /// The physical value in `data`.
    pub fn value(&self, data: &[u8]) -> f64 {
        self.raw(data) as f64 * self.scale + self.offset
    }

    /// Writes a raw value (truncated to the width).
    pub fn put_raw(&self, data: &mut [u8; 8], raw: i64) {
        let v = raw as u64 & self.mask();
        match self.endian {
            Endian::Little => {
                let shift = self.byte as u32 * 8 + self.bit as u32;
                let mut word = u64::from_le_bytes(*data);
                word &= !(self.mask() << shift);
                word |= v << shift;
                *data = word.to_le_bytes();
            }
            Endian::Big => {
                let n = self.bits as usize / 8;
                for i in 0..n {
                    data[self.byte as usize + i] = (v >> (8 * (n - 1 - i))) as u8;
                }
            }
        }
    }

    /// Writes a physical value, rounded and saturated to the signal's range.
    pub fn put(&self, data: &mut [u8; 8], value: f64) {
        let raw = ((value - self.offset) / self.scale).round();
        let (lo, hi) = if self.signed {
            (
                -(1i64 << (self.bits - 1)) as f64,
                ((1i64 << (self.bits - 1)) - 1) as f64,
            )
        } else {
            (0.0, self.mask() as f64)
        };
        self.put_raw(data, raw.clamp(lo, hi) as i64);
    }
}

impl Flag {
    /// Checks the flag fits `length` bytes and overlaps nothing in `used`.
    pub fn check(&self, at: &str, length: u8, used: &mut Vec<u32>) -> Result<(), String> {
        if self.bit > 7 {
            return Err(format!("{at}.bit: {} is not 0–7", self.bit));
        }
        claim(at, &[self.byte as u32 * 8 + self.bit as u32], length, used)
    }

    /// Whether it is set in `data`.
    pub fn get(&self, data: &[u8]) -> bool {
        data.get(self.byte as usize)
            .is_some_and(|b| b & (1 << self.bit) != 0)
    }

    /// Sets or clears it.
    pub fn put(&self, data: &mut [u8; 8], on: bool) {
        let b = &mut data[self.byte as usize];
        if on {
            *b |= 1 << self.bit;
        } else {
            *b &= !(1 << self.bit);
        }
    }
}

fn claim(at: &str, bits: &[u32], length: u8, used: &mut Vec<u32>) -> Result<(), String> {
    let end = length as u32 * 8;
    if let Some(b) = bits.iter().find(|&&b| b >= end) {
        return Err(format!(
            "{at}: bit {b} lies beyond the frame's {length} bytes"
        ));
    }
    if let Some(b) = bits.iter().find(|b| used.contains(b)) {
        return Err(format!(
            "{at}: bit {b} (byte {}, bit {}) is already used by another signal",
            b / 8,
            b % 8
        ));
    }
    used.extend_from_slice(bits);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field(byte: u8, bit: u8, bits: u8, signed: bool, endian: Endian, scale: f64) -> Field {
        Field {
            byte,
            bit,
            bits,
            signed,
            endian,
            scale,
            offset: 0.0,
        }
    }

    #[test]
    fn little_and_big_endian_signals_land_on_the_right_bytes() {
        let mut d = [0u8; 8];
        field(0, 0, 16, true, Endian::Little, 0.1).put(&mut d, -100.0);
        assert_eq!(&d[..2], &[0x18, 0xFC]); // -1000
        field(2, 0, 16, true, Endian::Big, 0.1).put(&mut d, 100.0);
        assert_eq!(&d[2..4], &[0x03, 0xE8]); // 1000
        let nibble = field(7, 4, 4, false, Endian::Little, 1.0);
        nibble.put_raw(&mut d, 0x1B); // truncated to 4 bits
        assert_eq!(d[7], 0xB0);
        assert_eq!(nibble.raw(&d), 0xB);
        assert_eq!(field(0, 0, 16, true, Endian::Little, 0.1).value(&d), -100.0);
        assert_eq!(field(2, 0, 16, true, Endian::Big, 0.1).value(&d), 100.0);
    }

    #[test]
    fn values_saturate_instead_of_wrapping() {
        let mut d = [0u8; 8];
        let f = field(0, 0, 8, true, Endian::Little, 1.0);
        f.put(&mut d, 1000.0);
        assert_eq!(f.raw(&d), 127);
        f.put(&mut d, -1000.0);
        assert_eq!(f.raw(&d), -128);
    }

    #[test]
    fn overlapping_or_oversized_signals_are_refused_by_name() {
        let mut used = Vec::new();
        let a = field(0, 0, 16, true, Endian::Little, 1.0);
        a.check("cmd.left", 8, &mut used).unwrap();
        let e = field(1, 0, 16, true, Endian::Little, 1.0)
            .check("cmd.right", 8, &mut used)
            .unwrap_err();
        assert!(e.contains("cmd.right") && e.contains("already used"), "{e}");
        let e = field(6, 0, 32, true, Endian::Little, 1.0)
            .check("fb.counts", 8, &mut Vec::new())
            .unwrap_err();
        assert!(e.contains("beyond the frame"), "{e}");
        let e = field(0, 3, 16, true, Endian::Big, 1.0)
            .check("x", 8, &mut Vec::new())
            .unwrap_err();
        assert!(e.contains("big-endian"), "{e}");
    }
}
