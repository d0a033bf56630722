//! Line fits: a weighted robust fit (iteratively reweighted least squares with Tukey's biweight
//! on a MAD scale) and the paper's two half-averages.

/// A line `y = a + b·x` with its fit figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineFit {
    /// Intercept, m.
    pub a: f64,
    /// Slope.
    pub b: f64,
    /// RMS residual of the inliers, m.
    pub residual: f64,
    /// Points within the inlier band.
    pub inliers: usize,
    /// Standard error of the intercept (the distance at the crawler origin), m, and of the
    /// slope: the weighted least-squares formulas on the inliers, their scale from the weighted
    /// residuals, counting every `CORRELATED_POINTS` neighbours along the edge as one
    /// independent measurement.
    pub sigma_a: f64,
    /// See `sigma_a`.
    pub sigma_b: f64,
}

/// Neighbouring edge points whose errors are one: the stereo matcher's window correlates the
/// errors of adjacent rows. Measured on the calibrated profile at 240 lux, each answer's error
/// over its standard errors: an RMS of 1.0–1.2 with the followed edge 0.2 m off (flat and
/// bowed, both edges, 1.4 m and 0.45–1.4 m before the edge ahead), 0.7–0.8 with it 0.7–1.3 m
/// off, where the error is more of the pixels' own quantisation and less of the matcher's.
/// One figure is kept for both, the one that leaves the far lines' answers as loose as they
/// are measured to be at most.
pub const CORRELATED_POINTS: f64 = 5.0;

/// Standard errors of the intercept and slope of `y = a + b·x` fitted to the (x, y, weight)
/// `inliers`, the weights relative (a point's error variance is the scale's over its weight).
fn standard_errors(
    inliers: impl Iterator<Item = (f64, f64, f64)> + Clone,
    a: f64,
    b: f64,
) -> (f64, f64) {
    let (mut n, mut sw, mut swx, mut swrr) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for (x, y, w) in inliers.clone() {
        let r = y - a - b * x;
        n += 1.0;
        sw += w;
        swx += w * x;
        swrr += w * r * r;
    }
    if n < 3.0 || sw <= 0.0 {
        return (f64::INFINITY, f64::INFINITY);
    }
    let mean = swx / sw;
    let sxx: f64 = inliers.map(|(x, _, w)| w * (x - mean).powi(2)).sum();
    if sxx <= 1e-12 * sw {
        return (f64::INFINITY, f64::INFINITY);
    }
    // The scale of a unit weight, from n − 2 degrees of freedom, each CORRELATED_POINTS
    // neighbours one.
    let scale = swrr / (n - 2.0) * CORRELATED_POINTS;
    (
        (scale * (1.0 / sw + mean * mean / sxx)).sqrt(),
        (scale / sxx).sqrt(),
    )
}

impl LineFit {
    /// Shortest distance from the origin to the line, m.
    pub fn distance(&self) -> f64 {
        self.a.abs() / (1.0 + self.b * self.b).sqrt()
    }
}

fn weighted_ls(points: &[(f64, f64, f64)], weights: impl Fn(usize) -> f64) -> Option<(f64, f64)> {
    let (mut sw, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (i, &(x, y, w0)) in points.iter().enumerate() {
        let w = w0 * weights(i);
        sw += w;
        sx += w * x;
        sy += w * y;
        sxx += w * x * x;
        sxy += w * x * y;
    }
    if sw <= 0.0 {
        return None;
    }
    let (mx, my) = (sx / sw, sy / sw);
    let vxx = sxx / sw - mx * mx;
    if vxx <= 1e-12 {
        return None;
    }
    let b = (sxy / sw - mx * my) / vxx;
    Some((my - b * mx, b))
}

/// Robust weighted fit of `y = a + b·x` to (x, y, weight) points. `floor` is the least scale
/// of the residuals, m (the quantisation of the measurement), and `scratch` a reused buffer.
pub fn robust_line(
    points: &[(f64, f64, f64)],
    floor: f64,
    scratch: &mut Vec<f64>,
) -> Option<LineFit> {
    let (mut a, mut b) = weighted_ls(points, |_| 1.0)?;
    let mut scale = floor;
    for _ in 0..8 {
        scratch.clear();
        scratch.extend(points.iter().map(|&(x, y, _)| (y - a - b * x).abs()));
        let mid = scratch.len() / 2;
        scratch.select_nth_unstable_by(mid, |p, q| p.total_cmp(q));
        scale = (1.4826 * scratch[mid]).max(floor);
        let c = 4.685 * scale;
        let (na, nb) = weighted_ls(points, |i| {
            let (x, y, _) = points[i];
            let r = (y - a - b * x) / c;
            if r.abs() >= 1.0 {
                0.0
            } else {
                (1.0 - r * r).powi(2)
            }
        })?;
        let done = (na - a).abs() < 1e-7 && (nb - b).abs() < 1e-9;
        a = na;
        b = nb;
        if done {
            break;
        }
    }
    let band = 3.0 * scale;
    let (mut n, mut ss) = (0usize, 0.0);
    for &(x, y, _) in points {
        let r = y - a - b * x;
        if r.abs() <= band {
            n += 1;
            ss += r * r;
        }
    }
    let residual = (ss / n.max(1) as f64).sqrt();
    let inliers = points
        .iter()
        .copied()
        .filter(|&(x, y, _)| (y - a - b * x).abs() <= band);
    let (sigma_a, sigma_b) = standard_errors(inliers, a, b);
    (n >= 2).then_some(LineFit {
        a,
        b,
        residual,
        inliers: n,
        sigma_a,
        sigma_b,
    })
}

/// The paper's fit: the points (in raster order) split in two halves, each averaged, and the
/// line through the two averages.
pub fn half_averages(points: &[(f64, f64, f64)]) -> Option<LineFit> {
    if points.len() < 2 {
        return None;
    }
    let half = points.len() / 2;
    let mean = |s: &[(f64, f64, f64)]| {
        let n = s.len() as f64;
        (
            s.iter().map(|p| p.0).sum::<f64>() / n,
            s.iter().map(|p| p.1).sum::<f64>() / n,
        )
    };
    let (x1, y1) = mean(&points[..half]);
    let (x2, y2) = mean(&points[half..]);
    if (x2 - x1).abs() < 1e-9 {
        return None;
    }
    let b = (y2 - y1) / (x2 - x1);
    let a = y1 - b * x1;
    let ss: f64 = points
        .iter()
        .map(|&(x, y, _)| (y - a - b * x).powi(2))
        .sum();
    let residual = (ss / points.len() as f64).sqrt();
    let (sigma_a, sigma_b) = standard_errors(points.iter().copied(), a, b);
    Some(LineFit {
        a,
        b,
        residual,
        inliers: points.len(),
        sigma_a,
        sigma_b,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn robust_fit_ignores_outliers() {
        let mut pts: Vec<(f64, f64, f64)> = (0..100)
            .map(|i| {
                let x = 0.3 + i as f64 * 0.006;
                (x, -0.2 + 0.01 * x, 1.0)
            })
            .collect();
        for i in (0..100).step_by(10) {
            pts[i].1 += 0.05; // 10 % gross outliers
        }
        let f = robust_line(&pts, 1e-4, &mut Vec::new()).unwrap();
        assert!(
            (f.a + 0.2).abs() < 1e-6 && (f.b - 0.01).abs() < 1e-6,
            "{f:?}"
        );
        assert_eq!(f.inliers, 90);
        let h = half_averages(&pts).unwrap();
        assert!(
            (h.a + 0.2).abs() > 1e-3,
            "the paper's averages are pulled by outliers"
        );
    }

    #[test]
    fn distance_is_perpendicular() {
        let f = LineFit {
            a: -0.2,
            b: 1.0,
            residual: 0.0,
            inliers: 2,
            sigma_a: 0.0,
            sigma_b: 0.0,
        };
        assert!((f.distance() - 0.2 / 2f64.sqrt()).abs() < 1e-12);
    }
}

#[cfg(test)]
mod standard_error_tests {
    use super::*;

    /// The fit's standard errors follow the textbook formulas with one point in
    /// `CORRELATED_POINTS` independent: a far, noisy edge's fit says it is looser than a near,
    /// clean one's.
    #[test]
    fn standard_errors_grow_with_scatter_and_shrink_with_points() {
        let line = |n: usize, noise: f64| {
            let pts: Vec<(f64, f64, f64)> = (0..n)
                .map(|i| {
                    let x = 0.3 + 0.6 * i as f64 / n as f64;
                    // A deterministic ±noise zig-zag: its RMS is `noise`.
                    let e = if i % 2 == 0 { noise } else { -noise };
                    (x, -0.2 + e, 1.0)
                })
                .collect();
            robust_line(&pts, 1e-4, &mut Vec::new()).unwrap()
        };
        let (a, b) = (line(100, 0.001), line(100, 0.004));
        assert!((b.sigma_a / a.sigma_a - 4.0).abs() < 0.1, "{a:?} {b:?}");
        // x from 0.3 to 0.9 m: spread² 0.03 m², mean 0.6 m; 98 degrees of freedom.
        let n_eff = 98.0 / CORRELATED_POINTS;
        let want_b = 0.001 * (100.0f64 / 98.0).sqrt() / (n_eff * 0.03).sqrt();
        assert!(
            (a.sigma_b / want_b - 1.0).abs() < 0.05,
            "{} vs {want_b}",
            a.sigma_b
        );
        let want_a =
            0.001 * (100.0f64 / 98.0).sqrt() * (1.0 / n_eff + 0.36 / (n_eff * 0.03)).sqrt();
        assert!(
            (a.sigma_a / want_a - 1.0).abs() < 0.05,
            "{} vs {want_a}",
            a.sigma_a
        );
        let c = line(400, 0.001);
        assert!((a.sigma_a / c.sigma_a - 2.0).abs() < 0.1);
    }

    /// Weights are relative, and they count: an edge whose far half scatters four times as
    /// much, weighted for it, is pinned by its near half, and says it is pinned better than
    /// the same points taken as equals.
    #[test]
    fn standard_errors_follow_the_points_weights() {
        let fit = |scale: f64, weighted: bool| {
            let pts: Vec<(f64, f64, f64)> = (0..200)
                .map(|i| {
                    let x = 0.3 + 0.6 * i as f64 / 200.0;
                    let noise = if x < 0.6 { 0.001 } else { 0.004 };
                    let e = if i % 2 == 0 { noise } else { -noise };
                    let w = if weighted { 1.0 / (noise * noise) } else { 1.0 };
                    (x, -0.2 + 0.01 * x + e, w * scale)
                })
                .collect();
            robust_line(&pts, 1e-4, &mut Vec::new()).unwrap()
        };
        let (w, w_scaled, equal) = (fit(1.0, true), fit(1e-6, true), fit(1.0, false));
        assert!((w.sigma_a / w_scaled.sigma_a - 1.0).abs() < 1e-9);
        assert!((w.sigma_b / w_scaled.sigma_b - 1.0).abs() < 1e-9);
        assert!(w.sigma_a < 0.8 * equal.sigma_a, "{w:?} {equal:?}");
        assert!(w.sigma_b < 0.8 * equal.sigma_b, "{w:?} {equal:?}");
    }
}
