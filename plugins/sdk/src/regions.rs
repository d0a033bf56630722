//! The pixels of a depth frame a localizer reads: declared before the frame is taken, so that a
//! frame source able to make only some pixels (the simulator renders them) makes no others.
//!
//! An optional capability on both sides. A localizer that declares regions reads no pixel
//! outside them, whatever source the frame came from, so its answers do not depend on whether
//! the source honoured them; a localizer that does not declare any reads whole frames, and a
//! source that cannot honour them sends whole frames.

use std::ops::Range;

/// Rows `rows`, every `row_step`th from its start, and on each of them the columns `cols`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Window {
    /// Rows, top first.
    pub rows: Range<u32>,
    /// Every how many rows (1: all of them).
    pub row_step: u32,
    /// Columns of each of those rows.
    pub cols: Range<u32>,
}

impl Window {
    /// Whether row `v` is one of the window's.
    pub fn has_row(&self, v: u32) -> bool {
        self.rows.contains(&v) && (v - self.rows.start).is_multiple_of(self.row_step.max(1))
    }
}

/// Some windows of a frame. On each row the regions hold the columns from the first any of its
/// windows holds to the last (one span a row, gaps between windows included): that span is what
/// a source must make and all a localizer may read.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Regions {
    windows: Vec<Window>,
}

impl Regions {
    /// No windows.
    pub fn clear(&mut self) {
        self.windows.clear();
    }

    /// Adds a window; an empty one is left out.
    pub fn push(&mut self, w: Window) {
        if !w.rows.is_empty() && !w.cols.is_empty() {
            self.windows.push(w);
        }
    }

    /// The windows.
    pub fn windows(&self) -> &[Window] {
        &self.windows
    }

    /// Whether the regions hold no pixel.
    pub fn is_empty(&self) -> bool {
        self.windows.is_empty()
    }

    /// The columns of row `v` the regions hold (empty when none).
    pub fn span(&self, v: u32) -> Range<u32> {
        let (mut lo, mut hi) = (u32::MAX, 0);
        for w in self.windows.iter().filter(|w| w.has_row(v)) {
            lo = lo.min(w.cols.start);
            hi = hi.max(w.cols.end);
        }
        if lo < hi { lo..hi } else { 0..0 }
    }

    /// Whether the regions hold pixel (u, v).
    pub fn contains(&self, u: u32, v: u32) -> bool {
        self.span(v).contains(&u)
    }

    /// Pixels the regions hold of a `width` × `height` frame.
    pub fn pixels(&self, width: u32, height: u32) -> u64 {
        (0..height)
            .map(|v| {
                let s = self.span(v);
                u64::from(s.end.min(width).saturating_sub(s.start))
            })
            .sum()
    }

    /// How many pixels from (u, v), in steps of (du, dv), lie in the regions before the first
    /// that does not, up to `n`.
    pub fn run(&self, start: (i64, i64), step: (i64, i64), n: usize) -> usize {
        let inside = |u: i64, v: i64| {
            u >= 0 && v >= 0 && u <= u32::MAX as i64 && v <= u32::MAX as i64 && {
                self.contains(u as u32, v as u32)
            }
        };
        if step.1 == 0 {
            // Along a row the span bounds the run at once.
            if !inside(start.0, start.1) {
                return 0;
            }
            let s = self.span(start.1 as u32);
            let room = match step.0 {
                0 => return n,
                d if d > 0 => (s.end as i64 - 1 - start.0) / d + 1,
                d => (start.0 - s.start as i64) / -d + 1,
            };
            return n.min(room.max(0) as usize);
        }
        if n == 0 {
            return 0;
        }
        // Start and end in one window of whole rows: so is everything between.
        let end = (
            start.0 + step.0 * (n as i64 - 1),
            start.1 + step.1 * (n as i64 - 1),
        );
        let within = |w: &Window, (u, v): (i64, i64)| {
            (w.cols.start as i64..w.cols.end as i64).contains(&u)
                && (w.rows.start as i64..w.rows.end as i64).contains(&v)
        };
        if self
            .windows
            .iter()
            .any(|w| w.row_step == 1 && within(w, start) && within(w, end))
        {
            return n;
        }
        (0..n)
            .take_while(|&i| {
                let i = i as i64;
                inside(start.0 + step.0 * i, start.1 + step.1 * i)
            })
            .count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two() -> Regions {
        let mut r = Regions::default();
        r.push(Window {
            rows: 10..20,
            row_step: 3,
            cols: 5..15,
        });
        r.push(Window {
            rows: 12..14,
            row_step: 1,
            cols: 30..40,
        });
        r.push(Window {
            rows: 0..5,
            row_step: 1,
            cols: 7..7,
        });
        r
    }

    #[test]
    fn a_row_holds_the_span_of_its_windows_gaps_included() {
        let r = two();
        assert_eq!(r.windows().len(), 2, "the empty window is left out");
        assert_eq!(r.span(10), 5..15);
        assert_eq!(
            r.span(11),
            0..0,
            "row 11 is between the first window's steps"
        );
        assert_eq!(r.span(12), 30..40);
        assert_eq!(r.span(13), 5..40, "both windows, and the gap between them");
        assert_eq!(r.span(19), 5..15);
        assert_eq!(r.span(20), 0..0);
        assert!(r.contains(20, 13) && !r.contains(20, 12));
        assert_eq!(r.pixels(100, 100), 10 + 10 + 35 + 10 + 10);
        assert_eq!(r.pixels(35, 100), 10 + 5 + 30 + 10 + 10);
    }

    #[test]
    fn a_run_stops_where_the_regions_end() {
        let r = two();
        assert_eq!(r.run((6, 13), (1, 0), 100), 34);
        assert_eq!(r.run((6, 13), (1, 0), 10), 10);
        assert_eq!(r.run((6, 13), (-1, 0), 100), 2);
        assert_eq!(r.run((6, 13), (2, 0), 100), 17);
        assert_eq!(r.run((4, 13), (1, 0), 100), 0);
        assert_eq!(r.run((35, 12), (0, 1), 100), 2);
        assert_eq!(r.run((8, 10), (0, 3), 100), 4);
        assert_eq!(r.run((8, 10), (0, 1), 100), 1);
        assert_eq!(r.run((8, -1), (0, 1), 100), 0);
        assert_eq!(r.run((35, 12), (0, 1), 2), 2, "within one window");
        assert_eq!(r.run((35, 13), (0, -1), 5), 2);
    }
}
