//! The NDE probe plugin trait: spot thickness gauges and line-scan samples.

use crate::error::PluginError;
use crate::math::Real;

/// One spot thickness reading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaugeReading {
    /// Measured thickness, m.
    pub thickness: Real,
    /// How many of the instrument's readings it stands for (a streaming gauge's median over
    /// the dwell); 1 for a probe that measures once.
    pub readings: u32,
    /// Largest less smallest of those readings, m (0 for one reading).
    pub spread: Real,
    /// Back-wall echoes the instrument counted (a multiple-echo gauge says), if it says.
    pub echoes: Option<u8>,
}

impl GaugeReading {
    /// One reading of `thickness`, m, with nothing more said about it.
    pub fn single(thickness: Real) -> GaugeReading {
        GaugeReading {
            thickness,
            readings: 1,
            spread: 0.0,
            echoes: None,
        }
    }
}

/// A reflector seen between the surface and the back wall.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Indication {
    /// Depth below the scanned surface, m.
    pub depth: Real,
    /// Amplitude relative to the reference back-wall echo, 0..1.
    pub amplitude: Real,
}

/// One line-scan sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanSample {
    /// Back-wall echo amplitude relative to reference, 0..1 (1 = full, 0 = complete loss).
    pub back_wall: Real,
    /// An indication, if any.
    pub indication: Option<Indication>,
    /// The plate's thickness from the back wall's echo time, m, when the instrument times it.
    pub thickness: Option<Real>,
    /// The probe had lost its coupling: the sample holds no data, the plate there was not
    /// inspected (not a loss of back wall to size).
    pub coupling_lost: bool,
}

impl ScanSample {
    /// A coupled sample: the back wall's amplitude and an indication, nothing timed.
    pub fn new(back_wall: Real, indication: Option<Indication>) -> ScanSample {
        ScanSample {
            back_wall,
            indication,
            thickness: None,
            coupling_lost: false,
        }
    }

    /// Whether the sample holds something to size: an echo, or a loss of the back wall of at
    /// least `complete_loss` (a fraction). What a run follows up is what its evaluation sizes.
    pub fn flagged(&self, complete_loss: Real) -> bool {
        !self.coupling_lost && flagged(self.indication.is_some(), self.back_wall, complete_loss)
    }
}

/// [`ScanSample::flagged`] for a sample held in another shape: `echo` when it has one.
pub fn flagged(echo: bool, back_wall: Real, complete_loss: Real) -> bool {
    echo || back_wall <= 1.0 - complete_loss
}

/// What a simulated instrument measures: the simulated plate under the probe, at mission time.
/// The engine hands one to a back end's own simulator (a wire-level stand-in for the
/// instrument), made from the same world as the `sim-ut` probe.
pub trait Specimen: Send {
    /// Mission time, s.
    fn time(&self) -> Real;
    /// What a thickness gauge measures under the probe now (a lamination's depth where one
    /// covers the beam), noise included.
    fn gauge(&mut self) -> GaugeReading;
    /// The line-scan sample under the probe now.
    fn sample(&mut self) -> ScanSample;
    /// The plate's thickness under the probe, m (what the back wall's echo time says).
    fn thickness(&self) -> Real;
}

/// An NDE probe back end.
pub trait Probe {
    /// The plugin's name.
    fn name(&self) -> &str;
    /// Whether it takes line-scan samples; a spot gauge does not, and a mission with line
    /// scans is refused before anything moves.
    fn scans(&self) -> bool {
        true
    }
    /// What the instrument says of itself (model, settings, its link's state), as labelled
    /// values for `planner probe check`.
    fn describe(&mut self) -> Vec<(String, String)> {
        Vec::new()
    }
    /// Gets ready before the run (power the pulser, open the instrument's link), as every back
    /// end is started in one place before anything moves.
    fn start(&mut self) -> Result<(), PluginError> {
        Ok(())
    }
    /// Stands down after the run, however it ended.
    fn stop(&mut self) -> Result<(), PluginError> {
        Ok(())
    }
    /// Starts recording a line scan.
    fn start_scan(&mut self) -> Result<(), PluginError> {
        Ok(())
    }
    /// Stops recording.
    fn stop_scan(&mut self) -> Result<(), PluginError> {
        Ok(())
    }
    /// Called at every control tick: an instrument that streams drains its link here and
    /// notices when it falls silent (a fault, which stops the run).
    fn poll(&mut self) -> Result<(), PluginError> {
        Ok(())
    }
    /// The crawler has stopped at a gauge and dwells: what the instrument measures from now
    /// until [`Probe::gauge`] is that gauge's.
    fn start_gauge(&mut self) -> Result<(), PluginError> {
        Ok(())
    }
    /// Takes one line-scan sample where the probe is now.
    fn sample(&mut self) -> Result<ScanSample, PluginError>;
    /// Takes one spot thickness reading where the probe is now (a streaming instrument: from
    /// what it measured since [`Probe::start_gauge`]). A dwell that gave no reading the run
    /// may claim is [`PluginError::Rejected`]: the gauge is recorded as not measured and the
    /// run goes on.
    fn gauge(&mut self) -> Result<GaugeReading, PluginError>;
}
