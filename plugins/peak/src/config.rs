//! The `config:` map of `probe: {plugin: peak}`: where the instrument is, the set-up to send
//! it, how its A-scans are timed and gated, how long to wait for it, and the simulated
//! instrument's injectable faults.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The instrument's settings.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// `HOST:PORT` of the MicroPulse (its factory address is 10.1.1.2, port 1067), or `sim`: a
    /// simulated instrument on 127.0.0.1.
    pub address: String,
    /// A `.mps` settings file to send at start, one command per line (relative to the
    /// mission's folder); lines starting `;` or `#` and blank lines are skipped.
    #[serde(default)]
    pub settings_file: Option<String>,
    /// Set-up commands to send at start (after the file's), e.g. `"GATS 1 100 2000"`.
    #[serde(default)]
    pub settings: Vec<String>,
    /// The test fired for each sample (`CAL <test>`).
    #[serde(default = "one")]
    pub test: u16,
    /// The A-scan's digitisation rate, MHz (the instrument's `RST` setting).
    #[serde(default = "hundred")]
    pub digitisation_mhz: f64,
    /// Time of the A-scan's first point after the pulse, µs.
    #[serde(default)]
    pub ascan_start_us: f64,
    /// The amplitude of a full back-wall echo at the reference sensitivity, percent of the
    /// A-scan's full scale: what a back wall of 100 % reads.
    #[serde(default = "reference")]
    pub reference_percent: f64,
    /// Echoes nearer the surface than this are the front wall's, mm.
    #[serde(default = "dead_zone")]
    pub dead_zone_mm: f64,
    /// The back wall is sought this far either side of the plate's thickness, mm; echoes
    /// nearer it are taken for its ring-down, not for flaws (the back wall's dead zone).
    #[serde(default = "window")]
    pub back_wall_window_mm: f64,
    /// How long an answer may take, ms; longer is a fault.
    #[serde(default = "timeout")]
    pub timeout_ms: u64,
    /// A-scans a spot gauge takes (their median thickness).
    #[serde(default = "five")]
    pub gauge_shots: u32,
    /// The simulated instrument (`address: sim`).
    #[serde(default)]
    pub sim: SimInstrument,
}

/// The simulated MicroPulse: its A-scans, and what goes wrong with it.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct SimInstrument {
    /// Grain noise in the A-scans, percent of full scale (peak).
    #[serde(default)]
    pub noise_percent: Option<f64>,
    /// The coupling is lost between these mission times, s.
    #[serde(default)]
    pub coupling_lost_s: Option<[f64; 2]>,
    /// The connection drops from this mission time, s.
    #[serde(default)]
    pub disconnect_after_s: Option<f64>,
    /// From this mission time an A-scan is cut off half-way, s.
    #[serde(default)]
    pub short_message_at_s: Option<f64>,
    /// From this mission time a fire is answered with an error, s.
    #[serde(default)]
    pub error_at_s: Option<f64>,
    /// From this mission time a fire is answered with a byte that starts no message, s.
    #[serde(default)]
    pub garbage_at_s: Option<f64>,
    /// From this mission time the instrument answers nothing, s.
    #[serde(default)]
    pub silent_after_s: Option<f64>,
}

fn one() -> u16 {
    1
}
fn hundred() -> f64 {
    100.0
}
fn reference() -> f64 {
    80.0
}
fn dead_zone() -> f64 {
    3.0
}
fn window() -> f64 {
    3.0
}
fn timeout() -> u64 {
    500
}
fn five() -> u32 {
    5
}

impl Config {
    /// The settings in `json`, checked.
    pub fn from_json(json: &str) -> Result<Config, String> {
        if json.trim().is_empty() {
            return Err(
                "address is required: HOST:PORT of the MicroPulse (10.1.1.2:1067), or sim".into(),
            );
        }
        let c: Config = serde_json::from_str(json).map_err(|e| e.to_string())?;
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if c.address != "sim" && !c.address.contains(':') {
            return Err(format!(
                "address {:?}: give HOST:PORT (the MicroPulse listens on 1067)",
                c.address
            ));
        }
        if !positive(c.digitisation_mhz) {
            return Err(format!(
                "digitisation_mhz must be above 0, not {}",
                c.digitisation_mhz
            ));
        }
        if !(positive(c.reference_percent) && c.reference_percent <= 100.0) {
            return Err(format!(
                "reference_percent must be in (0, 100], not {}",
                c.reference_percent
            ));
        }
        if !(c.dead_zone_mm.is_finite() && c.dead_zone_mm >= 0.0 && positive(c.back_wall_window_mm))
        {
            return Err("dead_zone_mm must be 0 or more and back_wall_window_mm above 0".into());
        }
        if c.timeout_ms == 0 || c.gauge_shots == 0 || c.test > 0x07FF {
            return Err("timeout_ms and gauge_shots must be at least 1, test at most 2047".into());
        }
        if let Some(s) = c.settings.iter().find(|s| s.contains(['\r', '\n'])) {
            return Err(format!(
                "setting {s:?}: one command per entry, without line ends"
            ));
        }
        Ok(c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_and_bad_settings_are_named() {
        let c = Config::from_json(r#"{"address": "10.1.1.2:1067"}"#).unwrap();
        assert_eq!((c.test, c.digitisation_mhz, c.timeout_ms), (1, 100.0, 500));
        for (json, says) in [
            ("", "address is required"),
            (r#"{"address": "10.1.1.2"}"#, "HOST:PORT"),
            (
                r#"{"address": "sim", "digitisation_mhz": 0}"#,
                "digitisation_mhz",
            ),
            (
                r#"{"address": "sim", "reference_percent": 120}"#,
                "reference_percent",
            ),
            (
                r#"{"address": "sim", "settings": ["DOF 1\r\nRST"]}"#,
                "one command per entry",
            ),
            (r#"{"address": "sim", "gain": 3}"#, "unknown field `gain`"),
        ] {
            let e = Config::from_json(json).unwrap_err();
            assert!(e.contains(says), "{json}: {e}");
        }
    }
}
