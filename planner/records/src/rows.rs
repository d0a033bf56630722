//! The rows of the run's CSV files. The field names are the columns, in order; numbers carry the
//! file's precision in their type; an empty cell is an absent value (`Option`). Ground-truth
//! columns are filled in simulation only.

use crate::Fixed;
use serde::{Deserialize, Serialize};

/// A row of `track.csv`: one control tick.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrackRow {
    /// Run time, s.
    pub time_s: Fixed<2>,
    /// Leg number.
    pub leg: usize,
    /// `scan`, `transit`, `follow-up`, …
    pub kind: String,
    /// The fused pose in the plate frame, mm and degrees.
    pub est_x_mm: Fixed<1>,
    /// See `est_x_mm`.
    pub est_y_mm: Fixed<1>,
    /// See `est_x_mm`.
    pub est_heading_deg: Fixed<3>,
    /// The fused distance to the followed edge, mm.
    pub est_edge_mm: Fixed<2>,
    /// The fused skew to it, degrees.
    pub est_skew_deg: Fixed<3>,
    /// The fused distance to the edge ahead, mm.
    pub est_ahead_mm: Fixed<1>,
    /// The localizer's distance to the followed edge this tick, mm.
    pub meas_edge_mm: Option<Fixed<2>>,
    /// Its skew, degrees.
    pub meas_skew_deg: Option<Fixed<3>>,
    /// Its distance to the edge ahead, mm.
    pub meas_ahead_mm: Option<Fixed<1>>,
    /// Why the localizer refused the frame.
    pub refused: Option<String>,
    /// Wheel commands, mm/s.
    pub cmd_left_mm_s: Fixed<1>,
    /// See `cmd_left_mm_s`.
    pub cmd_right_mm_s: Fixed<1>,
    /// The true pose, mm and degrees (simulation).
    pub true_x_mm: Option<Fixed<1>>,
    /// See `true_x_mm`.
    pub true_y_mm: Option<Fixed<1>>,
    /// See `true_x_mm`.
    pub true_heading_deg: Option<Fixed<3>>,
    /// The true distance to the followed edge, mm (simulation).
    pub true_edge_mm: Option<Fixed<2>>,
    /// The true skew, degrees (simulation).
    pub true_skew_deg: Option<Fixed<3>>,
    /// The footprint's true least clearance to the plate's edges, mm (simulation).
    pub true_clearance_mm: Option<Fixed<1>>,
}

/// A row of `gauges.csv`: one thickness gauge.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GaugeRow {
    /// Gauge label, `G1` ….
    pub id: String,
    /// Where the probe was, plate frame, mm.
    pub x_mm: Fixed<1>,
    /// See `x_mm`.
    pub y_mm: Fixed<1>,
    /// The reading, mm; empty when the dwell gave none the run may claim (`rejected` says why).
    pub thickness_mm: Option<Fixed<3>>,
    /// Run time, s.
    pub time_s: Fixed<2>,
    /// Leg number.
    pub leg: usize,
    /// Where the gauge was planned, mm.
    pub planned_x_mm: Fixed<1>,
    /// See `planned_x_mm`.
    pub planned_y_mm: Fixed<1>,
    /// Where the probe truly was, mm (simulation).
    pub true_x_mm: Option<Fixed<1>>,
    /// See `true_x_mm`.
    pub true_y_mm: Option<Fixed<1>>,
    /// How many of the instrument's readings the value stands for (its median over the dwell).
    #[serde(default)]
    pub readings: Option<u32>,
    /// Largest less smallest of those readings, mm.
    #[serde(default)]
    pub spread_mm: Option<Fixed<3>>,
    /// Back-wall echoes the instrument counted, when it says.
    #[serde(default)]
    pub echoes: Option<u8>,
    /// Why the dwell gave no reading the run may claim.
    #[serde(default)]
    pub rejected: Option<String>,
}

/// A row of `scans.csv`: one line-scan sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScanRow {
    /// Run time, s.
    pub time_s: Fixed<2>,
    /// Leg number.
    pub leg: usize,
    /// Scan line, from 1 (0: not on a line).
    pub line: usize,
    /// Where the probe was, plate frame, mm.
    pub x_mm: Fixed<1>,
    /// See `x_mm`.
    pub y_mm: Fixed<1>,
    /// Back-wall echo, percent of full.
    pub back_wall_percent: Fixed<1>,
    /// Depth of an indication, mm.
    pub indication_depth_mm: Option<Fixed<2>>,
    /// Its amplitude, percent.
    pub indication_amplitude_percent: Option<Fixed<1>>,
    /// Where the probe truly was, mm (simulation).
    pub true_x_mm: Option<Fixed<1>>,
    /// See `true_x_mm`.
    pub true_y_mm: Option<Fixed<1>>,
    /// The plate's thickness from the back wall's echo time, mm, when the instrument times it.
    #[serde(default)]
    pub thickness_mm: Option<Fixed<3>>,
    /// The probe had lost its coupling: no data here, the plate was not inspected.
    #[serde(default)]
    pub coupling_lost: bool,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{CsvWriter, read_rows};

    fn scratch(name: &str) -> std::path::PathBuf {
        std::env::temp_dir().join(format!("records-{}-{name}", std::process::id()))
    }

    #[test]
    fn the_headers_are_the_files_columns_as_they_always_were() {
        use crate::csv_file::columns;
        assert_eq!(
            columns::<TrackRow>().join(","),
            "time_s,leg,kind,est_x_mm,est_y_mm,est_heading_deg,est_edge_mm,est_skew_deg,est_ahead_mm,\
             meas_edge_mm,meas_skew_deg,meas_ahead_mm,refused,cmd_left_mm_s,cmd_right_mm_s,\
             true_x_mm,true_y_mm,true_heading_deg,true_edge_mm,true_skew_deg,true_clearance_mm"
        );
        assert_eq!(
            columns::<GaugeRow>().join(","),
            "id,x_mm,y_mm,thickness_mm,time_s,leg,planned_x_mm,planned_y_mm,true_x_mm,true_y_mm,\
             readings,spread_mm,echoes,rejected"
        );
        assert_eq!(
            columns::<ScanRow>().join(","),
            "time_s,leg,line,x_mm,y_mm,back_wall_percent,indication_depth_mm,\
             indication_amplitude_percent,true_x_mm,true_y_mm,thickness_mm,coupling_lost"
        );
    }

    /// A run folder written before scans.csv and gauges.csv had their instrument columns
    /// still reads: the columns it lacks are empty.
    #[test]
    fn rows_of_files_without_the_instrument_columns_read_as_empty() {
        let path = scratch("old-scans.csv");
        std::fs::write(
            &path,
            "time_s,leg,line,x_mm,y_mm,back_wall_percent,indication_depth_mm,indication_amplitude_percent,true_x_mm,true_y_mm\n\
             1.25,3,1,251.0,500.0,100.0,,,,\n",
        )
        .unwrap();
        let back: Vec<(u64, ScanRow)> = read_rows(&path).unwrap();
        assert_eq!(back[0].1.thickness_mm, None);
        assert!(!back[0].1.coupling_lost);
        let _ = std::fs::remove_file(&path);
    }

    #[test]
    fn rows_written_are_read_back_as_written() {
        let path = scratch("scans.csv");
        let rows = [
            ScanRow {
                time_s: Fixed::new(1.234),
                leg: 3,
                line: 1,
                x_mm: Fixed::new(250.04),
                y_mm: Fixed::new(500.0),
                back_wall_percent: Fixed::new(97.5),
                indication_depth_mm: Some(Fixed::new(6.1)),
                indication_amplitude_percent: Some(Fixed::new(40.0)),
                true_x_mm: None,
                true_y_mm: None,
                thickness_mm: Some(Fixed::new(12.0)),
                coupling_lost: false,
            },
            ScanRow {
                indication_depth_mm: None,
                indication_amplitude_percent: None,
                ..ScanRow {
                    time_s: Fixed::new(1.25),
                    leg: 3,
                    line: 1,
                    x_mm: Fixed::new(251.0),
                    y_mm: Fixed::new(500.0),
                    back_wall_percent: Fixed::new(100.0),
                    indication_depth_mm: None,
                    indication_amplitude_percent: None,
                    true_x_mm: Some(Fixed::new(251.2)),
                    true_y_mm: Some(Fixed::new(499.9)),
                    thickness_mm: None,
                    coupling_lost: true,
                }
            },
        ];
        let mut w = CsvWriter::<ScanRow>::create(&path).unwrap();
        for r in &rows {
            w.row(r).unwrap();
        }
        drop(w);
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(
            lines[1],
            "1.23,3,1,250.0,500.0,97.5,6.10,40.0,,,12.000,false"
        );
        assert_eq!(lines[2], "1.25,3,1,251.0,500.0,100.0,,,251.2,499.9,,true");
        let back: Vec<(u64, ScanRow)> = read_rows(&path).unwrap();
        assert_eq!(back.iter().map(|r| r.0).collect::<Vec<_>>(), [2, 3]);
        assert_eq!(back[1].1, rows[1]);
        assert_eq!(
            back[0].1.x_mm,
            Fixed::new(250.0),
            "read back as written, to 0.1 mm"
        );
        let _ = std::fs::remove_file(&path);
    }

    #[test]
    fn a_refusal_with_commas_and_quotes_stays_one_cell() {
        let path = scratch("track.csv");
        let reason = "no edge: 12 points, need 40 (\"min_edge_points\")";
        let row = TrackRow {
            time_s: Fixed::new(0.0),
            leg: 1,
            kind: "scan".into(),
            est_x_mm: Fixed::new(0.0),
            est_y_mm: Fixed::new(0.0),
            est_heading_deg: Fixed::new(0.0),
            est_edge_mm: Fixed::new(200.0),
            est_skew_deg: Fixed::new(0.0),
            est_ahead_mm: Fixed::new(1400.0),
            meas_edge_mm: None,
            meas_skew_deg: None,
            meas_ahead_mm: None,
            refused: Some(reason.into()),
            cmd_left_mm_s: Fixed::new(50.0),
            cmd_right_mm_s: Fixed::new(50.0),
            true_x_mm: None,
            true_y_mm: None,
            true_heading_deg: None,
            true_edge_mm: None,
            true_skew_deg: None,
            true_clearance_mm: None,
        };
        let mut w = CsvWriter::<TrackRow>::create(&path).unwrap();
        w.row(&row).unwrap();
        drop(w);
        let back: Vec<(u64, TrackRow)> = read_rows(&path).unwrap();
        assert_eq!(back[0].1.refused.as_deref(), Some(reason));
        let _ = std::fs::remove_file(&path);
    }

    #[test]
    fn a_damaged_row_is_named_by_file_line_and_column() {
        let path = scratch("gauges.csv");
        std::fs::write(
            &path,
            "id,x_mm,y_mm,thickness_mm,time_s,leg,planned_x_mm,planned_y_mm,true_x_mm,true_y_mm,readings,spread_mm,echoes,rejected\n\
             G1,1.0,2.0,12.0,3.0,1,1.0,2.0,,,1,0.0,,\n\
             G2,1.0,2.0,twelve,3.0,1,1.0,2.0,,,1,0.0,,\n",
        )
        .unwrap();
        let e = read_rows::<GaugeRow>(&path).unwrap_err().to_string();
        assert!(
            e.contains("gauges.csv:3:") && e.contains("column thickness_mm"),
            "{e}"
        );
        std::fs::write(&path, "id,x_mm\nG1,1.0,2.0\n").unwrap();
        let e = read_rows::<GaugeRow>(&path).unwrap_err().to_string();
        assert!(e.contains("gauges.csv:2:"), "{e}");
        let _ = std::fs::remove_file(&path);
    }
}
