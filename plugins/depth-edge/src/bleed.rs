//! Edge bleed: a stereo camera sees the nearer surface (the plate) reach a little beyond its
//! real edge, by about half its matching window, and on the side its second imager cannot see
//! it leaves a band with no depth instead. No single frame shows this bias; it is a setting of
//! the camera, measured once against placements measured with a tape (`planner calibrate`),
//! and taken off every edge point the robust mode finds.
//!
//! The model: the seen boundary is the real one dilated by a box of `along_rows_px` by
//! `along_columns_px` pixels, so a boundary whose image slope is du/dv = β moves along a row by
//! `along_rows + along_columns·|β|` and along a column (slope dv/du = γ) by
//! `along_columns + along_rows·|γ|`.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// One side's bleed, pixels of the depth image.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct Bleed {
    /// How far the plate seems to reach beyond its edge along image rows, px.
    pub along_rows_px: f64,
    /// How far along image columns, px.
    pub along_columns_px: f64,
    /// Standard uncertainty of the two figures, px (from the calibration).
    pub uncertainty_px: f64,
    /// How much further out, besides, the edge seems at every range, mm: a camera mounted off
    /// its nominal position sideways (taken off the distance).
    pub outward_mm: f64,
    /// Frames the figures were measured on (0: not measured).
    pub frames: u32,
}

impl Bleed {
    /// Outward shift along a row of a boundary whose image slope is du/dv = `beta`, px.
    pub fn row_shift(&self, beta: f64) -> f64 {
        self.along_rows_px + self.along_columns_px * beta.abs()
    }

    /// Outward shift along a column of a boundary whose image slope is dv/du = `gamma`, px.
    pub fn column_shift(&self, gamma: f64) -> f64 {
        self.along_columns_px + self.along_rows_px * gamma.abs()
    }

    /// True when nothing is to be taken off.
    pub fn is_zero(&self) -> bool {
        self.along_rows_px == 0.0 && self.along_columns_px == 0.0 && self.outward_mm == 0.0
    }

    /// Checks the figures, naming the field.
    pub fn check(&self, side: &str) -> Result<(), String> {
        if !(self.outward_mm.is_finite() && self.outward_mm.abs() <= 50.0) {
            return Err(format!(
                "edge_bleed.{side}.outward_mm = {}: must lie within ±50 mm",
                self.outward_mm
            ));
        }
        for (name, v) in [
            ("along_rows_px", self.along_rows_px),
            ("along_columns_px", self.along_columns_px),
        ] {
            if !(v.is_finite() && (-8.0..=8.0).contains(&v)) {
                return Err(format!(
                    "edge_bleed.{side}.{name} = {v}: must lie in [-8, 8] pixels"
                ));
            }
        }
        if !(self.uncertainty_px.is_finite() && self.uncertainty_px >= 0.0) {
            return Err(format!(
                "edge_bleed.{side}.uncertainty_px = {}: must be a non-negative number",
                self.uncertainty_px
            ));
        }
        Ok(())
    }
}

/// The simulated reference D435's bleed (the `steel-240lux` profile on the reference mount), as
/// `planner calibrate` measured it on 60 rendered placements a side (`docs/localization.md`
/// gives the commands): the reference crawler's camera calibration. A real camera is measured
/// the same way and its figures go in its camera file or mission.
pub const REFERENCE: EdgeBleed = EdgeBleed {
    right: Bleed {
        along_rows_px: 1.519,
        along_columns_px: 0.996,
        uncertainty_px: 0.101,
        outward_mm: -0.14,
        frames: 60,
    },
    left: Bleed {
        along_rows_px: 0.145,
        along_columns_px: 1.023,
        uncertainty_px: 0.058,
        outward_mm: -0.08,
        frames: 60,
    },
};

/// The bleed of each side of the image, as `planner calibrate` measures it.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct EdgeBleed {
    /// For an edge on the crawler's right (the image's right).
    pub right: Bleed,
    /// For an edge on the crawler's left.
    pub left: Bleed,
}

impl EdgeBleed {
    /// The figures for an edge on `side` (+1 left, −1 right).
    pub fn for_sign(&self, side: f64) -> Bleed {
        if side > 0.0 { self.left } else { self.right }
    }

    /// Checks both sides.
    pub fn check(&self) -> Result<(), String> {
        self.right.check("right")?;
        self.left.check("left")
    }
}

/// One frame's residuals against its truth: how far, outward, the boundaries found lie from
/// the true edges in the image, px, with the true edges' image slopes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Residuals {
    /// Mean outward residual of the parallel edge's points along their rows, px, besides
    /// `offset_mm`.
    pub along_row: f64,
    /// The part of that residual constant in millimetres (the mount's lateral error), mm.
    pub offset_mm: f64,
    /// The true parallel edge's image slope du/dv.
    pub beta: f64,
    /// Points it is the mean of.
    pub points: usize,
    /// Mean outward residual of the edge ahead's points along their columns, px, and the
    /// true edge's slope dv/du, when the edge ahead was found and the truth gives it.
    pub along_column: Option<(f64, f64)>,
}

/// Why a calibration is refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CalibrationError {
    /// Too few frames gave an edge.
    #[error("only {found} frames gave an edge (need at least {need}): too little evidence")]
    TooFewFrames {
        /// Frames that gave an edge.
        found: usize,
        /// Frames needed.
        need: usize,
    },
    /// The edges found lie implausibly far from where the truth puts them.
    #[error(
        "the edges found lie {px:.1} px from where the truth puts them (more than {limit} px): \
         the truth does not match these frames (another edge, side or camera file?)"
    )]
    TruthMismatch {
        /// Mean residual, px.
        px: f64,
        /// Largest plausible bleed, px.
        limit: f64,
    },
    /// The frames disagree too much for the figure to be trusted.
    #[error(
        "the frames disagree: the bleed is {value:.2} ± {uncertainty:.2} px (standard \
         uncertainty above {limit} px); measure more placements or check the tape"
    )]
    TooUncertain {
        /// The estimate, px.
        value: f64,
        /// Its standard uncertainty, px.
        uncertainty: f64,
        /// Largest uncertainty accepted, px.
        limit: f64,
    },
}

/// Fewest frames a calibration rests on.
pub const MIN_FRAMES: usize = 5;
/// Largest bleed believed, px (beyond it the truth is not of these frames).
pub const MAX_BLEED: f64 = 8.0;
/// Largest standard uncertainty accepted, px.
pub const MAX_UNCERTAINTY: f64 = 0.35;

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (m, var.sqrt())
}

/// The bleed from frames' residuals. With the edge ahead in enough frames both figures are
/// measured (the column figure from the edge ahead, the row figure from the parallel edge);
/// without it a square window is assumed (both the same).
pub fn estimate(frames: &[Residuals]) -> Result<Bleed, CalibrationError> {
    let par: Vec<&Residuals> = frames.iter().filter(|r| r.points > 0).collect();
    if par.len() < MIN_FRAMES {
        return Err(CalibrationError::TooFewFrames {
            found: par.len(),
            need: MIN_FRAMES,
        });
    }
    // A frame whose edge ahead lies implausibly far from the truth's gives no evidence of the
    // column figure (a step found elsewhere); the parallel edge still tests the truth.
    let ahead: Vec<(f64, f64, f64)> = par
        .iter()
        .filter_map(|r| r.along_column.map(|(c, g)| (c, g, r.along_row)))
        .filter(|(c, _, _)| c.abs() <= MAX_BLEED)
        .collect();
    let (rows, columns, uncertainty) = if ahead.len() >= MIN_FRAMES {
        // along_column = c + r·|γ|, along_row = r + c·|β|: with |γ| and |β| small, two
        // substitutions settle it.
        let (mut r, mut c) = (0.0, 0.0);
        let mut spread = (0.0, 0.0);
        for _ in 0..4 {
            let cs: Vec<f64> = ahead.iter().map(|(col, g, _)| col - r * g.abs()).collect();
            let (cm, csd) = mean_sd(&cs);
            c = cm;
            let rs: Vec<f64> = par.iter().map(|p| p.along_row - c * p.beta.abs()).collect();
            let (rm, rsd) = mean_sd(&rs);
            r = rm;
            spread = (
                rsd / (rs.len() as f64).sqrt(),
                csd / (cs.len() as f64).sqrt(),
            );
        }
        (r, c, spread.0.hypot(spread.1))
    } else {
        let ks: Vec<f64> = par
            .iter()
            .map(|p| p.along_row / (1.0 + p.beta.abs()))
            .collect();
        let (k, sd) = mean_sd(&ks);
        (k, k, sd / (ks.len() as f64).sqrt())
    };
    let (outward, _) = mean_sd(&par.iter().map(|p| p.offset_mm).collect::<Vec<_>>());
    let worst = rows.abs().max(columns.abs());
    if worst > MAX_BLEED {
        return Err(CalibrationError::TruthMismatch {
            px: worst,
            limit: MAX_BLEED,
        });
    }
    if uncertainty > MAX_UNCERTAINTY {
        return Err(CalibrationError::TooUncertain {
            value: rows,
            uncertainty,
            limit: MAX_UNCERTAINTY,
        });
    }
    Ok(Bleed {
        along_rows_px: rows,
        along_columns_px: columns,
        uncertainty_px: uncertainty,
        outward_mm: outward,
        frames: par.len() as u32,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(row: f64, beta: f64, col: Option<(f64, f64)>) -> Residuals {
        Residuals {
            along_row: row,
            offset_mm: 0.0,
            beta,
            points: 50,
            along_column: col,
        }
    }

    #[test]
    fn a_box_bleed_is_recovered_from_both_edges() {
        // Rows 2 px, columns 1.5 px: along a row 2 + 1.5·|β|, along a column 1.5 + 2·|γ|.
        let frames: Vec<Residuals> = (0..8)
            .map(|i| {
                let (beta, gamma) = (0.8 + 0.02 * i as f64, 0.01 * i as f64);
                let wobble = if i % 2 == 0 { 0.05 } else { -0.05 };
                frame(
                    2.0 + 1.5 * beta + wobble,
                    beta,
                    Some((1.5 + 2.0 * gamma - wobble, gamma)),
                )
            })
            .collect();
        let b = estimate(&frames).unwrap();
        assert!((b.along_rows_px - 2.0).abs() < 0.05, "{b:?}");
        assert!((b.along_columns_px - 1.5).abs() < 0.05, "{b:?}");
        assert!(b.uncertainty_px < 0.05 && b.frames == 8);
    }

    #[test]
    fn weak_or_contradicting_evidence_is_refused_with_the_reason() {
        let few: Vec<Residuals> = (0..3).map(|_| frame(2.0, 0.8, None)).collect();
        assert!(matches!(
            estimate(&few),
            Err(CalibrationError::TooFewFrames { found: 3, .. })
        ));
        let far: Vec<Residuals> = (0..6).map(|_| frame(40.0, 0.8, None)).collect();
        assert!(matches!(
            estimate(&far),
            Err(CalibrationError::TruthMismatch { .. })
        ));
        let scattered: Vec<Residuals> = (0..6)
            .map(|i| frame(if i % 2 == 0 { -2.0 } else { 5.0 }, 0.8, None))
            .collect();
        let e = estimate(&scattered).unwrap_err();
        assert!(e.to_string().contains("disagree"), "{e}");
    }
}
