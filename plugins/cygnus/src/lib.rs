//! The `cygnus` probe back end: a Cygnus ROV / Mark 2+ ultrasonic thickness gauge (Cygnus 1,
//! MINI ROV, UW-TSR) on its RS-422 serial stream, for spot thickness gauges. The gauge only
//! transmits, four packets a second; the back end drains the line at every control tick, cuts
//! it into packets ([`stream`]), decodes them ([`packet`]), scales each reading from the
//! gauge's 6400 m/s to the plate's material, refuses values out of range, and makes a gauge
//! stop's readings into one: their median, with count, spread and echo count, or a rejection
//! when too few are valid or they scatter ([`dwell`]). A line silent for longer than
//! `silence_s` is a latched fault that stops the run. `port: sim` runs the same code against
//! a simulated gauge on a pseudo-terminal ([`sim`]).
//!
//! Line scans need a scanning instrument: this back end says it takes none
//! ([`Probe::scans`]), and a mission with line scans is refused before anything moves.

pub mod config;
pub mod dwell;
pub mod packet;
pub mod sim;
pub mod stream;

pub use config::Config;

use dwell::{Dwell, Rules};
use packet::{Packet, Status};
use planner_sdk::{GaugeReading, PluginError, Probe, ScanSample, Specimen};
use serialport::SerialPort;
use sim::SimulatedGauge;
use std::io::Read;
use std::time::{Duration, Instant};

/// The back end's name in missions.
pub const NAME: &str = "cygnus";

/// The gauge streams about 2 s after power-up: the first packet may take this long, s.
const FIRST_PACKET_S: f64 = 3.0;

/// How long a read of bytes the simulated gauge has written may take, wall time.
const SIM_READ: Duration = Duration::from_secs(2);

/// What the gauge has said so far, for `planner probe check`.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct LineCounts {
    /// Whole packets read.
    pub packets: u64,
    /// Of which readings.
    pub readings: u64,
    /// Of which without a reading.
    pub no_readings: u64,
    /// Bytes skipped as line noise.
    pub skipped: u64,
}

/// The gauge on its serial line.
pub struct Cygnus {
    port: Box<dyn SerialPort>,
    device: String,
    sim: Option<SimulatedGauge>,
    wall: Instant,
    framer: stream::Framer,
    velocity: f64,
    rules: Rules,
    range: [f64; 2],
    silence_s: f64,
    last_packet: Option<f64>,
    opened_at: f64,
    dwell: Option<Dwell>,
    fault: Option<String>,
    counts: LineCounts,
    last: Option<Packet>,
}

/// Opens the gauge `config_json` describes, for a plate of `thickness`, m, whose material has
/// sound velocity `velocity`, m/s; `specimen` is the simulated plate for `port: sim`.
pub fn open(
    config_json: &str,
    velocity: f64,
    thickness: f64,
    specimen: Option<Box<dyn Specimen>>,
) -> Result<Cygnus, PluginError> {
    let cfg = Config::from_json(config_json).map_err(PluginError::Config)?;
    let sim = if cfg.port == "sim" {
        let specimen = specimen.ok_or_else(|| {
            PluginError::Init(
                "port: sim needs the simulator's plate, which this run has not".into(),
            )
        })?;
        Some(
            SimulatedGauge::new(cfg.sim.clone(), velocity, specimen).map_err(|e| {
                PluginError::Init(format!(
                    "cannot make the simulated gauge's pseudo-terminal: {e}"
                ))
            })?,
        )
    } else {
        None
    };
    let device = sim
        .as_ref()
        .map_or(cfg.port.clone(), |s| s.port_name().to_string());
    let port = serialport::new(&device, cfg.baud)
        .data_bits(serialport::DataBits::Eight)
        .parity(serialport::Parity::None)
        .stop_bits(serialport::StopBits::One)
        .flow_control(serialport::FlowControl::None)
        .timeout(SIM_READ)
        .open()
        .map_err(|e| {
            PluginError::Init(format!("cannot open the gauge's serial port {device}: {e}"))
        })?;
    let range = cfg
        .range_mm
        .map_or([0.000_5, 2.0 * thickness], |[a, b]| [a / 1e3, b / 1e3]);
    let mut g = Cygnus {
        port,
        device,
        sim,
        wall: Instant::now(),
        framer: stream::Framer::new(),
        velocity,
        rules: Rules {
            min_readings: cfg.min_readings,
            max_spread: cfg.max_spread_mm / 1e3,
        },
        range,
        silence_s: cfg.silence_s,
        last_packet: None,
        opened_at: 0.0,
        dwell: None,
        fault: None,
        counts: LineCounts::default(),
        last: None,
    };
    g.opened_at = g.now();
    Ok(g)
}

impl Cygnus {
    /// The time the gauge's packets are counted in, s: the mission's on the simulated gauge,
    /// the wall's on a real one.
    fn now(&self) -> f64 {
        match &self.sim {
            Some(s) => s.time(),
            None => self.wall.elapsed().as_secs_f64(),
        }
    }

    /// What the line has carried.
    pub fn counts(&self) -> &LineCounts {
        &self.counts
    }

    /// The last packet read.
    pub fn last_packet(&self) -> Option<Packet> {
        self.last
    }

    /// The device read.
    pub fn device(&self) -> &str {
        &self.device
    }

    /// Reads what the line holds, decodes it into the dwell (if one is open), and notices a
    /// silent line; a fault, once found, stays.
    fn pump(&mut self) -> Result<(), PluginError> {
        if let Some(f) = &self.fault {
            return Err(PluginError::Fault(f.clone()));
        }
        let now = self.now();
        let bytes = self.read(now).map_err(|e| {
            self.latch(format!(
                "cannot read the gauge's serial port {}: {e}",
                self.device
            ))
        })?;
        let mut packets = Vec::new();
        let before = self.framer.skipped;
        self.framer.push(&bytes, &mut packets);
        self.counts.skipped += self.framer.skipped - before;
        for p in packets {
            self.take(p, now);
        }
        let limit = match self.last_packet {
            Some(_) => self.silence_s,
            None => self.silence_s.max(FIRST_PACKET_S),
        };
        let since = now - self.last_packet.unwrap_or(self.opened_at);
        if since > limit {
            return Err(self.latch(format!(
                "no packet from the gauge on {} for {since:.1} s (it sends 4 a second): the line is silent (cable, power or the gauge)",
                self.device
            )));
        }
        Ok(())
    }

    /// The bytes waiting on the line: on the simulated gauge, exactly those it wrote up to
    /// `now`; on a real one, whatever has arrived.
    fn read(&mut self, now: f64) -> std::io::Result<Vec<u8>> {
        let mut out = Vec::new();
        let mut buf = [0u8; 1024];
        if let Some(sim) = &mut self.sim {
            let due = sim.emit_until(now)?;
            while out.len() < due {
                let want = (due - out.len()).min(buf.len());
                let n = self.port.read(&mut buf[..want])?;
                out.extend_from_slice(&buf[..n]);
            }
            return Ok(out);
        }
        loop {
            let waiting = self.port.bytes_to_read().map_err(std::io::Error::other)? as usize;
            if waiting == 0 {
                return Ok(out);
            }
            let want = waiting.min(buf.len());
            let n = self.port.read(&mut buf[..want])?;
            out.extend_from_slice(&buf[..n]);
        }
    }

    fn take(&mut self, p: Packet, now: f64) {
        self.last_packet = Some(now);
        self.last = Some(p);
        self.counts.packets += 1;
        let thickness = p.thickness_m(self.velocity);
        match thickness {
            Some(_) => self.counts.readings += 1,
            None => self.counts.no_readings += 1,
        }
        let Some(d) = self.dwell.as_mut() else {
            return;
        };
        match thickness {
            Some(t) if t < self.range[0] || t > self.range[1] => d.out_of_range.push(t * 1e3),
            Some(t) => d.valid.push((t, p.status().echoes)),
            None => d.no_readings += 1,
        }
    }

    fn latch(&mut self, why: String) -> PluginError {
        self.fault = Some(why.clone());
        PluginError::Fault(why)
    }

    /// What the last packet's status byte says, in words.
    pub fn status_words(s: Status) -> String {
        format!(
            "{}, {} resolution, {}, {} range, {} echoes, {} calibration",
            if s.mark2 { "Mark 2+" } else { "Mark 1" },
            if s.high_resolution { "high" } else { "low" },
            if s.imperial { "inches" } else { "mm" },
            if s.high_range { "high" } else { "low" },
            s.echoes,
            if s.remote_calibration {
                "remote"
            } else {
                "local"
            }
        )
    }
}

impl Probe for Cygnus {
    fn name(&self) -> &str {
        NAME
    }

    fn scans(&self) -> bool {
        false
    }

    fn start(&mut self) -> Result<(), PluginError> {
        self.pump()
    }

    fn describe(&mut self) -> Vec<(String, String)> {
        let c = &self.counts;
        let mut d = vec![
            ("device".to_string(), self.device.clone()),
            (
                "gauge".to_string(),
                self.last
                    .map_or("no packet yet".into(), |p| Cygnus::status_words(p.status())),
            ),
            (
                "line".to_string(),
                format!(
                    "{} packets ({} readings, {} without), {} bytes skipped as noise",
                    c.packets, c.readings, c.no_readings, c.skipped
                ),
            ),
            (
                "velocity".to_string(),
                format!(
                    "{:.0} m/s (readings scaled from the gauge's 6400 m/s)",
                    self.velocity
                ),
            ),
        ];
        if let Some(mm) = self.last.and_then(|p| p.displayed_mm()) {
            d.push(("displayed".into(), format!("{mm:.3} mm at 6400 m/s")));
        }
        if let Some(f) = &self.fault {
            d.push(("fault".into(), f.clone()));
        }
        d
    }

    fn poll(&mut self) -> Result<(), PluginError> {
        self.pump()
    }

    fn start_gauge(&mut self) -> Result<(), PluginError> {
        self.pump()?;
        self.dwell = Some(Dwell::default());
        Ok(())
    }

    fn sample(&mut self) -> Result<ScanSample, PluginError> {
        Err(PluginError::Runtime(
            "the cygnus gauge takes spot readings only (4 a second); line scans need a scanning instrument".into(),
        ))
    }

    fn gauge(&mut self) -> Result<GaugeReading, PluginError> {
        self.pump()?;
        let d = self.dwell.take().unwrap_or_default();
        d.reading(self.rules).map_err(PluginError::Rejected)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::{Arc, Mutex};

    /// A plate 12 mm thick whose time the test moves.
    #[derive(Clone)]
    struct Plate(Arc<Mutex<f64>>, f64);

    impl Specimen for Plate {
        fn time(&self) -> f64 {
            *self.0.lock().unwrap()
        }
        fn gauge(&mut self) -> GaugeReading {
            GaugeReading::single(self.1)
        }
        fn sample(&mut self) -> ScanSample {
            ScanSample::new(1.0, None)
        }
        fn thickness(&self) -> f64 {
            self.1
        }
    }

    fn gauge(sim: &str) -> (Cygnus, Plate) {
        let plate = Plate(Arc::new(Mutex::new(0.0)), 0.012);
        let json = format!(r#"{{"port": "sim", "sim": {sim}}}"#);
        let g = open(&json, 5920.0, 0.012, Some(Box::new(plate.clone()))).unwrap();
        (g, plate)
    }

    /// Runs ticks of 0.1 s to mission time `to`.
    fn run_to(g: &mut Cygnus, p: &Plate, to: f64) -> Result<(), PluginError> {
        loop {
            let t = *p.0.lock().unwrap();
            if t >= to - 1e-9 {
                return Ok(());
            }
            *p.0.lock().unwrap() = t + 0.1;
            g.poll()?;
        }
    }

    fn dwell(g: &mut Cygnus, p: &Plate, s: f64) -> Result<GaugeReading, PluginError> {
        g.start_gauge()?;
        let t = *p.0.lock().unwrap();
        run_to(g, p, t + s)?;
        g.gauge()
    }

    #[test]
    fn a_dwell_over_the_pseudo_terminal_gives_the_median_scaled_to_the_material() {
        let (mut g, p) = gauge("{}");
        g.start().unwrap();
        run_to(&mut g, &p, 1.0).unwrap();
        let r = dwell(&mut g, &p, 2.0).unwrap();
        // 2 s at 4 a second.
        assert_eq!(r.readings, 8);
        assert!((r.thickness - 0.012).abs() < 0.000_05, "{}", r.thickness);
        assert_eq!(r.echoes, Some(3));
        assert!(g.counts().packets >= 12 && g.counts().skipped == 0);
    }

    #[test]
    fn inches_read_the_same_thickness() {
        let (mut g, p) = gauge(r#"{"imperial": true}"#);
        let r = dwell(&mut g, &p, 2.0).unwrap();
        assert!((r.thickness - 0.012).abs() < 0.000_06, "{}", r.thickness);
        assert!(g.last_packet().unwrap().status().imperial);
    }

    #[test]
    fn line_noise_is_skipped_and_readings_still_come() {
        let (mut g, p) = gauge(r#"{"garbage_every": 1}"#);
        let r = dwell(&mut g, &p, 2.0).unwrap();
        assert_eq!(r.readings, 8);
        assert!((r.thickness - 0.012).abs() < 0.000_05);
        assert!(g.counts().skipped > 8 * 8, "{:?}", g.counts());
    }

    #[test]
    fn a_dwell_of_no_readings_is_rejected_and_the_run_goes_on() {
        let (mut g, p) = gauge(r#"{"no_readings_s": [1.0, 3.2]}"#);
        run_to(&mut g, &p, 1.0).unwrap();
        let e = dwell(&mut g, &p, 2.0).unwrap_err();
        assert!(
            matches!(&e, PluginError::Rejected(m) if m.contains("0 valid readings") && m.contains("without a reading")),
            "{e}"
        );
        // Coupling back: the next gauge reads.
        run_to(&mut g, &p, 4.0).unwrap();
        assert!(dwell(&mut g, &p, 2.0).is_ok());
    }

    #[test]
    fn scattered_readings_are_rejected() {
        let (mut g, p) = gauge(r#"{"scatter_mm": 1.0, "seed": 3}"#);
        let e = dwell(&mut g, &p, 2.0).unwrap_err();
        assert!(
            matches!(&e, PluginError::Rejected(m) if m.contains("scatter")),
            "{e}"
        );
    }

    #[test]
    fn out_of_range_readings_are_refused() {
        let plate = Plate(Arc::new(Mutex::new(0.0)), 0.012);
        let mut g = open(
            r#"{"port": "sim", "range_mm": [1, 10]}"#,
            5920.0,
            0.012,
            Some(Box::new(plate.clone())),
        )
        .unwrap();
        let e = dwell(&mut g, &plate, 2.0).unwrap_err();
        assert!(
            matches!(&e, PluginError::Rejected(m) if m.contains("8 out of range (11.98 mm")),
            "{e}"
        );
    }

    #[test]
    fn a_silent_line_is_a_latched_fault() {
        let (mut g, p) = gauge(r#"{"silent_after_s": 2.0}"#);
        run_to(&mut g, &p, 2.7).unwrap();
        let e = run_to(&mut g, &p, 4.0).unwrap_err();
        assert!(
            matches!(&e, PluginError::Fault(m) if m.contains("silent") && m.contains("/dev/pts/")),
            "{e}"
        );
        // It stays: every later call says so.
        assert!(matches!(g.gauge(), Err(PluginError::Fault(_))));
    }

    #[test]
    fn it_takes_no_line_scans_and_a_missing_port_is_named() {
        let (mut g, _) = gauge("{}");
        assert!(!g.scans());
        assert!(g.sample().is_err());
        let e = open(r#"{"port": "/dev/ttyNOPE9"}"#, 5920.0, 0.012, None)
            .err()
            .unwrap();
        assert!(
            matches!(&e, PluginError::Init(m) if m.contains("/dev/ttyNOPE9")),
            "{e}"
        );
    }
}
