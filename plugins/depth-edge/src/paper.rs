//! The paper's raster (Section III.B, Table 3) on the levelled point cloud: per 6 mm segment
//! along x, the outermost point of the first 5 mm section (counted outward from y = 0) that is
//! occupied while the next is empty; the edge ahead as the mean of the furthest plate point in
//! each 2 mm segment across the axis.

use crate::level::{Class, Levelled};

/// Reused per-frame tables of the raster.
#[derive(Debug, Default)]
pub struct Raster {
    count: Vec<u16>,
    outer: Vec<f32>,
}

/// Pixels enumerated, and of which missing.
#[derive(Debug, Default, Clone, Copy)]
pub struct Enumerated {
    /// Pixels enumerated.
    pub pixels: usize,
    /// Pixels with no depth.
    pub missing: usize,
}

/// Bounds of the parallel raster.
#[derive(Debug, Clone, Copy)]
pub struct ParallelRaster {
    /// First segment's start along x, m.
    pub x0: f64,
    /// Segment width, m.
    pub segment: f64,
    /// Number of segments.
    pub segments: usize,
    /// Section width, m.
    pub section: f64,
    /// Number of sections outward.
    pub sections: usize,
    /// +1 for a left edge (y > 0), −1 for a right edge.
    pub side: f64,
}

impl Raster {
    /// Fills the raster from the plate pixels in rows `rows` and columns `cols` of the frame,
    /// and writes one edge point per segment that has one into `out` (in segment order).
    #[allow(clippy::too_many_arguments)]
    pub fn parallel(
        &mut self,
        lv: &Levelled,
        data: &[u16],
        width: usize,
        rows: std::ops::Range<usize>,
        cols: std::ops::Range<usize>,
        r: &ParallelRaster,
        out: &mut Vec<(f64, f64, f64)>,
    ) -> Enumerated {
        let cells = r.segments * r.sections;
        self.count.clear();
        self.count.resize(cells, 0);
        self.outer.clear();
        self.outer.resize(cells, 0.0);
        let mut e = Enumerated::default();
        for v in rows {
            for u in cols.clone() {
                let raw = data[v * width + u];
                e.pixels += 1;
                let (uf, vf) = (u as f64, v as f64);
                match lv.class(uf, vf, raw) {
                    Class::Missing => e.missing += 1,
                    Class::Plate => {
                        let p = lv.point(uf, vf, raw as f64 * lv.k.depth_scale);
                        let m = ((p.x - r.x0) / r.segment).floor();
                        let s = r.side * p.y;
                        let n = (s / r.section).floor();
                        if m >= 0.0
                            && (m as usize) < r.segments
                            && n >= 0.0
                            && (n as usize) < r.sections
                        {
                            let i = m as usize * r.sections + n as usize;
                            self.count[i] = self.count[i].saturating_add(1);
                            self.outer[i] = self.outer[i].max(s as f32);
                        }
                    }
                    _ => {}
                }
            }
        }
        out.clear();
        for m in 0..r.segments {
            let row = &self.count[m * r.sections..(m + 1) * r.sections];
            let found = (0..r.sections.saturating_sub(1)).find(|&n| row[n] > 0 && row[n + 1] == 0);
            if let Some(n) = found {
                let x = r.x0 + (m as f64 + 0.5) * r.segment;
                out.push((x, r.side * self.outer[m * r.sections + n] as f64, 1.0));
            }
        }
        e
    }
}

/// The paper's edge ahead: for each of `segments` 2 mm segments from `y0` across the axis,
/// the furthest plate point with x in `x_range`; their mean, or `None` with no points.
#[allow(clippy::too_many_arguments)]
pub fn ahead(
    lv: &Levelled,
    data: &[u16],
    width: usize,
    rows: std::ops::Range<usize>,
    cols: std::ops::Range<usize>,
    y0: f64,
    segment: f64,
    segments: usize,
    x_range: (f64, f64),
    best: &mut Vec<f64>,
) -> Option<f64> {
    best.clear();
    best.resize(segments, f64::NEG_INFINITY);
    for v in rows {
        for u in cols.clone() {
            let raw = data[v * width + u];
            let (uf, vf) = (u as f64, v as f64);
            if lv.class(uf, vf, raw) != Class::Plate {
                continue;
            }
            let p = lv.point(uf, vf, raw as f64 * lv.k.depth_scale);
            let m = ((p.y - y0) / segment).floor();
            if m >= 0.0 && (m as usize) < segments && p.x >= x_range.0 && p.x <= x_range.1 {
                let b = &mut best[m as usize];
                *b = b.max(p.x);
            }
        }
    }
    let (sum, n) = best
        .iter()
        .filter(|b| b.is_finite())
        .fold((0.0, 0usize), |(s, n), b| (s + b, n + 1));
    (n > 0).then(|| sum / n as f64)
}
