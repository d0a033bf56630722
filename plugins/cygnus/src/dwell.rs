//! A gauge stop's readings made into one reading: the median of the valid readings during the
//! dwell, with their count, spread and echo count, or the reason none can be claimed (too few
//! valid readings, readings that scatter beyond the limit).

use planner_sdk::GaugeReading;

/// What a dwell must hold to give a reading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rules {
    /// Valid readings needed.
    pub min_readings: usize,
    /// Largest spread (largest less smallest) allowed, m.
    pub max_spread: f64,
}

/// The readings of one dwell.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct Dwell {
    /// Valid readings: thickness, m, and echoes found.
    pub valid: Vec<(f64, u8)>,
    /// Packets saying there was no reading.
    pub no_readings: usize,
    /// Readings refused as out of range, mm as scaled.
    pub out_of_range: Vec<f64>,
}

impl Dwell {
    /// The dwell's reading, or why there is none.
    pub fn reading(&self, rules: Rules) -> Result<GaugeReading, String> {
        let n = self.valid.len();
        let others = || {
            let mut s = Vec::new();
            if self.no_readings > 0 {
                s.push(format!("{} without a reading", self.no_readings));
            }
            if !self.out_of_range.is_empty() {
                s.push(format!(
                    "{} out of range ({})",
                    self.out_of_range.len(),
                    self.out_of_range
                        .iter()
                        .take(3)
                        .map(|v| format!("{v:.2} mm"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
            }
            if s.is_empty() {
                String::new()
            } else {
                format!("; {}", s.join(", "))
            }
        };
        if n < rules.min_readings.max(1) {
            return Err(format!(
                "{n} valid readings in the dwell, at least {} needed{}",
                rules.min_readings.max(1),
                others()
            ));
        }
        let mut v: Vec<f64> = self.valid.iter().map(|r| r.0).collect();
        v.sort_by(f64::total_cmp);
        let spread = v[n - 1] - v[0];
        if spread > rules.max_spread + 1e-12 {
            return Err(format!(
                "the dwell's {n} readings scatter over {:.2} mm ({:.2} to {:.2} mm), more than {:.2} mm",
                spread * 1e3,
                v[0] * 1e3,
                v[n - 1] * 1e3,
                rules.max_spread * 1e3
            ));
        }
        let median = if n % 2 == 1 {
            v[n / 2]
        } else {
            0.5 * (v[n / 2 - 1] + v[n / 2])
        };
        // The echo count most readings had (the larger on a tie: more echoes, surer).
        let mut counts = [0usize; 4];
        for (_, e) in &self.valid {
            counts[usize::from((*e).min(3))] += 1;
        }
        let echoes = (0..4u8)
            .max_by_key(|e| counts[usize::from(*e)])
            .expect("four counts");
        Ok(GaugeReading {
            thickness: median,
            readings: n as u32,
            spread,
            echoes: Some(echoes),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const RULES: Rules = Rules {
        min_readings: 3,
        max_spread: 0.000_3,
    };

    fn dwell(mm: &[f64]) -> Dwell {
        Dwell {
            valid: mm.iter().map(|v| (v / 1e3, 3)).collect(),
            ..Dwell::default()
        }
    }

    #[test]
    fn the_reading_is_the_median_with_its_count_and_spread() {
        let r = dwell(&[12.05, 12.00, 12.10, 12.05, 12.00])
            .reading(RULES)
            .unwrap();
        assert!((r.thickness - 0.012_05).abs() < 1e-12);
        assert_eq!(r.readings, 5);
        assert!((r.spread - 0.000_1).abs() < 1e-12);
        assert_eq!(r.echoes, Some(3));
        let r = dwell(&[12.0, 12.1, 12.2, 12.1]).reading(RULES).unwrap();
        assert!((r.thickness - 0.012_1).abs() < 1e-12);
    }

    #[test]
    fn too_few_valid_readings_are_refused_with_what_came_instead() {
        let mut d = dwell(&[12.0, 12.0]);
        d.no_readings = 5;
        d.out_of_range = vec![250.0];
        let e = d.reading(RULES).unwrap_err();
        assert!(
            e.contains("2 valid readings") && e.contains("at least 3"),
            "{e}"
        );
        assert!(
            e.contains("5 without a reading") && e.contains("1 out of range (250.00 mm)"),
            "{e}"
        );
        assert!(Dwell::default().reading(RULES).is_err());
    }

    #[test]
    fn scattered_readings_are_refused() {
        let e = dwell(&[12.0, 12.0, 12.5]).reading(RULES).unwrap_err();
        assert!(
            e.contains("scatter over 0.50 mm") && e.contains("more than 0.30 mm"),
            "{e}"
        );
        assert!(dwell(&[12.0, 12.3, 12.1]).reading(RULES).is_ok());
    }

    #[test]
    fn the_echo_count_is_the_one_most_readings_had() {
        let mut d = dwell(&[12.0, 12.0, 12.0, 12.0]);
        d.valid[0].1 = 1;
        d.valid[1].1 = 2;
        d.valid[2].1 = 2;
        assert_eq!(d.reading(RULES).unwrap().echoes, Some(2));
    }
}
