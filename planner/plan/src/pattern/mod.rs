//! Inspection patterns: a preset turns a plate into scan lines and spot gauges in the plate frame.
//!
//! A line is the strip the probe must cover, given by the axis it runs along, its cross position
//! and its along-track extent. Lines and gauges keep at least half the probe footprint from every
//! edge, so the footprint stays on the plate. Which of them the crawler can actually drive is
//! decided later, by [`crate::legs`].

pub mod astm;
pub mod en10160;
pub mod gauges;
pub mod receipt_grid;

use planner_mission::model::{Mission, Pattern};
use planner_sdk::PlateEdge;
use planner_sdk::math::Real;
use serde::Serialize;

/// The plate axis a line runs along.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Axis {
    /// Runs along X (constant Y): parallel to the south and north edges.
    X,
    /// Runs along Y (constant X): parallel to the west and east edges.
    Y,
}

/// What a line is for, as the standards count coverage.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "zone", content = "edge")]
pub enum Zone {
    /// A body line.
    Body,
    /// A line in the band along this edge.
    Edge(PlateEdge),
}

impl Zone {
    /// The name used in files: `body`, or `edge-<edge>`.
    pub fn name(self) -> String {
        match self {
            Zone::Body => "body".into(),
            Zone::Edge(e) => format!("edge-{e}"),
        }
    }
}

/// One strip the probe must scan, in plate-frame metres.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScanLine {
    /// Index in the layout, from 0.
    pub id: usize,
    /// The axis it runs along.
    pub axis: Axis,
    /// Cross position: Y for a line along X, X for a line along Y, m.
    pub position: Real,
    /// Along-track start of the probe track, m.
    pub from: Real,
    /// Along-track end of the probe track, m.
    pub to: Real,
    /// Body or edge band.
    pub zone: Zone,
}

impl ScanLine {
    /// Length of the strip, m.
    pub fn length(&self) -> Real {
        self.to - self.from
    }
}

/// One spot thickness gauge, in plate-frame metres.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Gauge {
    /// Index in the layout, from 0.
    pub id: usize,
    /// Plate X, m.
    pub x: Real,
    /// Plate Y, m.
    pub y: Real,
    /// Row (along Y order) and column (along X order) in the gauge grid, from 1.
    pub row: usize,
    /// Column, from 1.
    pub col: usize,
}

/// A pattern laid out on a plate.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Layout {
    /// Scan lines, lines along X first, each group in cross-position order.
    pub lines: Vec<ScanLine>,
    /// Spot gauges, in row-major order.
    pub gauges: Vec<Gauge>,
}

/// Lays out the mission's pattern and gauge grid.
pub fn lay_out(m: &Mission) -> Layout {
    let half_probe = m.probe.footprint_width / 2.0;
    let (l, w) = (m.plate.length, m.plate.width);
    let mut b = LineBuilder::new(l, w, half_probe);
    let mut gauge_points = Vec::new();
    match &m.pattern.pattern {
        Pattern::ReceiptGrid {
            line_ratios,
            edge_offset,
            gauge_ratios,
        } => {
            gauge_points = receipt_grid::lay_out(&mut b, line_ratios, *edge_offset, gauge_ratios);
        }
        Pattern::AstmA435Grid {
            spacing,
            origin,
            edge_path_offset,
            ..
        } => astm::grid(&mut b, *spacing, *origin, *edge_path_offset),
        Pattern::AstmA435Transverse {
            spacing,
            edge_path_offset,
            ..
        } => astm::parallel(&mut b, Axis::Y, *spacing, *edge_path_offset),
        Pattern::AstmA435Longitudinal {
            spacing,
            edge_path_offset,
            ..
        } => astm::parallel(&mut b, Axis::X, *spacing, *edge_path_offset),
        Pattern::En10160 {
            edge_zone,
            body_spacing,
            body_direction,
        } => en10160::lay_out(
            &mut b,
            *edge_zone,
            *body_spacing,
            *body_direction,
            2.0 * half_probe,
        ),
        Pattern::GaugeSurvey => {}
    }
    if let Some(grid) = &m.pattern.gauges {
        gauge_points.extend(gauges::grid(grid, l, w));
    }
    Layout {
        lines: b.finish(),
        gauges: gauges::number(gauge_points, half_probe, l, w),
    }
}

/// Collects lines, clamping them onto the plate and merging duplicates.
pub struct LineBuilder {
    length: Real,
    width: Real,
    half_probe: Real,
    lines: Vec<ScanLine>,
}

impl LineBuilder {
    /// A builder for a plate of `length` × `width` scanned by a probe of `2 × half_probe` width.
    pub fn new(length: Real, width: Real, half_probe: Real) -> Self {
        LineBuilder {
            length,
            width,
            half_probe,
            lines: Vec::new(),
        }
    }

    /// The plate's extent along `axis`.
    pub fn extent(&self, axis: Axis) -> Real {
        match axis {
            Axis::X => self.length,
            Axis::Y => self.width,
        }
    }

    /// The plate's extent across `axis`.
    pub fn across(&self, axis: Axis) -> Real {
        match axis {
            Axis::X => self.width,
            Axis::Y => self.length,
        }
    }

    /// Adds a full-length line along `axis` at cross `position`. A line whose probe track
    /// would leave the plate is moved to the nearest position that keeps it on; an exact
    /// duplicate of an earlier line is dropped (an edge-zone role wins over body).
    pub fn add(&mut self, axis: Axis, position: Real, zone: Zone) {
        let across = self.across(axis);
        let position = position.clamp(self.half_probe, across - self.half_probe);
        if let Some(existing) = self
            .lines
            .iter_mut()
            .find(|l| l.axis == axis && (l.position - position).abs() < 1e-9)
        {
            if existing.zone == Zone::Body {
                existing.zone = zone;
            }
            return;
        }
        self.lines.push(ScanLine {
            id: 0,
            axis,
            position,
            from: self.half_probe,
            to: self.extent(axis) - self.half_probe,
            zone,
        });
    }

    /// The lines, along-X first, each group sorted by position, numbered.
    pub fn finish(mut self) -> Vec<ScanLine> {
        self.lines.sort_by(|a, b| {
            (a.axis == Axis::Y)
                .cmp(&(b.axis == Axis::Y))
                .then(a.position.total_cmp(&b.position))
        });
        for (i, l) in self.lines.iter_mut().enumerate() {
            l.id = i;
        }
        self.lines
    }
}

/// Positions `centre ± k·spacing` strictly inside `(lo, hi)`, ascending.
pub fn symmetric_positions(centre: Real, spacing: Real, lo: Real, hi: Real) -> Vec<Real> {
    let mut out = Vec::new();
    if spacing.is_nan() || spacing <= 0.0 || hi.is_nan() || hi <= lo {
        return out;
    }
    let eps = 1e-9;
    let k_max = ((hi - lo) / spacing).ceil() as i64 + 1;
    for k in -k_max..=k_max {
        let p = centre + k as Real * spacing;
        if p > lo + eps && p < hi - eps {
            out.push(p);
        }
    }
    out
}

/// Positions evenly spread from `lo` to `hi` inclusive, no further apart than `max_spacing`.
pub fn even_positions(lo: Real, hi: Real, max_spacing: Real) -> Vec<Real> {
    if hi.is_nan() || hi <= lo {
        return vec![lo];
    }
    let gaps = ((hi - lo) / max_spacing - 1e-9).ceil().max(1.0) as usize;
    (0..=gaps)
        .map(|i| lo + (hi - lo) * i as Real / gaps as Real)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn symmetric_positions_are_centred_and_strictly_inside() {
        let p = symmetric_positions(1.0, 0.225, 0.05, 1.95);
        // 1.0 ± k·0.225 for k = 0..4: 0.1 .. 1.9.
        assert_eq!(p.len(), 9);
        assert!((p[0] - 0.1).abs() < 1e-12 && (p[8] - 1.9).abs() < 1e-12);
        assert!(symmetric_positions(1.0, 0.5, 0.5, 1.5) == vec![1.0]);
    }

    #[test]
    fn even_positions_never_exceed_the_spacing() {
        let p = even_positions(0.05, 1.95, 0.1);
        assert_eq!(p.len(), 20);
        for w in p.windows(2) {
            assert!(w[1] - w[0] <= 0.1 + 1e-12);
        }
        assert_eq!(even_positions(0.0, 0.3, 0.1).len(), 4);
    }
}
