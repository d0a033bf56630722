//! `port: sim`: a simulated gauge that speaks the wire. It holds the master end of a
//! pseudo-terminal and writes bit-exact packets on it, four a mission-second, each the
//! thickness the simulated plate gives under the probe (the same world as the `sim-ut` probe)
//! as the gauge would display it: scaled to 6400 m/s, quantised to its resolution, in its
//! units and range. The back end reads them from the slave end through the serial port like
//! any tty. Packets are written as mission time passes, when the back end asks, so the stream
//! keeps the simulation's pace and a run is repeatable. Injectable: no-readings, line noise
//! with torn packets, extra scatter, imperial units, silence.

use crate::config::SimGauge;
use crate::packet::{ETB, GAUGE_VELOCITY, Packet, SOH, Status};
use planner_sdk::Specimen;
use serialport::{SerialPort, TTYPort};
use std::io::Write;

/// Packets a second the gauge sends.
pub const PACKETS_PER_S: f64 = 4.0;

/// The simulated gauge.
pub struct SimulatedGauge {
    master: TTYPort,
    // Held open so that the line stays up whatever the reader does.
    _slave: TTYPort,
    slave_name: String,
    specimen: Box<dyn Specimen>,
    cfg: SimGauge,
    velocity: f64,
    next_at: f64,
    sent: u64,
    rng: u64,
}

impl SimulatedGauge {
    /// A gauge on a new pseudo-terminal measuring `specimen`, of sound velocity `velocity`.
    pub fn new(
        cfg: SimGauge,
        velocity: f64,
        specimen: Box<dyn Specimen>,
    ) -> std::io::Result<SimulatedGauge> {
        let (master, slave) = TTYPort::pair().map_err(std::io::Error::other)?;
        let slave_name = slave
            .name()
            .ok_or_else(|| std::io::Error::other("the pseudo-terminal has no name"))?;
        let next_at = specimen.time() + 1.0 / PACKETS_PER_S;
        let rng = cfg.seed ^ 0x9E37_79B9_7F4A_7C15;
        Ok(SimulatedGauge {
            master,
            _slave: slave,
            slave_name,
            specimen,
            cfg,
            velocity,
            next_at,
            sent: 0,
            rng,
        })
    }

    /// The device the back end opens (`/dev/pts/N`).
    pub fn port_name(&self) -> &str {
        &self.slave_name
    }

    /// The mission time.
    pub fn time(&self) -> f64 {
        self.specimen.time()
    }

    /// Writes every packet due up to mission time `now`; the bytes written.
    pub fn emit_until(&mut self, now: f64) -> std::io::Result<usize> {
        let mut bytes = Vec::new();
        while self.next_at <= now + 1e-9 {
            let at = self.next_at;
            self.next_at += 1.0 / PACKETS_PER_S;
            if self.cfg.silent_after_s.is_some_and(|s| at >= s) {
                continue;
            }
            self.sent += 1;
            bytes.extend(self.packet(at).encode());
            if self.cfg.garbage_every > 0
                && self.sent.is_multiple_of(u64::from(self.cfg.garbage_every))
            {
                bytes.extend(self.noise());
            }
        }
        self.master.write_all(&bytes)?;
        self.master.flush()?;
        Ok(bytes.len())
    }

    /// The packet the gauge sends at mission time `at`.
    pub fn packet(&mut self, at: f64) -> Packet {
        let mut status = Status {
            mark2: true,
            high_resolution: self.cfg.high_resolution,
            imperial: self.cfg.imperial,
            high_range: false,
            echoes: self.cfg.echoes,
            remote_calibration: false,
            no_reading: false,
        };
        let lost = self
            .cfg
            .no_readings_s
            .is_some_and(|[a, b]| at >= a && at <= b);
        let every = self.cfg.no_reading_every;
        if lost || (every > 0 && self.sent.is_multiple_of(u64::from(every))) {
            status.echoes = 0;
            return Packet::NoReading { status };
        }
        let truth = self.specimen.gauge().thickness + self.normal() * self.cfg.scatter_mm / 1e3;
        display(truth, self.velocity, status).unwrap_or(Packet::NoReading { status })
    }

    /// A burst of line noise: random bytes with a torn packet in it, never a whole one.
    fn noise(&mut self) -> Vec<u8> {
        let n = 4 + (self.next() % 12) as usize;
        let mut out: Vec<u8> = (0..n).map(|_| self.next() as u8).collect();
        // A packet cut off after two digits, as a reconnected cable leaves one.
        out.extend([SOH, 0b1100_1100, b'1', b'2']);
        // No SOH in the noise may start a packet that reads: a status byte with its bit 0
        // clear followed by digits is broken by the byte after the SOH.
        for i in 0..out.len().saturating_sub(4) {
            if out[i] == SOH && out[i + 1] & 1 == 0 {
                out[i + 2] = 0xFF;
            }
            if out[i] == SOH && out[i + 1] & 1 == 1 && out[i + 2] == ETB {
                out[i + 2] = 0xFF;
            }
        }
        out
    }

    fn next(&mut self) -> u64 {
        // splitmix64
        self.rng = self.rng.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.rng;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn normal(&mut self) -> f64 {
        // Box–Muller on two uniforms in (0, 1].
        let u = ((self.next() >> 11) as f64 + 1.0) / (1u64 << 53) as f64;
        let v = ((self.next() >> 11) as f64 + 1.0) / (1u64 << 53) as f64;
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// How the gauge displays a true thickness `truth`, m, in a material of velocity `velocity`:
/// scaled to 6400 m/s, quantised to its resolution (0.05 mm high, 0.1 mm low), in its units,
/// in the low range when the value fits it; none when it does not fit four digits.
pub fn display(truth: f64, velocity: f64, mut status: Status) -> Option<Packet> {
    if !(truth.is_finite() && truth > 0.0) {
        return None;
    }
    let resolution = if status.high_resolution { 0.05 } else { 0.1 };
    let mm = (truth * 1e3 * GAUGE_VELOCITY / velocity / resolution).round() * resolution;
    let value = mm / status.unit_mm();
    let fits = |s: Status| (value * 10f64.powi(s.decimals() as i32)).round() <= 9999.0;
    status.high_range = false;
    if !fits(status) {
        status.high_range = true;
    }
    let digits = (value * 10f64.powi(status.decimals() as i32)).round();
    (digits <= 9999.0).then_some(Packet::Reading {
        status,
        digits: digits as u16,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stream::Framer;

    fn status(imperial: bool, high_resolution: bool) -> Status {
        Status {
            mark2: true,
            high_resolution,
            imperial,
            high_range: false,
            echoes: 3,
            remote_calibration: false,
            no_reading: false,
        }
    }

    #[test]
    fn the_display_scales_quantises_and_picks_the_range() {
        // 12 mm of steel at 5920 m/s shows 12.97 mm at 6400: 12.95 at 0.05 mm resolution.
        let p = display(0.012, 5920.0, status(false, true)).unwrap();
        assert_eq!(
            p,
            Packet::Reading {
                status: status(false, true),
                digits: 1295
            }
        );
        assert!((p.thickness_m(5920.0).unwrap() - 0.012).abs() < 0.000_05);
        // 120 mm does not fit xx.xx: the high range, xxx.x.
        let p = display(0.120, 6400.0, status(false, true)).unwrap();
        assert!(p.status().high_range);
        assert_eq!(p.displayed_mm(), Some(120.0));
        // Inches: 12.7 mm is 0.500 in, x.xxx in the low range.
        let p = display(0.0127, 6400.0, status(true, true)).unwrap();
        assert!(!p.status().high_range);
        assert!((p.displayed_mm().unwrap() - 12.7).abs() < 0.03);
        // Low resolution: 0.1 mm steps.
        let p = display(0.01234, 6400.0, status(false, false)).unwrap();
        assert_eq!(p.displayed_mm(), Some(12.3));
        assert_eq!(display(-1.0, 5920.0, status(false, true)), None);
        assert_eq!(display(2.0, 5920.0, status(false, true)), None);
    }

    struct Still(f64);
    impl Specimen for Still {
        fn time(&self) -> f64 {
            self.0
        }
        fn gauge(&mut self) -> planner_sdk::GaugeReading {
            planner_sdk::GaugeReading::single(0.012)
        }
        fn sample(&mut self) -> planner_sdk::ScanSample {
            planner_sdk::ScanSample::new(1.0, None)
        }
        fn thickness(&self) -> f64 {
            0.012
        }
    }

    /// Line noise holds a torn packet and random bytes, but nothing that reads as a reading:
    /// between the gauge's packets, only those packets read.
    #[test]
    fn noise_never_holds_a_reading() {
        let mut g = SimulatedGauge::new(SimGauge::default(), 5920.0, Box::new(Still(0.0))).unwrap();
        let real = display(0.012, 5920.0, status(false, true)).unwrap();
        let mut f = Framer::new();
        let mut out = Vec::new();
        for _ in 0..5000 {
            let mut bytes = real.encode();
            bytes.extend(g.noise());
            f.push(&bytes, &mut out);
        }
        let readings: Vec<_> = out
            .iter()
            .filter(|p| matches!(p, Packet::Reading { .. }))
            .collect();
        assert_eq!(readings.len(), 5000);
        assert!(readings.iter().all(|p| **p == real));
        assert!(f.skipped > 5000 * 8);
    }
}
