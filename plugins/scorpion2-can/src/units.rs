//! Wheel speeds and encoder counts between SI (what the executor speaks) and a drive's wire
//! units: wheel radius, encoder resolution, gear ratio, velocity unit and mounting sense.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// Which side of the crawler a drive turns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    /// Left track (positive y).
    Left,
    /// Right track.
    Right,
}

impl std::fmt::Display for Side {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Side::Left => "left",
            Side::Right => "right",
        })
    }
}

/// The unit of a CiA 402 velocity object (0x60FF target, 0x606C actual), set by the drive's
/// configuration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema, Default)]
pub enum VelocityUnit {
    /// Encoder increments per second (the common default of profile velocity mode).
    #[default]
    #[serde(rename = "counts/s")]
    CountsPerS,
    /// Motor revolutions per minute.
    #[serde(rename = "rpm")]
    Rpm,
    /// Tenths of a motor revolution per minute.
    #[serde(rename = "0.1rpm")]
    DeciRpm,
}

/// How one drive's numbers relate to its wheel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelUnits {
    /// Wheel (sprocket) radius, m.
    pub radius: f64,
    /// Encoder counts per motor revolution.
    pub counts_per_rev: f64,
    /// Motor revolutions per wheel revolution.
    pub gear_ratio: f64,
    /// Unit of the velocity objects.
    pub velocity_unit: VelocityUnit,
    /// The motor is mounted mirrored: positive wire values drive the crawler backwards.
    pub invert: bool,
}

impl WheelUnits {
    fn sense(&self) -> f64 {
        if self.invert { -1.0 } else { 1.0 }
    }

    /// Motor revolutions per second → velocity unit.
    fn per_motor_rev_s(&self) -> f64 {
        match self.velocity_unit {
            VelocityUnit::CountsPerS => self.counts_per_rev,
            VelocityUnit::Rpm => 60.0,
            VelocityUnit::DeciRpm => 600.0,
        }
    }

    /// Wheel surface speed, m/s → wire velocity (rounded, saturated to i32).
    pub fn to_wire(&self, speed: f64) -> i32 {
        let v = speed / (TAU * self.radius) * self.gear_ratio * self.per_motor_rev_s();
        (v * self.sense())
            .round()
            .clamp(i32::MIN as f64, i32::MAX as f64) as i32
    }

    /// Wire velocity → wheel surface speed, m/s.
    pub fn from_wire(&self, v: i32) -> f64 {
        v as f64 * self.sense() / self.per_motor_rev_s() / self.gear_ratio * TAU * self.radius
    }

    /// Encoder position (unwrapped) → wheel revolutions.
    pub fn turns(&self, counts: i64) -> f64 {
        counts as f64 * self.sense() / (self.counts_per_rev * self.gear_ratio)
    }

    /// Wheel revolutions → encoder position, as the drive would count it.
    pub fn counts(&self, turns: f64) -> i64 {
        (turns * self.counts_per_rev * self.gear_ratio * self.sense()).floor() as i64
    }
}

/// Follows a wrapping counter of `bits` bits and accumulates it without wrapping.
#[derive(Debug, Clone, Copy, Default)]
pub struct Unwrap {
    last: Option<u64>,
    total: i64,
}

impl Unwrap {
    /// Feeds the next raw reading; returns the accumulated position.
    pub fn feed(&mut self, raw: i64, bits: u32) -> i64 {
        let mask = if bits >= 64 {
            u64::MAX
        } else {
            (1u64 << bits) - 1
        };
        let r = raw as u64 & mask;
        match self.last {
            None => self.total = sign_extend(r, bits),
            Some(l) => {
                // The shortest way round the counter's circle.
                self.total += sign_extend(r.wrapping_sub(l) & mask, bits);
            }
        }
        self.last = Some(r);
        self.total
    }

    /// The accumulated position.
    pub fn total(&self) -> i64 {
        self.total
    }
}

/// Two's-complement value of the low `bits` bits.
pub fn sign_extend(v: u64, bits: u32) -> i64 {
    if bits >= 64 {
        return v as i64;
    }
    let shift = 64 - bits;
    ((v << shift) as i64) >> shift
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wheel(unit: VelocityUnit, invert: bool) -> WheelUnits {
        WheelUnits {
            radius: 0.03,
            counts_per_rev: 1024.0,
            gear_ratio: 1.0,
            velocity_unit: unit,
            invert,
        }
    }

    #[test]
    fn speed_scaling_and_inversion() {
        // 100 mm/s on a 30 mm wheel = 0.5305 rev/s = 543.2 counts/s = 31.83 rpm.
        assert_eq!(wheel(VelocityUnit::CountsPerS, false).to_wire(0.1), 543);
        assert_eq!(wheel(VelocityUnit::CountsPerS, true).to_wire(0.1), -543);
        assert_eq!(wheel(VelocityUnit::Rpm, false).to_wire(0.1), 32);
        assert_eq!(wheel(VelocityUnit::DeciRpm, false).to_wire(0.1), 318);
        let w = wheel(VelocityUnit::CountsPerS, true);
        assert!((w.from_wire(-543) - 0.1).abs() < 2e-4);
        let g = WheelUnits {
            gear_ratio: 50.0,
            ..wheel(VelocityUnit::Rpm, false)
        };
        assert_eq!(g.to_wire(0.1), 1592);
    }

    #[test]
    fn counts_round_trip_through_turns() {
        let w = WheelUnits {
            gear_ratio: 3.0,
            ..wheel(VelocityUnit::CountsPerS, true)
        };
        assert_eq!(w.counts(2.0), -6144);
        assert_eq!(w.turns(-6144), 2.0);
    }

    #[test]
    fn unwrap_follows_a_16_bit_counter_across_its_wrap() {
        let mut u = Unwrap::default();
        assert_eq!(u.feed(65_530, 16), -6);
        assert_eq!(u.feed(3, 16), 3);
        assert_eq!(u.feed(65_535, 16), -1);
        let mut u = Unwrap::default();
        u.feed(i32::MAX as i64, 32);
        assert_eq!(u.feed(i32::MIN as i64, 32), i32::MAX as i64 + 1);
    }
}
