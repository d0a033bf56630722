//! A run's results as an `.nde` file, Evident's open result format (MIT-licensed
//! specification, 4.3.0): HDF5 holding `/Properties` and `/Public/Setup` as JSON that follow
//! the format's schemas ([`setup`]), and C-scan datasets on a General Mapping grid at the
//! probe's sample spacing ([`grid`]): for the line scans the flaw gate's amplitude and time,
//! the back wall's amplitude and time (the thickness) and a status (1: data; 8: the probe
//! was decoupled, no data); for the spot gauges their thickness as a time and a status. The
//! values come from the run folder's records as the evaluation reads them (a resumed run's
//! superseded pass left out), so the file agrees with `scans.csv` and `gauges.csv`.

pub mod grid;
pub mod setup;

use grid::Grid;
use planner_plan::plan::Plan;
use planner_records::journal::current_rows;
use planner_records::rows::{GaugeRow, ScanRow};
use planner_records::{RecordError, RunFile, RunFolder};
use thiserror::Error;

/// A cell's status: it holds data.
pub const HAS_DATA: u8 = 1;
/// A cell's status: the probe was decoupled there (no data); this project's bit, beside the
/// format's 1 (data), 2 (saturated) and 4 (no synchro).
pub const DECOUPLED: u8 = 8;

/// Why the file could not be written.
#[derive(Debug, Error)]
pub enum NdeError {
    /// The records could not be read.
    #[error(transparent)]
    Records(#[from] RecordError),
    /// The HDF5 writer refused.
    #[error("cannot build the .nde file: {0}")]
    Hdf5(String),
    /// The file could not be written.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

/// What was written.
#[derive(Debug, Clone, PartialEq)]
pub struct Written {
    /// The file.
    pub path: std::path::PathBuf,
    /// Its size, bytes.
    pub bytes: u64,
    /// The grid.
    pub grid: Grid,
    /// Line-scan samples painted, and cells they filled.
    pub samples: (usize, usize),
    /// Gauges painted.
    pub gauges: usize,
}

/// The line-scan C-scans: per cell, the values of the sample it keeps.
#[derive(Debug, Clone, PartialEq)]
pub struct Scans {
    /// Flaw gate amplitude, fraction of the reference.
    pub echo_peak: Vec<f32>,
    /// Flaw gate time, s.
    pub echo_time: Vec<f32>,
    /// Back-wall amplitude, fraction of the reference.
    pub back_wall_peak: Vec<f32>,
    /// Back-wall time, s.
    pub back_wall_time: Vec<f32>,
    /// Status bits.
    pub status: Vec<u8>,
    /// Samples painted.
    pub samples: usize,
}

/// Which of two samples in one cell the cell keeps: data over none, then the stronger echo,
/// then the weaker back wall.
fn rank(r: &ScanRow) -> (bool, f64, f64) {
    (
        !r.coupling_lost,
        r.indication_amplitude_percent.map_or(-1.0, |a| a.get()),
        -r.back_wall_percent.get(),
    )
}

/// The line scans' C-scans on `g`; `velocity` turns depths into sound paths.
pub fn scans(rows: &[ScanRow], g: &Grid, velocity: f64) -> Scans {
    let n = g.len();
    let mut kept: Vec<Option<&ScanRow>> = vec![None; n];
    let mut samples = 0;
    for r in rows {
        let Some(c) = g.cell(r.x_mm.get() / 1e3, r.y_mm.get() / 1e3) else {
            continue;
        };
        samples += 1;
        if kept[c].is_none_or(|k| rank(r) > rank(k)) {
            kept[c] = Some(r);
        }
    }
    let time = |mm: f64| (2.0 * mm / 1e3 / velocity) as f32;
    let mut s = Scans {
        echo_peak: vec![0.0; n],
        echo_time: vec![0.0; n],
        back_wall_peak: vec![0.0; n],
        back_wall_time: vec![0.0; n],
        status: vec![0; n],
        samples,
    };
    for (c, r) in kept.iter().enumerate() {
        let Some(r) = r else { continue };
        if r.coupling_lost {
            s.status[c] = DECOUPLED;
            continue;
        }
        s.status[c] = HAS_DATA;
        s.echo_peak[c] = r
            .indication_amplitude_percent
            .map_or(0.0, |a| (a.get() / 100.0) as f32);
        s.echo_time[c] = r.indication_depth_mm.map_or(0.0, |d| time(d.get()));
        s.back_wall_peak[c] = (r.back_wall_percent.get() / 100.0) as f32;
        s.back_wall_time[c] = r.thickness_mm.map_or(0.0, |t| time(t.get()));
    }
    s
}

/// The gauges' thickness as a time (s) and their status on `g`.
pub fn gauges(rows: &[GaugeRow], g: &Grid, velocity: f64) -> (Vec<f32>, Vec<u8>, usize) {
    let mut time = vec![0.0f32; g.len()];
    let mut status = vec![0u8; g.len()];
    let mut n = 0;
    for r in rows {
        let (Some(c), Some(t)) = (
            g.cell(r.x_mm.get() / 1e3, r.y_mm.get() / 1e3),
            r.thickness_mm,
        ) else {
            continue;
        };
        time[c] = (2.0 * t.get() / 1e3 / velocity) as f32;
        status[c] = HAS_DATA;
        n += 1;
    }
    (time, status, n)
}

/// The grid of `plan`'s plate at its sample spacing.
pub fn grid_of(plan: &Plan) -> Grid {
    let m = &plan.mission;
    Grid::new(m.plate.length, m.plate.width, m.control.sample_spacing())
}

/// The file's bytes for `plan` and its records; `created_utc` is ISO 8601.
pub fn build(
    plan: &Plan,
    scan_rows: &[ScanRow],
    gauge_rows: &[GaugeRow],
    created_utc: &str,
) -> Result<(Vec<u8>, Written), NdeError> {
    use hdf5_pure::FileBuilder;
    let g = grid_of(plan);
    let v = plan.mission.plate.material.longitudinal_velocity();
    let s = scans(scan_rows, &g, v);
    let (gt, gs, n_gauges) = gauges(gauge_rows, &g, v);
    let shape = [g.nu as u64, g.nv as u64];
    // Chunks of 64 × 64 cells: a plate is mostly cells no line crossed, which deflate
    // to almost nothing.
    let chunk = [64.min(g.nu) as u64, 64.min(g.nv) as u64];
    let mut f = FileBuilder::new();
    let properties = setup::properties(created_utc).to_string();
    f.create_dataset("Properties")
        .with_vlen_strings(&[properties.as_str()]);
    let mut public = f.create_group("Public");
    let setup_json = setup::setup(plan, &g).to_string();
    public
        .create_dataset("Setup")
        .with_vlen_strings(&[setup_json.as_str()]);
    let mut groups = public.create_group("Groups");
    let mut scan_group = groups.create_group(&setup::SCAN_GROUP.to_string());
    let mut scan_sets = scan_group.create_group("Datasets");
    for (id, data) in [
        (setup::ECHO_PEAK, &s.echo_peak),
        (setup::ECHO_TIME, &s.echo_time),
        (setup::BACK_WALL_PEAK, &s.back_wall_peak),
        (setup::BACK_WALL_TIME, &s.back_wall_time),
    ] {
        scan_sets
            .create_dataset(&setup::name_of(setup::SCAN_GROUP, id))
            .with_f32_data(data)
            .with_shape(&shape)
            .with_chunks(&chunk)
            .with_deflate(6);
    }
    scan_sets
        .create_dataset(&setup::name_of(setup::SCAN_GROUP, setup::SCAN_STATUS))
        .with_u8_data(&s.status)
        .with_shape(&shape)
        .with_chunks(&chunk)
        .with_deflate(6);
    scan_group.add_group(scan_sets.finish());
    groups.add_group(scan_group.finish());
    let mut gauge_group = groups.create_group(&setup::GAUGE_GROUP.to_string());
    let mut gauge_sets = gauge_group.create_group("Datasets");
    gauge_sets
        .create_dataset(&setup::name_of(setup::GAUGE_GROUP, setup::GAUGE_TIME))
        .with_f32_data(&gt)
        .with_shape(&shape)
        .with_chunks(&chunk)
        .with_deflate(6);
    gauge_sets
        .create_dataset(&setup::name_of(setup::GAUGE_GROUP, setup::GAUGE_STATUS))
        .with_u8_data(&gs)
        .with_shape(&shape)
        .with_chunks(&chunk)
        .with_deflate(6);
    gauge_group.add_group(gauge_sets.finish());
    groups.add_group(gauge_group.finish());
    public.add_group(groups.finish());
    f.add_group(public.finish());
    let bytes = f.finish().map_err(|e| NdeError::Hdf5(e.to_string()))?;
    let filled = s.status.iter().filter(|b| **b != 0).count();
    let written = Written {
        path: std::path::PathBuf::new(),
        bytes: bytes.len() as u64,
        grid: g,
        samples: (s.samples, filled),
        gauges: n_gauges,
    };
    Ok((bytes, written))
}

/// Writes the run folder's `results.nde` from its records (replacing a previous one whole:
/// it is a document made from the records, as the report is).
pub fn write_run(plan: &Plan, folder: &RunFolder, created_utc: &str) -> Result<Written, NdeError> {
    let scans: Vec<ScanRow> = current_rows::<ScanRow>(folder, RunFile::Scans)?
        .into_iter()
        .map(|(_, r)| r)
        .collect();
    let gauges: Vec<GaugeRow> = current_rows::<GaugeRow>(folder, RunFile::Gauges)?
        .into_iter()
        .map(|(_, r)| r)
        .collect();
    let (bytes, mut w) = build(plan, &scans, &gauges, created_utc)?;
    let path = folder.path(RunFile::Nde);
    planner_records::document::write_whole(&path, &bytes).map_err(|source| NdeError::Io {
        path: path.clone(),
        source,
    })?;
    w.path = path;
    Ok(w)
}

#[cfg(test)]
mod tests {
    use super::*;
    use planner_records::Fixed;

    fn row(x: f64, back_wall: f64, echo: Option<(f64, f64)>, lost: bool) -> ScanRow {
        ScanRow {
            time_s: Fixed::new(1.0),
            leg: 1,
            line: 1,
            x_mm: Fixed::new(x),
            y_mm: Fixed::new(8.0),
            back_wall_percent: Fixed::new(back_wall),
            indication_depth_mm: echo.map(|e| Fixed::new(e.0)),
            indication_amplitude_percent: echo.map(|e| Fixed::new(e.1)),
            true_x_mm: None,
            true_y_mm: None,
            thickness_mm: (!lost).then(|| Fixed::new(12.0)),
            coupling_lost: lost,
        }
    }

    /// A cell keeps the sample with data, then the strongest echo, then the weaker back wall.
    #[test]
    fn a_cell_keeps_its_worst_sample_and_a_decoupled_one_only_alone() {
        let g = Grid::new(0.1, 0.02, 0.004);
        let rows = [
            row(40.0, 100.0, None, false),
            row(40.5, 60.0, Some((6.0, 40.0)), false),
            row(39.5, 50.0, Some((5.0, 30.0)), false),
            row(20.0, 0.0, None, true),
            row(60.0, 90.0, None, false),
            row(59.9, 0.0, None, true),
        ];
        let s = scans(&rows, &g, 5920.0);
        let c = g.cell(0.040, 0.008).unwrap();
        assert_eq!(s.status[c], HAS_DATA);
        assert!((s.echo_peak[c] - 0.4).abs() < 1e-7 && (s.back_wall_peak[c] - 0.6).abs() < 1e-7);
        assert!((f64::from(s.echo_time[c]) - 2.0 * 0.006 / 5920.0).abs() < 1e-12);
        assert!((f64::from(s.back_wall_time[c]) - 2.0 * 0.012 / 5920.0).abs() < 1e-12);
        let c = g.cell(0.020, 0.008).unwrap();
        assert_eq!((s.status[c], s.back_wall_peak[c]), (DECOUPLED, 0.0));
        assert_eq!(s.status[g.cell(0.060, 0.008).unwrap()], HAS_DATA);
        assert_eq!(s.samples, 6);
        assert_eq!(s.status.iter().filter(|b| **b != 0).count(), 3);
    }
}
