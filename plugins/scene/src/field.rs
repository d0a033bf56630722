//! Precomputed random fields the renderer samples every frame: a spatially correlated depth
//! error (unit variance, Gaussian autocorrelation of a stated length) and a mask of surface
//! holes (blobs of a stated size covering a stated share of the plate).
//!
//! Both are made once per setting from the renderer's seed: blurring white noise is far too
//! slow per frame, and sampling a precomputed field at a fresh offset per frame gives the same
//! statistics for the cost of a load.

use crate::Rng;
use std::sync::{Arc, Mutex};

/// Fields already made, by kind and setting: every renderer of a process shares them (each
/// samples at offsets from its own seed), so a test that makes a hundred renderers blurs once.
static MADE: Mutex<Vec<(FieldKey, Arc<Vec<i16>>)>> = Mutex::new(Vec::new());

/// A made field's kind and setting (the setting's bits).
type FieldKey = (u8, u64, u64);

fn shared(key: FieldKey, make: impl FnOnce() -> Vec<i16>) -> Arc<Vec<i16>> {
    let mut made = MADE.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, f)) = made.iter().find(|(k, _)| *k == key) {
        return f.clone();
    }
    let f = Arc::new(make());
    made.push((key, f.clone()));
    f
}

/// The correlated field's value of one [`i16`] step: fields are stored as fixed-point 16-bit
/// samples (±8 σ, steps of σ/4096), half the memory a frame streams through as `f32`.
pub const FIELD_UNIT: f32 = 1.0 / 4096.0;

/// Width of the correlated error field, samples: rows are read as contiguous slices from a
/// per-frame offset, so it is wider than any image row plus the largest offset.
pub const FIELD_WIDTH: usize = 2048;
/// Rows of the correlated error field (a power of two: a frame's rows wrap around it).
pub const FIELD_ROWS: usize = 512;
/// Cells along each side of the hole mask (a power of two; it tiles the plate every 2 m, and
/// packed a bit a cell it stays in the first-level cache, which the per-pixel look-up needs).
pub const HOLE_CELLS: usize = 1 << HOLE_BITS;
/// log₂ of [`HOLE_CELLS`]: a cell's bit index is its row shifted by it, plus its column.
pub const HOLE_BITS: usize = 9;
/// Side of one cell of the hole mask on the plate, m.
pub const HOLE_CELL: f64 = 0.004;

/// Blurs a `w × h` grid in place with a Gaussian of `sigma` cells along both axes, wrapping
/// around at the borders (so the field tiles without seams).
fn blur(grid: &mut [f32], w: usize, h: usize, sigma: f64) {
    if sigma < 0.3 {
        return;
    }
    let r = (3.0 * sigma).ceil() as isize;
    let kernel: Vec<f32> = (-r..=r)
        .map(|i| (-(i * i) as f64 / (2.0 * sigma * sigma)).exp() as f32)
        .collect();
    let mut line = vec![0f32; w.max(h)];
    for row in grid.chunks_mut(w) {
        for (x, out) in line[..w].iter_mut().enumerate() {
            *out = kernel
                .iter()
                .enumerate()
                .map(|(k, g)| {
                    g * row[(x as isize + k as isize - r).rem_euclid(w as isize) as usize]
                })
                .sum();
        }
        row.copy_from_slice(&line[..w]);
    }
    for x in 0..w {
        for (y, out) in line[..h].iter_mut().enumerate() {
            *out = kernel
                .iter()
                .enumerate()
                .map(|(k, g)| {
                    g * grid[(y as isize + k as isize - r).rem_euclid(h as isize) as usize * w + x]
                })
                .sum();
        }
        for y in 0..h {
            grid[y * w + x] = line[y];
        }
    }
}

fn white(rng: &mut Rng, n: usize) -> Vec<f32> {
    (0..n).map(|_| rng.normal() as f32).collect()
}

/// A `FIELD_ROWS × FIELD_WIDTH` field of unit variance whose autocorrelation is
/// exp(−r²/ℓ²) at a lag of r pixels, ℓ = `correlation_px` (so it falls to 1/e at ℓ): white
/// noise blurred by a Gaussian of σ = ℓ/2, then scaled to unit variance.
/// In steps of [`FIELD_UNIT`].
pub fn correlated(correlation_px: f64) -> Arc<Vec<i16>> {
    shared((0, correlation_px.to_bits(), 0), || {
        let mut rng = Rng::new(0xF1E1_D5EE_D000_0001);
        let mut g = white(&mut rng, FIELD_ROWS * FIELD_WIDTH);
        blur(&mut g, FIELD_WIDTH, FIELD_ROWS, correlation_px / 2.0);
        normalise(&mut g);
        g.iter()
            .map(|&v| (v / FIELD_UNIT).round().clamp(-32767.0, 32767.0) as i16)
            .collect()
    })
}

fn normalise(g: &mut [f32]) {
    let n = g.len() as f64;
    let mean = g.iter().map(|&v| v as f64).sum::<f64>() / n;
    let var = g.iter().map(|&v| (v as f64 - mean).powi(2)).sum::<f64>() / n;
    let s = 1.0 / var.sqrt().max(1e-12);
    for v in g.iter_mut() {
        *v = ((*v as f64 - mean) * s) as f32;
    }
}

/// A `HOLE_CELLS²` mask, a bit per cell in rows of `HOLE_CELLS` (1 = no depth), of blobs about `size` m across covering `fraction`
/// of the cells: a smooth random field cut at the level that leaves that share above it.
/// Renderers place it on the plate at an offset drawn from their seed.
pub fn holes(fraction: f64, size: f64) -> Arc<Vec<u8>> {
    let f = shared((1, fraction.to_bits(), size.to_bits()), || {
        let n = HOLE_CELLS;
        let mut rng = Rng::new(0x0B10_B5EE_D000_0002);
        let mut g = white(&mut rng, n * n);
        blur(&mut g, n, n, (size / HOLE_CELL / 2.0).max(0.5));
        let mut sorted = g.clone();
        let k = ((1.0 - fraction.clamp(0.0, 1.0)) * (sorted.len() - 1) as f64) as usize;
        let (_, level, _) = sorted.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
        let level = *level;
        g.iter()
            .map(|&v| i16::from(fraction > 0.0 && v > level))
            .collect()
    });
    let mut bits = vec![0u8; HOLE_CELLS * HOLE_CELLS / 8];
    for (i, &v) in f.iter().enumerate() {
        if v != 0 {
            bits[i / 8] |= 1 << (i % 8);
        }
    }
    Arc::new(bits)
}

/// Whether cell (x, y) of a [`holes`] mask is a hole.
#[inline(always)]
pub fn is_hole(mask: &[u8], x: usize, y: usize) -> bool {
    let i = y * HOLE_CELLS + x;
    mask[i / 8] >> (i % 8) & 1 != 0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_field_has_unit_variance_and_its_stated_correlation() {
        let l = 4.0;
        let f = correlated(l);
        let at = |lag: usize| {
            let (mut s, mut n) = (0.0, 0.0);
            for row in f.chunks(FIELD_WIDTH).take(128) {
                for x in 0..FIELD_WIDTH - lag {
                    s += (row[x] as f64 * row[x + lag] as f64) * (FIELD_UNIT as f64).powi(2);
                    n += 1.0;
                }
            }
            s / n
        };
        assert!((at(0) - 1.0).abs() < 0.02, "variance {}", at(0));
        // exp(−(r/ℓ)²): 0.78 at ℓ/2, 1/e at ℓ, 0.018 at 2ℓ.
        assert!((at(2) - (-0.25f64).exp()).abs() < 0.05, "{}", at(2));
        assert!((at(4) - (-1f64).exp()).abs() < 0.05, "{}", at(4));
        assert!(at(8).abs() < 0.06, "{}", at(8));
    }

    #[test]
    fn holes_cover_the_stated_share_in_blobs() {
        let m = holes(0.05, 0.03);
        let n = HOLE_CELLS;
        let all = (0..n * n).filter(|i| is_hole(&m, i % n, i / n)).count();
        let share = all as f64 / (n * n) as f64;
        assert!((share - 0.05).abs() < 0.005, "{share}");
        // Blobs, not speckle: most holes have a hole beside them.
        let (mut holes, mut paired) = (0, 0);
        for y in 0..n {
            for x in 0..n - 1 {
                if is_hole(&m, x, y) {
                    holes += 1;
                    paired += usize::from(is_hole(&m, x + 1, y));
                }
            }
        }
        assert!(paired as f64 > 0.7 * holes as f64, "{paired} of {holes}");
    }
}
