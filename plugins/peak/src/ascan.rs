//! An A-scan made into a line-scan sample: the back wall sought in a window about the plate's
//! thickness (its amplitude against the reference echo, its time as the thickness), and the
//! largest echo between the front wall's dead zone and that window (a lamination or an
//! inclusion: its depth and amplitude) where it clears the gate. Peak times are refined
//! between samples by a parabola through the peak and its neighbours.

use planner_sdk::{Indication, ScanSample};

/// How an A-scan's points map to depth, and how it is gated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gating {
    /// Digitisation rate, Hz.
    pub rate_hz: f64,
    /// Time of the first point after the pulse, s.
    pub start_s: f64,
    /// Sound velocity, m/s.
    pub velocity: f64,
    /// The plate's nominal thickness, m.
    pub thickness: f64,
    /// The back wall is sought this far either side of `thickness`, m.
    pub window: f64,
    /// Echoes shallower than this are the front wall's, m.
    pub dead_zone: f64,
    /// A full back wall's amplitude, fraction of full scale.
    pub reference: f64,
    /// The gate: weaker echoes are not indications, fraction of the reference.
    pub gate: f64,
}

impl Gating {
    /// The depth of point `i` (fractional), m: half the sound path.
    pub fn depth(&self, i: f64) -> f64 {
        self.velocity * (self.start_s + i / self.rate_hz) / 2.0
    }

    /// The point at depth `d`, m.
    pub fn index(&self, d: f64) -> f64 {
        (2.0 * d / self.velocity - self.start_s) * self.rate_hz
    }

    /// Points an A-scan needs to reach a quarter past the back wall.
    pub fn points(&self) -> usize {
        self.index(1.25 * (self.thickness + self.window))
            .ceil()
            .max(1.0) as usize
    }
}

/// The largest point in `a[lo..hi]` and where it is: the centroid of the run of points
/// about it within 10 % of its height, so that a peak flattened by the digitiser's steps is
/// placed at its middle, between points.
fn peak(a: &[f64], lo: usize, hi: usize) -> Option<(f64, f64)> {
    let hi = hi.min(a.len());
    if lo >= hi {
        return None;
    }
    let (i, v) = a[lo..hi].iter().enumerate().fold(
        None,
        |best: Option<(usize, f64)>, (k, x)| match best {
            Some((_, b)) if b >= *x => best,
            _ => Some((lo + k, *x)),
        },
    )?;
    if v <= 0.0 {
        return Some((i as f64, v));
    }
    let top = 0.9 * v;
    let (mut l, mut r) = (i, i);
    while l > lo && a[l - 1] >= top {
        l -= 1;
    }
    while r + 1 < hi && a[r + 1] >= top {
        r += 1;
    }
    let (sum, weight) = (l..=r).fold((0.0, 0.0), |(s, w), k| {
        let x = a[k] - top;
        (s + k as f64 * x, w + x)
    });
    let at = if weight > 0.0 { sum / weight } else { i as f64 };
    Some((at, v))
}

/// The sample an A-scan of `amplitudes` (full scale `full_scale`) gives.
pub fn sample(amplitudes: &[u16], full_scale: u16, g: &Gating) -> ScanSample {
    let reference = g.reference * f64::from(full_scale);
    let a: Vec<f64> = amplitudes
        .iter()
        .map(|v| f64::from(*v) / reference)
        .collect();
    let at = |d: f64| g.index(d).max(0.0).round() as usize;
    let bw_lo = at(g.thickness - g.window);
    let bw_hi = at(g.thickness + g.window) + 1;
    let back = peak(&a, bw_lo, bw_hi);
    let echo = peak(&a, at(g.dead_zone), bw_lo);
    let back_wall = back.map_or(0.0, |b| b.1.clamp(0.0, 1.0));
    ScanSample {
        back_wall,
        indication: echo.filter(|e| e.1 >= g.gate).map(|(i, v)| Indication {
            depth: g.depth(i),
            amplitude: v.clamp(0.0, 1.0),
        }),
        thickness: back.filter(|b| b.1 >= g.gate).map(|b| g.depth(b.0)),
        coupling_lost: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: Gating = Gating {
        rate_hz: 100e6,
        start_s: 0.0,
        velocity: 5920.0,
        thickness: 0.012,
        window: 0.0015,
        dead_zone: 0.003,
        reference: 0.8,
        gate: 0.2,
    };

    /// An A-scan with echoes (depth m, fraction of the reference) as Gaussian envelopes.
    fn ascan(echoes: &[(f64, f64)]) -> Vec<u16> {
        let sigma = 0.22e-6 * G.rate_hz;
        (0..G.points())
            .map(|i| {
                let v: f64 = echoes
                    .iter()
                    .map(|(d, a)| {
                        let x = i as f64 - G.index(*d);
                        a * G.reference * 255.0 * (-x * x / (2.0 * sigma * sigma)).exp()
                    })
                    .sum();
                v.round().min(255.0) as u16
            })
            .collect()
    }

    #[test]
    fn the_back_wall_gives_the_thickness_and_an_echo_its_depth() {
        let s = sample(&ascan(&[(0.0, 1.2), (0.012_03, 1.0)]), 255, &G);
        assert!((s.back_wall - 1.0).abs() < 0.01, "{s:?}");
        assert!((s.thickness.unwrap() - 0.012_03).abs() < 0.000_01, "{s:?}");
        assert!(s.indication.is_none(), "the front wall is in the dead zone");
        let s = sample(&ascan(&[(0.0, 1.2), (0.004, 0.4), (0.012, 0.6)]), 255, &G);
        let i = s.indication.unwrap();
        assert!(
            (i.depth - 0.004).abs() < 0.000_01 && (i.amplitude - 0.4).abs() < 0.01,
            "{s:?}"
        );
        assert!((s.back_wall - 0.6).abs() < 0.01);
    }

    #[test]
    fn a_lamination_hides_the_back_wall_and_weak_echoes_are_below_the_gate() {
        let s = sample(&ascan(&[(0.006, 0.9)]), 255, &G);
        assert!(s.back_wall < 0.01 && s.thickness.is_none(), "{s:?}");
        assert!((s.indication.unwrap().depth - 0.006).abs() < 0.000_01);
        let s = sample(&ascan(&[(0.006, 0.1), (0.012, 1.0)]), 255, &G);
        assert!(s.indication.is_none(), "{s:?}");
    }

    #[test]
    fn an_empty_or_short_ascan_has_no_back_wall() {
        let s = sample(&[], 255, &G);
        assert_eq!((s.back_wall, s.thickness, s.indication), (0.0, None, None));
        let s = sample(&[0; 100], 255, &G);
        assert_eq!(s.back_wall, 0.0);
    }
}
