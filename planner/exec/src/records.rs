//! The run's records, written as the run goes (each row flushed), so an abort or a crash loses
//! nothing: `track.csv` (per tick), `gauges.csv`, `scans.csv` and `log.txt`, in the run folder
//! and with the row types `planner-records` owns. The scan and gauge rows are also kept, so that
//! the run is evaluated from what it holds rather than from reading its files back. The
//! journal (`journal.log`) records each completed unit of work once the rows it counts are on
//! the disk.

use super::telemetry::{Level, Telemetry, Tick};
use planner_records::Fixed;
use planner_records::journal::{self, Event, Journal, RowCounts};
use planner_records::rows::{GaugeRow, ScanRow, TrackRow};
use planner_records::{CsvWriter, Existing, FolderError, RecordError, RunFile, RunFolder, RunLock};
use planner_sdk::math::Real;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

/// The tick as a `track.csv` row: millimetres and degrees, truth where there is some.
pub fn track_row(k: &Tick<'_>) -> TrackRow {
    fn mm<const D: usize>(v: Real) -> Fixed<D> {
        Fixed::new(v * 1e3)
    }
    fn deg<const D: usize>(v: Real) -> Fixed<D> {
        Fixed::new(v.to_degrees())
    }
    TrackRow {
        time_s: Fixed::new(k.t),
        leg: k.leg,
        kind: k.kind.into(),
        est_x_mm: mm(k.pose.x),
        est_y_mm: mm(k.pose.y),
        est_heading_deg: deg(k.pose.heading),
        est_edge_mm: mm(k.state.0),
        est_skew_deg: deg(k.state.1),
        est_ahead_mm: mm(k.state.2),
        meas_edge_mm: k.measurement.map(|e| mm(e.parallel_distance)),
        meas_skew_deg: k.measurement.map(|e| deg(e.skew)),
        meas_ahead_mm: k.measurement.and_then(|e| e.perpendicular_distance).map(mm),
        refused: k.refused.map(String::from),
        cmd_left_mm_s: mm(k.cmd.0),
        cmd_right_mm_s: mm(k.cmd.1),
        true_x_mm: k.truth.map(|t| mm(t.pose.x)),
        true_y_mm: k.truth.map(|t| mm(t.pose.y)),
        true_heading_deg: k.truth.map(|t| deg(t.pose.heading)),
        true_edge_mm: k.truth.map(|t| mm(t.edge.0)),
        true_skew_deg: k.truth.map(|t| deg(t.edge.1)),
        true_clearance_mm: k.truth.map(|t| mm(t.clearance)),
    }
}

/// The open record files of a run.
pub struct Recorder {
    /// The run's observers (the Foxglove recording, the ROS 2 bridge), told of every tick.
    observers: Vec<Box<dyn Telemetry>>,
    folder: RunFolder,
    track: CsvWriter<TrackRow>,
    gauges: CsvWriter<GaugeRow>,
    scans: CsvWriter<ScanRow>,
    log: BufWriter<File>,
    journal: Journal,
    kept_scans: Vec<ScanRow>,
    kept_gauges: Vec<GaugeRow>,
    /// The run's hold on its folder, released when the recorder is dropped.
    _lock: RunLock,
}

/// A record error as an I/O error that still names its file.
fn io(e: RecordError) -> std::io::Error {
    match e {
        RecordError::Io { path, source } => {
            std::io::Error::new(source.kind(), format!("{}: {source}", path.display()))
        }
        other => std::io::Error::other(other.to_string()),
    }
}

/// A record file that cannot be made or gone on with, as the folder's error naming it.
fn unopened(e: RecordError) -> FolderError {
    match e {
        RecordError::Io { path, source } => FolderError::Io { path, source },
        RecordError::Row {
            path,
            line,
            message,
        } => FolderError::Io {
            path,
            source: std::io::Error::other(format!("line {line}: {message}")),
        },
    }
}

/// The journal, likewise.
fn unopened_journal(e: journal::JournalError) -> FolderError {
    match e {
        journal::JournalError::Io { path, source } => FolderError::Io { path, source },
        journal::JournalError::Damaged {
            path,
            line,
            message,
        } => FolderError::Io {
            path,
            source: std::io::Error::other(format!("line {line}: {message}")),
        },
    }
}

impl Recorder {
    /// Makes a new run folder at `dir` (an existing one is refused) and its record files.
    pub fn create(dir: &Path) -> Result<Recorder, FolderError> {
        Recorder::new(RunFolder::create(dir, Existing::Refuse)?.lock)
    }

    /// The record files of the run folder `lock` holds, made new.
    pub fn new(lock: RunLock) -> Result<Recorder, FolderError> {
        let folder = lock.folder().clone();
        let log_path = folder.path(RunFile::Log);
        let log = File::create(&log_path).map_err(|source| FolderError::Io {
            path: log_path,
            source,
        })?;
        let journal_path = folder.path(RunFile::Journal);
        let journal = Journal::create(&journal_path).map_err(unopened_journal)?;
        Ok(Recorder {
            journal,
            observers: Vec::new(),
            track: CsvWriter::create(&folder.path(RunFile::Track)).map_err(unopened)?,
            gauges: CsvWriter::create(&folder.path(RunFile::Gauges)).map_err(unopened)?,
            scans: CsvWriter::create(&folder.path(RunFile::Scans)).map_err(unopened)?,
            log: BufWriter::new(log),
            folder,
            kept_scans: Vec::new(),
            kept_gauges: Vec::new(),
            _lock: lock,
        })
    }

    /// The record files of the run folder `lock` holds, gone on with for a resumption after
    /// the journal entries `read` found: rows and journal lines torn by the interruption are
    /// cut off (they were never records), the rest kept as they are and appended to. Returns
    /// the recorder and the bytes cut.
    pub fn resume(lock: RunLock, read: &journal::Read) -> Result<(Recorder, u64), FolderError> {
        let folder = lock.folder().clone();
        let log_path = folder.path(RunFile::Log);
        let log = std::fs::OpenOptions::new()
            .append(true)
            .open(&log_path)
            .map_err(|source| FolderError::Io {
                path: log_path,
                source,
            })?;
        let journal_path = folder.path(RunFile::Journal);
        let journal = Journal::resume(&journal_path, read).map_err(unopened_journal)?;
        let (track, a) = CsvWriter::append(&folder.path(RunFile::Track)).map_err(unopened)?;
        let (gauges, b) = CsvWriter::append(&folder.path(RunFile::Gauges)).map_err(unopened)?;
        let (scans, c) = CsvWriter::append(&folder.path(RunFile::Scans)).map_err(unopened)?;
        Ok((
            Recorder {
                journal,
                observers: Vec::new(),
                track,
                gauges,
                scans,
                log: BufWriter::new(log),
                folder,
                kept_scans: Vec::new(),
                kept_gauges: Vec::new(),
                _lock: lock,
            },
            a + b + c + read.torn_bytes as u64,
        ))
    }

    /// The run folder.
    pub fn dir(&self) -> &Path {
        self.folder.dir()
    }

    /// The run folder, to name its files.
    pub fn folder(&self) -> &RunFolder {
        &self.folder
    }

    /// A control tick: its `track.csv` row, then every observer told of it (of the estimate
    /// first, on a leg that localizes).
    pub fn tick(&mut self, k: &Tick<'_>) -> std::io::Result<()> {
        self.track.row(&track_row(k)).map_err(io)?;
        self.notify(|o| {
            if k.localizing {
                o.estimate(k.t, k.leg, k.measurement, k.refused);
            }
            o.tick(k);
        });
        Ok(())
    }

    /// A `gauges.csv` row, kept for the evaluation.
    pub fn gauge(&mut self, row: GaugeRow) -> std::io::Result<()> {
        self.gauges.row(&row).map_err(io)?;
        self.kept_gauges.push(row);
        Ok(())
    }

    /// A `scans.csv` row, kept for the evaluation.
    pub fn scan(&mut self, row: ScanRow) -> std::io::Result<()> {
        self.scans.row(&row).map_err(io)?;
        self.kept_scans.push(row);
        Ok(())
    }

    /// Rows in the record files so far.
    pub fn rows(&self) -> RowCounts {
        RowCounts {
            track: self.track.rows(),
            scans: self.scans.rows(),
            gauges: self.gauges.rows(),
        }
    }

    /// A journal entry, appended once every row and log line written before it is on the
    /// disk, and on the disk itself before this returns.
    pub fn journal(&mut self, event: Event) -> std::io::Result<()> {
        self.log.flush()?;
        self.log.get_ref().sync_data().map_err(|e| {
            std::io::Error::new(
                e.kind(),
                format!("{}: {e}", self.folder.path(RunFile::Log).display()),
            )
        })?;
        for sync in [self.track.sync(), self.scans.sync(), self.gauges.sync()] {
            sync.map_err(io)?;
        }
        Ok(self.journal.append(event)?)
    }

    /// The scan rows written so far.
    pub fn scans(&self) -> &[ScanRow] {
        &self.kept_scans
    }

    /// The gauge rows written so far.
    pub fn gauges(&self) -> &[GaugeRow] {
        &self.kept_gauges
    }

    /// A `log.txt` line at `level`, stamped with the run time, and told to the observers.
    pub fn log(&mut self, time_s: f64, level: Level, line: &str) -> std::io::Result<()> {
        self.notify(|o| o.log(time_s, level, line));
        writeln!(self.log, "[{time_s:9.2} s] {line}")?;
        self.log.flush()
    }

    /// Adds an observer of the run.
    pub fn observe(&mut self, o: Box<dyn Telemetry>) {
        self.observers.push(o);
    }

    /// Whether anyone watches (so that the loop skips preparing what nobody reads).
    pub fn observed(&self) -> bool {
        !self.observers.is_empty()
    }

    /// Whether some observer wants the next frame whole (each is asked, every frame).
    pub fn wants_frame(&mut self) -> bool {
        self.observers
            .iter_mut()
            .fold(false, |any, o| o.wants_frame() | any)
    }

    /// Tells every observer.
    pub fn notify(&mut self, mut f: impl FnMut(&mut dyn Telemetry)) {
        for o in &mut self.observers {
            f(o.as_mut());
        }
    }

    /// Closes every observer (all of them, even after one fails), first logging, at run time
    /// `time_s`, each one that dropped samples; the first failure is returned with the
    /// observer's name.
    pub fn close_observers(&mut self, time_s: f64) -> Result<(), (String, std::io::Error)> {
        let drops: Vec<String> = self
            .observers
            .iter()
            .filter(|o| o.dropped() > 0)
            .map(|o| {
                format!(
                    "{}: {} sample(s) dropped because their readers could not keep up",
                    o.name(),
                    o.dropped()
                )
            })
            .collect();
        for line in drops {
            self.log(time_s, Level::Warning, &line)
                .map_err(|e| (RunFile::Log.name().to_string(), e))?;
        }
        let mut first = None;
        for mut o in self.observers.drain(..) {
            if let Err(e) = o.close() {
                first.get_or_insert((o.name(), e));
            }
        }
        first.map_or(Ok(()), Err)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::telemetry::Tick;
    use std::cell::RefCell;
    use std::rc::Rc;

    /// An observer that lost `dropped` samples and keeps the log lines it is told.
    struct Lossy {
        dropped: u64,
        heard: Rc<RefCell<Vec<String>>>,
    }

    impl Telemetry for Lossy {
        fn name(&self) -> String {
            "lossy link".into()
        }
        fn tick(&mut self, _k: &Tick<'_>) {}
        fn log(&mut self, _t: f64, _level: Level, text: &str) {
            self.heard.borrow_mut().push(text.into());
        }
        fn dropped(&self) -> u64 {
            self.dropped
        }
        fn close(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn an_observer_that_dropped_samples_is_named_in_the_log_when_the_run_ends() {
        let dir = std::env::temp_dir().join(format!("records-drops-{}", std::process::id()));
        let heard = Rc::new(RefCell::new(Vec::new()));
        let mut rec = Recorder::create(&dir).unwrap();
        for dropped in [0, 3] {
            rec.observe(Box::new(Lossy {
                dropped,
                heard: heard.clone(),
            }));
        }
        rec.close_observers(12.5).unwrap();
        drop(rec);
        let log = std::fs::read_to_string(dir.join("log.txt")).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        let line = "lossy link: 3 sample(s) dropped because their readers could not keep up";
        assert_eq!(log, format!("[    12.50 s] {line}\n"));
        // Every observer is told, before any is closed: one line, heard twice.
        assert_eq!(*heard.borrow(), vec![line.to_string(), line.to_string()]);
    }
}
