//! The discrete grid the C-scans are painted on: square cells at the probe's sample spacing,
//! U along the plate's length, V across it, a cell centred on every multiple of the spacing.
//! A sample or gauge paints the cell its probe position falls in; where several fall in one
//! (lines crossing, a follow-up over a line), the cell keeps the one with the strongest echo,
//! then the weaker back wall, as a C-scan's maximum projection does.

/// The grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// Cell size, m.
    pub resolution: f64,
    /// Cells along U (plate X).
    pub nu: usize,
    /// Cells along V (plate Y).
    pub nv: usize,
}

impl Grid {
    /// The grid of a `length` × `width` plate at `resolution`, m.
    pub fn new(length: f64, width: f64, resolution: f64) -> Grid {
        let n = |extent: f64| (extent / resolution + 1e-9).floor() as usize + 1;
        Grid {
            resolution,
            nu: n(length),
            nv: n(width),
        }
    }

    /// The cell of plate position (`x`, `y`), m, as a row-major index (U the slower axis), if
    /// it is on the grid.
    pub fn cell(&self, x: f64, y: f64) -> Option<usize> {
        let (u, v) = ((x / self.resolution).round(), (y / self.resolution).round());
        (u >= 0.0 && v >= 0.0 && (u as usize) < self.nu && (v as usize) < self.nv)
            .then(|| u as usize * self.nv + v as usize)
    }

    /// Cells in all.
    pub fn len(&self) -> usize {
        self.nu * self.nv
    }

    /// Whether it has no cells.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_are_centred_on_multiples_of_the_spacing() {
        let g = Grid::new(2.0, 1.0, 0.004);
        assert_eq!((g.nu, g.nv), (501, 251));
        assert_eq!(g.cell(0.0, 0.0), Some(0));
        assert_eq!(g.cell(0.0019, 0.0021), Some(1));
        assert_eq!(g.cell(0.004, 0.0), Some(251));
        assert_eq!(g.cell(2.0, 1.0), Some(g.len() - 1));
        assert_eq!(g.cell(-0.01, 0.5), None);
        assert_eq!(g.cell(2.01, 0.5), None);
    }
}
