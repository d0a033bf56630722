//! `planner run --status-lines`: the run's progress as one JSON line a second on stdout (and
//! at each leg), for a program that supervises the run: `planner yard join` reads them and
//! publishes the crawler's state.

use planner_exec::telemetry::{Level, MissionState, Telemetry, Tick};
use planner_sdk::ScanSample;
use planner_yard::crawler::RunProgress;
use std::io::Write;
use std::time::{Duration, Instant};

/// Faults kept (the last ones).
const FAULTS_KEPT: usize = 5;

/// The observer.
pub struct StatusLines {
    p: RunProgress,
    last: Option<Instant>,
}

impl StatusLines {
    /// Prints nothing until the first tick.
    pub fn new() -> StatusLines {
        StatusLines {
            p: RunProgress::default(),
            last: None,
        }
    }

    fn emit(&mut self, force: bool) {
        if !force
            && self
                .last
                .is_some_and(|t| t.elapsed() < Duration::from_secs(1))
        {
            return;
        }
        self.last = Some(Instant::now());
        let mut out = std::io::stdout().lock();
        // A reader gone (the supervisor ended) must not fail the run.
        let _ = serde_json::to_writer(&mut out, &self.p);
        let _ = out.write_all(b"\n");
        let _ = out.flush();
    }
}

impl Telemetry for StatusLines {
    fn name(&self) -> String {
        "status lines".into()
    }

    fn tick(&mut self, k: &Tick<'_>) {
        self.p.elapsed_s = k.t;
        self.p.leg = k.leg;
        self.emit(false);
    }

    fn gauge(&mut self, _t: f64, _id: &str, _at: (f64, f64), _thickness: f64) {
        self.p.gauges += 1;
    }

    fn scan(&mut self, _t: f64, _line: usize, _at: (f64, f64), s: &ScanSample) {
        self.p.samples += 1;
        if s.indication.is_some() {
            self.p.indications += 1;
        }
    }

    fn mission(&mut self, t: f64, s: &MissionState<'_>) {
        self.p.elapsed_s = t;
        self.p.legs = s.legs_total;
        if let Some(l) = s.leg {
            self.p.leg = l;
        }
        self.emit(true);
    }

    fn log(&mut self, _t: f64, level: Level, text: &str) {
        if level != Level::Info {
            self.p.faults.push(text.to_string());
            if self.p.faults.len() > FAULTS_KEPT {
                self.p.faults.remove(0);
            }
        }
    }

    fn close(&mut self) -> std::io::Result<()> {
        self.emit(true);
        Ok(())
    }
}
