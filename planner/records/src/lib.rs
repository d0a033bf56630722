//! The run folder, owned in one place: the name of every file a run leaves ([`RunFile`],
//! [`RunFolder`]), and the rows of its CSV files ([`rows`]) as serde types shared by the writer
//! (the executor, as the run goes) and the readers (`planner report`, the tests), so that each
//! file's columns are defined once, by its row type; and its JSON documents (`summary.json`,
//! `evaluation.json`, `report.json`) as typed, versioned shapes ([`summary`], [`evaluation`])
//! read back by one reader ([`document`]).

pub mod create;
pub mod csv_file;
pub mod document;
pub mod evaluation;
pub mod fixed;
pub mod journal;
pub mod revisions;
pub mod rows;
pub mod summary;
pub mod utc;

pub use create::{Created, Existing, FolderError, RunLock};
pub use csv_file::{CsvWriter, RecordError, read_rows, whole_rows};
pub use document::DocumentError;
pub use evaluation::{EVALUATION_FORMAT, EvaluationDoc, REPORT_FORMAT, ReportDoc};
pub use fixed::Fixed;
pub use summary::{SUMMARY_FORMAT, Summary};

use std::path::{Path, PathBuf};

/// The files of a run folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunFile {
    /// The mission as run, byte for byte.
    Mission,
    /// The plan, for machines.
    Plan,
    /// The plan's plate map.
    PlanMap,
    /// The Foxglove recording.
    Recording,
    /// One row per control tick.
    Track,
    /// One row per thickness gauge.
    Gauges,
    /// One row per line-scan sample.
    Scans,
    /// The run's log.
    Log,
    /// What the run did, for machines.
    Summary,
    /// The report for people.
    Report,
    /// The evaluation against the requirement.
    Evaluation,
    /// The sized indications.
    Indications,
    /// The gauges on the standard's grid.
    GaugeGrid,
    /// The report's figures, for machines.
    ReportJson,
    /// Held while a run writes the folder.
    Lock,
    /// The mission journal: a checksummed line per completed unit of work.
    Journal,
    /// The results in the field's open format (`.nde`: HDF5), for other NDE software.
    Nde,
}

impl RunFile {
    /// Every file, in the order a run writes them.
    pub const ALL: [RunFile; 17] = [
        RunFile::Mission,
        RunFile::Journal,
        RunFile::Recording,
        RunFile::Plan,
        RunFile::PlanMap,
        RunFile::Track,
        RunFile::Gauges,
        RunFile::Scans,
        RunFile::Log,
        RunFile::Summary,
        RunFile::Report,
        RunFile::Evaluation,
        RunFile::Indications,
        RunFile::GaugeGrid,
        RunFile::ReportJson,
        RunFile::Nde,
        RunFile::Lock,
    ];

    /// The documents a session writes as it ends (its summary, evaluation and report), as
    /// opposed to the records it writes as it goes.
    pub const DOCUMENTS: [RunFile; 7] = [
        RunFile::Summary,
        RunFile::Report,
        RunFile::Evaluation,
        RunFile::Indications,
        RunFile::GaugeGrid,
        RunFile::ReportJson,
        RunFile::Nde,
    ];

    /// Its file name.
    pub fn name(self) -> &'static str {
        match self {
            RunFile::Mission => "mission.yaml",
            RunFile::Plan => "plan.json",
            RunFile::PlanMap => "plan.svg",
            RunFile::Recording => "run.mcap",
            RunFile::Track => "track.csv",
            RunFile::Gauges => "gauges.csv",
            RunFile::Scans => "scans.csv",
            RunFile::Log => "log.txt",
            RunFile::Summary => "summary.json",
            RunFile::Report => "report.html",
            RunFile::Evaluation => "evaluation.json",
            RunFile::Indications => "indications.csv",
            RunFile::GaugeGrid => "gauges-grid.csv",
            RunFile::ReportJson => "report.json",
            RunFile::Lock => "run.lock",
            RunFile::Journal => "journal.log",
            RunFile::Nde => "results.nde",
        }
    }
}

impl std::fmt::Display for RunFile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A run's folder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunFolder {
    dir: PathBuf,
}

impl RunFolder {
    /// The run folder at `dir` (nothing is created).
    pub fn at(dir: impl Into<PathBuf>) -> RunFolder {
        RunFolder { dir: dir.into() }
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Where `file` is.
    pub fn path(&self, file: RunFile) -> PathBuf {
        self.dir.join(file.name())
    }

    /// Bytes free for this user on the folder's file system, if it says.
    pub fn free_bytes(&self) -> Option<u64> {
        let s = rustix::fs::statvfs(&self.dir).ok()?;
        Some(s.f_bavail.saturating_mul(s.f_frsize))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_file_has_its_own_name() {
        let mut names: Vec<&str> = RunFile::ALL.iter().map(|f| f.name()).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), RunFile::ALL.len());
        let run = RunFolder::at("runs/r1");
        assert_eq!(run.path(RunFile::Track), Path::new("runs/r1/track.csv"));
    }
}
