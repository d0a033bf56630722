//! The `config:` map of `probe: {plugin: cygnus}`: the serial device (or `sim`), what a gauge's
//! dwell must hold, when the line counts as silent, and the simulated gauge's settings and
//! injectable faults.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The gauge's settings.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// The serial device the gauge's RS-422 line arrives on (a USB–RS-422 adapter:
    /// `/dev/ttyUSB0`), or `sim`: the simulated gauge, streaming on a pseudo-terminal.
    pub port: String,
    /// Line speed, baud (the gauge sends at 2400, 8 data bits, no parity, 1 stop bit).
    #[serde(default = "baud")]
    pub baud: u32,
    /// Valid readings a gauge's dwell needs (the gauge sends 4 a second).
    #[serde(default = "min_readings")]
    pub min_readings: usize,
    /// Largest spread of a dwell's valid readings (largest less smallest), mm.
    #[serde(default = "max_spread")]
    pub max_spread_mm: f64,
    /// Readings outside `[least, most]`, mm (after scaling to the material), are refused
    /// (default 0.5 mm to twice the plate's thickness).
    #[serde(default)]
    pub range_mm: Option<[f64; 2]>,
    /// No packet for this long is a fault that stops the run, s.
    #[serde(default = "silence")]
    pub silence_s: f64,
    /// The simulated gauge (`port: sim`).
    #[serde(default)]
    pub sim: SimGauge,
}

/// The simulated gauge: what it displays, and what goes wrong with it.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SimGauge {
    /// Displays inches.
    #[serde(default)]
    pub imperial: bool,
    /// High resolution (0.05 mm) rather than low (0.1 mm).
    #[serde(default = "yes")]
    pub high_resolution: bool,
    /// Echoes it reports finding (multiple-echo mode), 0-3.
    #[serde(default = "three")]
    pub echoes: u8,
    /// Every Nth packet says there is no reading (0: none do).
    #[serde(default)]
    pub no_reading_every: u32,
    /// No reading at all between these mission times, s (coupling lost).
    #[serde(default)]
    pub no_readings_s: Option<[f64; 2]>,
    /// After every Nth packet, a burst of line noise with torn packets in it (0: none).
    #[serde(default)]
    pub garbage_every: u32,
    /// Readings scatter this much more than the plate's noise (one standard deviation), mm.
    #[serde(default)]
    pub scatter_mm: f64,
    /// The line falls silent from this mission time, s.
    #[serde(default)]
    pub silent_after_s: Option<f64>,
    /// Seed of the noise and scatter.
    #[serde(default)]
    pub seed: u64,
}

impl Default for SimGauge {
    fn default() -> Self {
        SimGauge {
            imperial: false,
            high_resolution: true,
            echoes: 3,
            no_reading_every: 0,
            no_readings_s: None,
            garbage_every: 0,
            scatter_mm: 0.0,
            silent_after_s: None,
            seed: 0,
        }
    }
}

fn baud() -> u32 {
    2400
}
fn min_readings() -> usize {
    3
}
fn max_spread() -> f64 {
    0.3
}
fn silence() -> f64 {
    1.0
}
fn yes() -> bool {
    true
}
fn three() -> u8 {
    3
}

impl Config {
    /// The settings in `json` (empty: not allowed, the port must be named), checked.
    pub fn from_json(json: &str) -> Result<Config, String> {
        if json.trim().is_empty() {
            return Err("port is required: the gauge's serial device (/dev/ttyUSB0) or sim".into());
        }
        let c: Config = serde_json::from_str(json).map_err(|e| e.to_string())?;
        if c.port.trim().is_empty() {
            return Err("port is empty".into());
        }
        if c.min_readings == 0 {
            return Err("min_readings must be at least 1".into());
        }
        if c.max_spread_mm.is_nan() || c.max_spread_mm <= 0.0 {
            return Err(format!(
                "max_spread_mm must be above 0, not {}",
                c.max_spread_mm
            ));
        }
        if c.silence_s.is_nan() || c.silence_s <= 0.25 {
            return Err(format!(
                "silence_s must be above 0.25 s (the gauge sends every 0.25 s), not {}",
                c.silence_s
            ));
        }
        if let Some([lo, hi]) = c.range_mm
            && !(lo >= 0.0 && hi > lo)
        {
            return Err(format!("range_mm [{lo}, {hi}] is not a range"));
        }
        if c.sim.echoes > 3 {
            return Err(format!("sim.echoes is 0 to 3, not {}", c.sim.echoes));
        }
        Ok(c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_gauges_and_bad_settings_are_named() {
        let c = Config::from_json(r#"{"port": "/dev/ttyUSB0"}"#).unwrap();
        assert_eq!((c.baud, c.min_readings, c.silence_s), (2400, 3, 1.0));
        assert!(c.sim.high_resolution && c.sim.echoes == 3);
        for (json, says) in [
            ("", "port is required"),
            (r#"{"port": "sim", "min_readings": 0}"#, "min_readings"),
            (r#"{"port": "sim", "silence_s": 0.1}"#, "silence_s"),
            (r#"{"port": "sim", "range_mm": [5, 1]}"#, "range_mm"),
            (r#"{"port": "sim", "sim": {"echoes": 4}}"#, "sim.echoes"),
            (
                r#"{"port": "sim", "baudrate": 9600}"#,
                "unknown field `baudrate`",
            ),
        ] {
            let e = Config::from_json(json).unwrap_err();
            assert!(e.contains(says), "{json}: {e}");
        }
    }
}
