//! Fusion of wheel odometry and edge estimates over the edge-relative state: distance to the
//! followed edge `e`, skew `psi` (CCW positive) and distance to the edge ahead `s`.
//!
//! `Kalman` predicts with each tick's wheel displacements and updates with every accepted
//! estimate; refused frames skip the update. `Off` reproduces the paper: the state is the last
//! raw estimate, and only the distance ahead is carried on odometry between fixes (the paper
//! stops on it).

use planner_sdk::math::{Matrix3, Real, Vector3};
use planner_sdk::{EdgeEstimate, EdgeSide};

/// The edge-relative state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeState {
    /// Distance to the followed edge, m.
    pub e: Real,
    /// Skew, radians.
    pub psi: Real,
    /// Distance to the edge ahead, m.
    pub s: Real,
}

/// Noise figures of the filter, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Noise {
    /// Odometry: fraction of the distance driven (slip) as 1 σ.
    pub slip: Real,
    /// Heading noise per metre driven, radians.
    pub heading_per_m: Real,
    /// Measurement σ of the distance to the edge, m.
    pub edge: Real,
    /// Measurement σ of the skew, radians.
    pub skew: Real,
    /// Measurement σ of the distance ahead, m.
    pub ahead: Real,
}

impl Default for Noise {
    fn default() -> Self {
        Noise {
            slip: 0.01,
            heading_per_m: 0.01,
            edge: 0.001,
            skew: 0.05f64.to_radians(),
            ahead: 0.008,
        }
    }
}

/// The fusion filter.
#[derive(Debug, Clone)]
pub struct Fusion {
    kalman: bool,
    side: Real,
    x: EdgeState,
    p: Matrix3,
    noise: Noise,
}

impl Fusion {
    /// A filter for an edge on `side`, starting at `x` with 1 σ uncertainties `sigma`.
    pub fn new(kalman: bool, side: EdgeSide, x: EdgeState, sigma: Vector3, noise: Noise) -> Self {
        Fusion {
            kalman,
            side: side.sign(),
            x,
            p: Matrix3::from_diagonal(&sigma.component_mul(&sigma)),
            noise,
        }
    }

    /// The state now.
    pub fn state(&self) -> EdgeState {
        self.x
    }

    /// 1 σ of e, psi, s.
    pub fn sigma(&self) -> Vector3 {
        Vector3::new(
            self.p[(0, 0)].sqrt(),
            self.p[(1, 1)].sqrt(),
            self.p[(2, 2)].sqrt(),
        )
    }

    /// Moves the state by one tick of odometry: left and right wheel displacements, m, on a
    /// base of `track` m.
    pub fn predict(&mut self, dl: Real, dr: Real, track: Real) {
        let ds = 0.5 * (dl + dr);
        let dpsi = (dr - dl) / track;
        let mid = self.x.psi + 0.5 * dpsi;
        // Turning left (CCW) away from a right edge increases the distance to it.
        let de = -self.side * ds * mid.sin();
        self.x.e += de;
        self.x.s -= ds * mid.cos();
        self.x.psi += dpsi;
        if !self.kalman {
            return;
        }
        let f = Matrix3::new(
            1.0,
            -self.side * ds * mid.cos(),
            0.0, //
            0.0,
            1.0,
            0.0, //
            0.0,
            ds * mid.sin(),
            1.0,
        );
        let n = &self.noise;
        let q_ds = (n.slip * ds).powi(2);
        let q = Matrix3::new(
            q_ds * mid.sin().powi(2),
            0.0,
            0.0, //
            0.0,
            (n.heading_per_m * ds.abs()).powi(2) + (n.slip * dpsi).powi(2),
            0.0, //
            0.0,
            0.0,
            q_ds * mid.cos().powi(2),
        );
        self.p = f * self.p * f.transpose() + q;
    }

    /// Takes in an accepted estimate.
    pub fn update(&mut self, est: &EdgeEstimate) {
        if !self.kalman {
            self.x.e = est.parallel_distance;
            self.x.psi = est.skew;
            if let Some(d) = est.perpendicular_distance {
                self.x.s = d;
            }
            return;
        }
        let n = self.noise;
        // Each estimate weighs as much as its own fit says it can (a far edge's fit is looser).
        let q = &est.quality;
        self.scalar_update(
            0,
            est.parallel_distance,
            n.edge.max(q.line_residual / 4.0).max(q.parallel_sigma),
        );
        self.scalar_update(1, est.skew, n.skew.max(q.skew_sigma));
        if let Some(d) = est.perpendicular_distance {
            self.scalar_update(2, d, n.ahead);
        }
    }

    fn scalar_update(&mut self, i: usize, z: Real, sigma: Real) {
        let x = Vector3::new(self.x.e, self.x.psi, self.x.s);
        let innovation = z - x[i];
        let s = self.p[(i, i)] + sigma * sigma;
        let k = self.p.column(i) / s;
        let x = x + k * innovation;
        let mut h = Vector3::zeros();
        h[i] = 1.0;
        self.p = (Matrix3::identity() - k * h.transpose()) * self.p;
        self.x = EdgeState {
            e: x[0],
            psi: x[1],
            s: x[2],
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use planner_sdk::EstimateQuality;

    fn est(e: Real, psi: Real) -> EdgeEstimate {
        EdgeEstimate {
            edge_side: EdgeSide::Right,
            parallel_distance: e,
            skew: psi,
            perpendicular_distance: None,
            quality: EstimateQuality::default(),
        }
    }

    #[test]
    fn prediction_follows_the_geometry() {
        let x = EdgeState {
            e: 0.2,
            psi: 0.1,
            s: 1.0,
        };
        let mut f = Fusion::new(
            true,
            EdgeSide::Right,
            x,
            Vector3::new(0.01, 0.01, 0.01),
            Noise::default(),
        );
        f.predict(0.1, 0.1, 0.2);
        // 0.1 m at 0.1 rad to the left of a right edge: 0.1·sin(0.1) further from it.
        assert!((f.state().e - (0.2 + 0.1 * 0.1f64.sin())).abs() < 1e-12);
        assert!((f.state().s - (1.0 - 0.1 * 0.1f64.cos())).abs() < 1e-12);
        let mut g = Fusion::new(
            true,
            EdgeSide::Left,
            x,
            Vector3::new(0.01, 0.01, 0.01),
            Noise::default(),
        );
        g.predict(0.1, 0.1, 0.2);
        assert!((g.state().e - (0.2 - 0.1 * 0.1f64.sin())).abs() < 1e-12);
    }

    #[test]
    /// An estimate whose own fit is loose moves the state less than a tight one.
    fn a_loose_estimate_weighs_less_than_a_tight_one() {
        let x = EdgeState {
            e: 0.25,
            psi: 0.0,
            s: 1.0,
        };
        let pull = |sigma: Real| {
            let mut f = Fusion::new(
                true,
                EdgeSide::Right,
                x,
                Vector3::new(0.02, 0.02, 0.05),
                Noise::default(),
            );
            let mut e = est(0.2, 0.0);
            e.quality.parallel_sigma = sigma;
            f.update(&e);
            0.25 - f.state().e
        };
        let (tight, loose) = (pull(0.001), pull(0.03));
        assert!(tight > 0.045 && loose < 0.025, "{tight} {loose}");
    }

    #[test]
    fn updates_pull_towards_measurements_and_shrink_uncertainty() {
        let x = EdgeState {
            e: 0.25,
            psi: 0.0,
            s: 1.0,
        };
        let mut f = Fusion::new(
            true,
            EdgeSide::Right,
            x,
            Vector3::new(0.02, 0.02, 0.05),
            Noise::default(),
        );
        let before = f.sigma();
        for _ in 0..20 {
            f.predict(0.004, 0.004, 0.2);
            f.update(&est(0.2, 0.0));
        }
        assert!((f.state().e - 0.2).abs() < 1e-3, "{:?}", f.state());
        assert!(f.sigma()[0] < before[0] / 5.0);
        // Off: the raw estimate, as the paper.
        let mut o = Fusion::new(
            false,
            EdgeSide::Right,
            x,
            Vector3::new(0.02, 0.02, 0.05),
            Noise::default(),
        );
        o.update(&est(0.21, 0.01));
        assert_eq!(o.state().e, 0.21);
    }
}
