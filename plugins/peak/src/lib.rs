//! The `peak` probe back end: a Peak NDT MicroPulse (MP5PA, MP6, LTPA) over TCP, for line
//! scans. At start it connects, sends the set-up (a `.mps` settings file and the mission's
//! commands, each ended by CR LF) and fires once to see an A-scan come back; each sample then
//! fires the configured test (`CAL <test>`), reads the instrument's binary messages
//! ([`message`]) up to that test's A-scan, and gates it into a line-scan sample ([`ascan`]):
//! back-wall amplitude and thickness, the largest echo between front and back wall, and a loss
//! of coupling when the instrument reports one. A spot gauge is the median thickness of a few
//! A-scans. A timeout, a dropped connection, a malformed or short message or an error from the
//! instrument is a latched fault: never a hang, never a made-up sample. `address: sim` runs
//! the same code against a simulated instrument on 127.0.0.1 ([`sim`]).
//!
//! Samples are fired per control tick (the executor's sample spacing); firing on the
//! instrument's own encoder input is not used.

pub mod ascan;
pub mod config;
pub mod message;
pub mod sim;

pub use config::Config;

use ascan::Gating;
use message::{Malformed, Message};
use planner_sdk::{GaugeReading, PluginError, Probe, ScanSample, Specimen};
use std::io::{Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::path::Path;
use std::time::{Duration, Instant};

/// The back end's name in missions.
pub const NAME: &str = "peak";

/// What the plate is, for gating the A-scans.
#[derive(Debug, Clone, Copy)]
pub struct Plate {
    /// Nominal thickness, m.
    pub thickness: f64,
    /// Sound velocity, m/s.
    pub velocity: f64,
    /// The flaw detector's gate, fraction of the full back wall.
    pub gate: f64,
}

/// The instrument on its TCP link.
pub struct Peak {
    stream: TcpStream,
    address: String,
    gating: Gating,
    test: u16,
    timeout: Duration,
    shots: u32,
    pending: Vec<u8>,
    fault: Option<String>,
    settings: usize,
    fired: u64,
    lost: u64,
    last: Option<(ScanSample, usize)>,
}

/// The set-up commands: the `.mps` file's (relative to `dir`), then the mission's.
fn settings(cfg: &Config, dir: Option<&Path>) -> Result<Vec<String>, PluginError> {
    let mut out = Vec::new();
    if let Some(f) = &cfg.settings_file {
        let path = dir.map_or_else(|| Path::new(f).to_path_buf(), |d| d.join(f));
        let text = std::fs::read_to_string(&path)
            .map_err(|e| PluginError::Config(format!("settings_file {}: {e}", path.display())))?;
        out.extend(
            text.lines()
                .map(str::trim)
                .filter(|l| !l.is_empty() && !l.starts_with(';') && !l.starts_with('#'))
                .map(String::from),
        );
    }
    out.extend(cfg.settings.iter().cloned());
    Ok(out)
}

/// Opens the instrument `config_json` describes for `plate`; `dir` is the mission's folder
/// (for `settings_file`), `specimen` the simulated plate for `address: sim`.
pub fn open(
    config_json: &str,
    plate: Plate,
    dir: Option<&Path>,
    specimen: Option<Box<dyn Specimen>>,
) -> Result<Peak, PluginError> {
    let cfg = Config::from_json(config_json).map_err(PluginError::Config)?;
    let gating = Gating {
        rate_hz: cfg.digitisation_mhz * 1e6,
        start_s: cfg.ascan_start_us * 1e-6,
        velocity: plate.velocity,
        thickness: plate.thickness,
        window: cfg.back_wall_window_mm / 1e3,
        dead_zone: cfg.dead_zone_mm / 1e3,
        reference: cfg.reference_percent / 100.0,
        gate: plate.gate,
    };
    let commands = settings(&cfg, dir)?;
    let address = if cfg.address == "sim" {
        let specimen = specimen.ok_or_else(|| {
            PluginError::Init(
                "address: sim needs the simulator's plate, which this run has not".into(),
            )
        })?;
        sim::spawn(cfg.sim.clone(), gating, specimen)
            .map_err(|e| PluginError::Init(format!("cannot start the simulated MicroPulse: {e}")))?
            .to_string()
    } else {
        cfg.address.clone()
    };
    let timeout = Duration::from_millis(cfg.timeout_ms);
    let init = |e: String| PluginError::Init(format!("MicroPulse at {address}: {e}"));
    let to = address
        .to_socket_addrs()
        .map_err(|e| init(format!("not an address: {e}")))?
        .next()
        .ok_or_else(|| init("not an address".into()))?;
    let stream = TcpStream::connect_timeout(&to, timeout.max(Duration::from_secs(2)))
        .map_err(|e| init(format!("cannot connect: {e}")))?;
    stream.set_nodelay(true).map_err(|e| init(e.to_string()))?;
    let mut p = Peak {
        stream,
        address: address.clone(),
        gating,
        test: cfg.test,
        timeout,
        shots: cfg.gauge_shots,
        pending: Vec::new(),
        fault: None,
        settings: commands.len(),
        fired: 0,
        lost: 0,
        last: None,
    };
    for c in &commands {
        p.send(c)
            .map_err(|e| init(format!("cannot send {c:?}: {e}")))?;
    }
    // The set-up is answered by its first A-scan: an error it caused comes before it.
    p.fire().map_err(|e| {
        init(format!(
            "after the set-up ({} commands): {e}",
            commands.len()
        ))
    })?;
    Ok(p)
}

impl Peak {
    fn send(&mut self, command: &str) -> std::io::Result<()> {
        self.stream.write_all(format!("{command}\r\n").as_bytes())
    }

    /// Fires the test and reads up to its A-scan: the sample, or why there is none.
    fn fire(&mut self) -> Result<ScanSample, String> {
        self.send(&format!("CAL {}", self.test))
            .map_err(|e| format!("cannot fire test {}: {e}", self.test))?;
        self.fired += 1;
        let until = Instant::now() + self.timeout;
        let mut lost = false;
        loop {
            match message::parse(&self.pending) {
                Ok(Some((m, n))) => {
                    self.pending.drain(..n);
                    match m {
                        Message::AScan {
                            amplitudes,
                            full_scale,
                            ..
                        } => {
                            let mut s = ascan::sample(&amplitudes, full_scale, &self.gating);
                            if lost {
                                // No data where the probe was not coupled.
                                s = ScanSample {
                                    coupling_lost: true,
                                    ..ScanSample::new(0.0, None)
                                };
                                self.lost += 1;
                            }
                            self.last = Some((s, amplitudes.len()));
                            return Ok(s);
                        }
                        Message::LossOfCoupling { .. } => lost = true,
                        Message::Indications { .. } => {}
                        Message::Error(e) => return Err(format!("the instrument answered {e}")),
                    }
                    // The A-scan may be in hand already.
                    continue;
                }
                Ok(None) => {}
                Err(e) => return Err(malformed(e)),
            }
            let left = until.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Err(if self.pending.is_empty() {
                    format!("no answer within {} ms", self.timeout.as_millis())
                } else {
                    format!(
                        "a short message: {} bytes of one came within {} ms, not the rest",
                        self.pending.len(),
                        self.timeout.as_millis()
                    )
                });
            }
            let _ = self.stream.set_read_timeout(Some(left));
            let mut buf = [0u8; 8192];
            match self.stream.read(&mut buf) {
                Ok(0) => return Err("the instrument closed the connection".into()),
                Ok(n) => self.pending.extend_from_slice(&buf[..n]),
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) => {}
                Err(e) => return Err(format!("the connection failed: {e}")),
            }
        }
    }

    fn latched(&mut self, what: &str) -> Result<ScanSample, PluginError> {
        if let Some(f) = &self.fault {
            return Err(PluginError::Fault(f.clone()));
        }
        self.fire().map_err(|e| {
            let why = format!("MicroPulse at {}: {what}: {e}", self.address);
            self.fault = Some(why.clone());
            PluginError::Fault(why)
        })
    }
}

fn malformed(e: Malformed) -> String {
    format!("a malformed message ({e})")
}

impl Probe for Peak {
    fn name(&self) -> &str {
        NAME
    }

    fn describe(&mut self) -> Vec<(String, String)> {
        let g = &self.gating;
        let mut d = vec![
            ("address".to_string(), self.address.clone()),
            (
                "set-up".to_string(),
                format!(
                    "{} commands sent, test {} fired per sample",
                    self.settings, self.test
                ),
            ),
            (
                "timebase".to_string(),
                format!(
                    "{:.0} MHz from {:.2} µs; back wall sought at {:.2} ± {:.2} mm, gate {:.0} %",
                    g.rate_hz / 1e6,
                    g.start_s * 1e6,
                    g.thickness * 1e3,
                    g.window * 1e3,
                    g.gate * 100.0
                ),
            ),
            (
                "fired".to_string(),
                format!(
                    "{} A-scans, {} with the coupling lost",
                    self.fired, self.lost
                ),
            ),
        ];
        if let Some((s, n)) = self.last {
            d.push((
                "last".to_string(),
                format!(
                    "{n} points; back wall {:.0} %{}",
                    s.back_wall * 100.0,
                    s.thickness
                        .map_or(String::new(), |t| format!(" at {:.3} mm", t * 1e3))
                ),
            ));
        }
        if let Some(f) = &self.fault {
            d.push(("fault".into(), f.clone()));
        }
        d
    }

    fn sample(&mut self) -> Result<ScanSample, PluginError> {
        self.latched("a line-scan sample")
    }

    fn gauge(&mut self) -> Result<GaugeReading, PluginError> {
        let mut t = Vec::new();
        for _ in 0..self.shots {
            if let Some(x) = self.latched("a spot gauge")?.thickness {
                t.push(x);
            }
        }
        if t.is_empty() {
            return Err(PluginError::Rejected(format!(
                "no back wall above the gate in {} A-scans",
                self.shots
            )));
        }
        t.sort_by(f64::total_cmp);
        let n = t.len();
        Ok(GaugeReading {
            thickness: if n % 2 == 1 {
                t[n / 2]
            } else {
                0.5 * (t[n / 2 - 1] + t[n / 2])
            },
            readings: n as u32,
            spread: t[n - 1] - t[0],
            echoes: None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::{Arc, Mutex};

    /// A 12 mm plate with a lamination at 6 mm under the probe while `flaw` is set.
    #[derive(Clone)]
    struct Plate12(Arc<Mutex<(f64, bool)>>);

    impl Specimen for Plate12 {
        fn time(&self) -> f64 {
            self.0.lock().unwrap().0
        }
        fn gauge(&mut self) -> GaugeReading {
            GaugeReading::single(0.012)
        }
        fn sample(&mut self) -> ScanSample {
            if self.0.lock().unwrap().1 {
                ScanSample::new(
                    0.0,
                    Some(planner_sdk::Indication {
                        depth: 0.006,
                        amplitude: 0.8,
                    }),
                )
            } else {
                ScanSample::new(0.97, None)
            }
        }
        fn thickness(&self) -> f64 {
            0.012
        }
    }

    const PLATE: Plate = Plate {
        thickness: 0.012,
        velocity: 5920.0,
        gate: 0.2,
    };

    fn instrument(sim: &str) -> (Result<Peak, PluginError>, Plate12) {
        let p = Plate12(Arc::new(Mutex::new((0.0, false))));
        let json = format!(
            r#"{{"address": "sim", "settings": ["DOF 1", "GATS 1 0 2000"], "timeout_ms": 300, "sim": {sim}}}"#
        );
        (open(&json, PLATE, None, Some(Box::new(p.clone()))), p)
    }

    #[test]
    fn samples_over_tcp_give_back_what_the_plate_gives() {
        let (peak, plate) = instrument("{}");
        let mut peak = peak.unwrap();
        let s = peak.sample().unwrap();
        assert!((s.back_wall - 0.97).abs() < 0.02, "{s:?}");
        assert!((s.thickness.unwrap() - 0.012).abs() < 0.000_05, "{s:?}");
        assert!(s.indication.is_none() && !s.coupling_lost);
        plate.0.lock().unwrap().1 = true;
        let s = peak.sample().unwrap();
        let i = s.indication.unwrap();
        assert!(
            (i.depth - 0.006).abs() < 0.000_05 && (i.amplitude - 0.8).abs() < 0.02,
            "{s:?}"
        );
        assert!(s.back_wall < 0.05 && s.thickness.is_none(), "{s:?}");
        plate.0.lock().unwrap().1 = false;
        let g = peak.gauge().unwrap();
        assert_eq!(g.readings, 5);
        assert!((g.thickness - 0.012).abs() < 0.000_05);
        let d = peak.describe();
        assert!(
            d.iter()
                .any(|(k, v)| k == "fired" && v.starts_with("8 A-scans")),
            "{d:?}"
        );
    }

    #[test]
    fn sixteen_bit_ascans_read_the_same() {
        let p = Plate12(Arc::new(Mutex::new((0.0, false))));
        let mut peak = open(
            r#"{"address": "sim", "settings": ["DOF 4"]}"#,
            PLATE,
            None,
            Some(Box::new(p)),
        )
        .unwrap();
        let s = peak.sample().unwrap();
        assert!((s.thickness.unwrap() - 0.012).abs() < 0.000_05, "{s:?}");
    }

    #[test]
    fn lost_coupling_is_a_sample_without_data() {
        let (peak, plate) = instrument(r#"{"coupling_lost_s": [1, 2]}"#);
        let mut peak = peak.unwrap();
        plate.0.lock().unwrap().0 = 1.5;
        let t = Instant::now();
        let s = peak.sample().unwrap();
        assert!(
            t.elapsed() < Duration::from_millis(100),
            "{:?}",
            t.elapsed()
        );
        assert!(
            s.coupling_lost && s.thickness.is_none() && s.indication.is_none(),
            "{s:?}"
        );
        plate.0.lock().unwrap().0 = 2.5;
        assert!(!peak.sample().unwrap().coupling_lost);
    }

    /// Every fault is named and latched: the next call says the same, without asking again.
    #[test]
    fn each_fault_is_named_and_latched() {
        for (sim, says) in [
            (r#"{"disconnect_after_s": 1}"#, "closed the connection"),
            (r#"{"short_message_at_s": 1}"#, "a short message"),
            (r#"{"error_at_s": 1}"#, "answered error 'F'"),
            (
                r#"{"garbage_at_s": 1}"#,
                "malformed message (unknown message header 0x55)",
            ),
            (r#"{"silent_after_s": 1}"#, "no answer within 300 ms"),
        ] {
            let (peak, plate) = instrument(sim);
            let mut peak = peak.unwrap();
            assert!(peak.sample().is_ok(), "{sim}");
            plate.0.lock().unwrap().0 = 1.0;
            let t = Instant::now();
            let e = peak.sample().unwrap_err();
            assert!(t.elapsed() < Duration::from_secs(2), "{sim}: no hang");
            assert!(
                matches!(&e, PluginError::Fault(m) if m.contains(says)),
                "{sim}: {e}"
            );
            let again = peak.sample().unwrap_err();
            assert_eq!(again, e, "{sim}: latched");
        }
    }

    #[test]
    fn a_refused_set_up_or_no_instrument_fails_to_open_naming_it() {
        let p = Plate12(Arc::new(Mutex::new((0.0, false))));
        let e = open(
            r#"{"address": "sim", "settings": ["XYZ 1"]}"#,
            PLATE,
            None,
            Some(Box::new(p)),
        )
        .err()
        .unwrap();
        assert!(
            matches!(&e, PluginError::Init(m) if m.contains("error '?'") && m.contains("1 commands")),
            "{e}"
        );
        // Nothing listens on port 9 of loopback.
        let e = open(r#"{"address": "127.0.0.1:9"}"#, PLATE, None, None)
            .err()
            .unwrap();
        assert!(
            matches!(&e, PluginError::Init(m) if m.contains("127.0.0.1:9") && m.contains("cannot connect")),
            "{e}"
        );
    }

    #[test]
    fn a_settings_file_is_sent_line_by_line() {
        let dir = std::env::temp_dir().join(format!("peak-mps-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(
            dir.join("probe.mps"),
            "; plate set-up\nDOF 1\n\nGATS 1 0 2000\n",
        )
        .unwrap();
        let cfg = Config::from_json(
            r#"{"address": "sim", "settings_file": "probe.mps", "settings": ["PRF 1000"]}"#,
        )
        .unwrap();
        assert_eq!(
            settings(&cfg, Some(&dir)).unwrap(),
            ["DOF 1", "GATS 1 0 2000", "PRF 1000"]
        );
        let cfg = Config::from_json(r#"{"address": "sim", "settings_file": "none.mps"}"#).unwrap();
        let e = settings(&cfg, Some(&dir)).unwrap_err();
        assert!(
            matches!(&e, PluginError::Config(m) if m.contains("none.mps")),
            "{e}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
