//! A run's records as the results see them: the rows of `scans.csv` as samples and of
//! `gauges.csv` as readings, from the rows a run holds in memory or read back from its folder
//! (every error naming the file and line).

use super::Reading;
use super::indications::Sample;
use planner_records::rows::{GaugeRow, ScanRow};
pub use planner_records::{RecordError, RunFile, RunFolder};

/// A scan row as a sample, in metres and fractions; `line` and `path` name it in an error.
pub fn sample(r: &ScanRow, path: &std::path::Path, line: u64) -> Result<Sample, RecordError> {
    let echo = match (r.indication_depth_mm, r.indication_amplitude_percent) {
        (Some(d), Some(a)) => Some((d.get() / 1e3, a.get() / 100.0)),
        (None, None) => None,
        _ => {
            return Err(RecordError::Row {
                path: path.to_path_buf(),
                line,
                message: "an indication needs both its depth and its amplitude".into(),
            });
        }
    };
    Ok(Sample {
        x: r.x_mm.get() / 1e3,
        y: r.y_mm.get() / 1e3,
        back_wall: r.back_wall_percent.get() / 100.0,
        echo,
        leg: r.leg,
        line: r.line,
        truth: r
            .true_x_mm
            .zip(r.true_y_mm)
            .map(|(x, y)| (x.get() / 1e3, y.get() / 1e3)),
    })
}

/// A gauge row as a reading, in metres; none when the dwell gave no reading.
pub fn reading(r: &GaugeRow) -> Option<Reading> {
    Some(Reading {
        id: r.id.clone(),
        x: r.x_mm.get() / 1e3,
        y: r.y_mm.get() / 1e3,
        thickness: r.thickness_mm?.get() / 1e3,
    })
}

/// The samples of a run's `scans.csv` rows, held by the run or read back from its folder.
pub fn samples_of(rows: &[ScanRow], folder: &RunFolder) -> Result<Vec<Sample>, RecordError> {
    let path = folder.path(RunFile::Scans);
    // Rows follow the header, from line 2. A sample taken with the coupling lost holds no
    // data: the plate there was not inspected, so it neither covers nor sizes anything.
    rows.iter()
        .enumerate()
        .filter(|(_, r)| !r.coupling_lost)
        .map(|(i, r)| sample(r, &path, i as u64 + 2))
        .collect()
}
