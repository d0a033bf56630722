//! `address: sim`: a simulated MicroPulse on 127.0.0.1 that speaks the wire. It takes ASCII
//! commands ended by CR (CR LF too), keeps the data format `DOF` sets, refuses a command it
//! does not know with the simple error 0x06 `?`, and answers each `CAL <test>` with an A-scan
//! computed from the simulated plate under the probe (the same world as the `sim-ut` probe):
//! the front wall's pulse, the back wall's echo at the plate's thickness with the amplitude the
//! plate gives, a flaw's echo at its depth, grain noise, digitised at the instrument's rate.
//! Injectable: lost coupling (a loss-of-coupling message, then an A-scan without echoes),
//! a dropped connection, an A-scan cut off half-way, an error reply, a stray byte, silence.

use crate::ascan::Gating;
use crate::config::SimInstrument;
use crate::message::{self, ASCAN, ERROR, LOSS_OF_COUPLING, Source};
use planner_sdk::Specimen;
use std::io::{BufRead, BufReader, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};

/// Commands the simulated instrument takes (others are answered with an error).
const KNOWN: &[&str] = &[
    "RST", "DOF", "GATS", "SWP", "CAL", "CALS", "STA", "VEL", "PRF", "GAN", "GANS", "PSV", "PDW",
    "FRQ", "FLT", "DLY", "RNG", "TXN", "RXN", "ENC", "NUM",
];

/// Width of an echo's envelope (one standard deviation), s: about half a period of a
/// 2.25 MHz probe.
const ECHO_SIGMA_S: f64 = 0.22e-6;

/// Starts the simulated instrument: the address it listens on. It serves one connection at a
/// time until the process ends.
pub fn spawn(
    cfg: SimInstrument,
    gating: Gating,
    specimen: Box<dyn Specimen>,
) -> std::io::Result<SocketAddr> {
    let listener = TcpListener::bind("127.0.0.1:0")?;
    let addr = listener.local_addr()?;
    std::thread::Builder::new()
        .name("micropulse sim".into())
        .spawn(move || {
            let mut inst = Instrument {
                cfg,
                gating,
                specimen,
                format: 1,
                rng: 0x5EED_1067,
            };
            for stream in listener.incoming().flatten() {
                // A connection that ends (dropped, or the back end gone) waits for the next.
                let _ = inst.serve(stream);
            }
        })?;
    Ok(addr)
}

struct Instrument {
    cfg: SimInstrument,
    gating: Gating,
    specimen: Box<dyn Specimen>,
    format: u8,
    rng: u64,
}

impl Instrument {
    fn serve(&mut self, stream: TcpStream) -> std::io::Result<()> {
        stream.set_nodelay(true)?;
        let mut out = stream.try_clone()?;
        let mut lines = BufReader::new(stream);
        let mut line = Vec::new();
        loop {
            line.clear();
            if lines.read_until(b'\r', &mut line)? == 0 {
                return Ok(());
            }
            let text = String::from_utf8_lossy(&line);
            let text = text.trim_matches(|c: char| c == '\r' || c == '\n' || c == ' ');
            if text.is_empty() {
                continue;
            }
            let now = self.specimen.time();
            let after = |t: Option<f64>| t.is_some_and(|t| now >= t);
            if after(self.cfg.disconnect_after_s) {
                let _ = out.shutdown(std::net::Shutdown::Both);
                return Ok(());
            }
            let mut words = text.split_whitespace();
            let cmd = words.next().unwrap_or_default().to_ascii_uppercase();
            if !KNOWN.contains(&cmd.as_str()) {
                out.write_all(&[ERROR, b'?'])?;
                continue;
            }
            match cmd.as_str() {
                "DOF" => {
                    self.format = words.next().and_then(|w| w.parse().ok()).unwrap_or(1);
                }
                "CAL" | "CALS" => {
                    if after(self.cfg.silent_after_s) {
                        continue;
                    }
                    if after(self.cfg.error_at_s) {
                        out.write_all(&[ERROR, b'F'])?;
                        continue;
                    }
                    if after(self.cfg.garbage_at_s) {
                        out.write_all(&[0x55])?;
                        continue;
                    }
                    let test: u16 = words.next().and_then(|w| w.parse().ok()).unwrap_or(1);
                    let src = Source {
                        // DOF 1-6 report test 1 as 0.
                        test: if self.format <= 6 {
                            test.saturating_sub(1)
                        } else {
                            test
                        },
                        sweep: 0,
                        format: self.format,
                        gate: 0,
                        channel: 0,
                    };
                    let lost = self
                        .cfg
                        .coupling_lost_s
                        .is_some_and(|[a, b]| now >= a && now <= b);
                    let mut bytes = Vec::new();
                    if lost {
                        bytes.extend(message::encode(LOSS_OF_COUPLING, src, &[1]));
                    }
                    bytes.extend(message::encode(ASCAN, src, &self.ascan(lost)));
                    if after(self.cfg.short_message_at_s) {
                        bytes.truncate(bytes.len() / 2);
                    }
                    out.write_all(&bytes)?;
                }
                _ => {}
            }
        }
    }

    /// The A-scan's data bytes for the plate under the probe now.
    fn ascan(&mut self, lost: bool) -> Vec<u8> {
        let g = self.gating;
        let full: f64 = if self.format == 4 { 65535.0 } else { 255.0 };
        let mut echoes: Vec<(f64, f64)> = Vec::new();
        if !lost {
            let s = self.specimen.sample();
            // The front wall rings at the surface.
            echoes.push((0.0, 1.2));
            echoes.push((self.specimen.thickness(), s.back_wall));
            if let Some(i) = s.indication {
                echoes.push((i.depth, i.amplitude));
            }
        }
        let noise = self.cfg.noise_percent.unwrap_or(1.0) / 100.0;
        let sigma = ECHO_SIGMA_S * g.rate_hz;
        let n = g.points();
        let mut data = Vec::with_capacity(n * 2);
        for i in 0..n {
            let mut v: f64 = echoes
                .iter()
                .map(|(d, a)| {
                    let x = i as f64 - g.index(*d);
                    a * g.reference * (-x * x / (2.0 * sigma * sigma)).exp()
                })
                .sum();
            v += noise * self.uniform();
            let q = (v * full).round().clamp(0.0, full);
            if self.format == 4 {
                data.extend_from_slice(&(q as u16).to_le_bytes());
            } else {
                data.push(q as u8);
            }
        }
        data
    }

    fn uniform(&mut self) -> f64 {
        self.rng ^= self.rng << 13;
        self.rng ^= self.rng >> 7;
        self.rng ^= self.rng << 17;
        (self.rng >> 11) as f64 / (1u64 << 53) as f64
    }
}
