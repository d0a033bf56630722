//! A small seeded generator (xoshiro256++, seeded by SplitMix64) with uniform and normal draws.
//!
//! Its own code rather than a crate so that a seed gives the same frames on every platform and
//! every version of the project, which the accuracy tests and recorded runs rely on.

/// Deterministic pseudo-random numbers.
#[derive(Debug, Clone)]
pub struct Rng {
    s: [u64; 4],
    spare: Option<f64>,
}

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        let mut x = seed;
        let mut next = || {
            x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        };
        Rng {
            s: [next(), next(), next(), next()],
            spare: None,
        }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// An approximately normal draw with unit variance from a single 64-bit draw (the sum of
    /// three 21-bit uniforms, centred and scaled; tails end at ±3σ). Many times cheaper than
    /// [`Rng::normal`], for per-pixel noise.
    pub fn fast_normal(&mut self) -> f64 {
        let b = self.next_u64();
        let u = |s: u32| ((b >> s) & 0x1F_FFFF) as f64 * (1.0 / (1u64 << 21) as f64);
        (u(0) + u(21) + u(42) - 1.5) * 2.0
    }

    /// Standard normal (Box–Muller, both values used).
    pub fn normal(&mut self) -> f64 {
        if let Some(v) = self.spare.take() {
            return v;
        }
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }
}

/// A uniform in [0, 1) fixed by `seed`, `index` and `salt` alone (SplitMix64 of the three): a
/// draw that does not depend on which other draws were made, so a part of a frame rendered on
/// its own gets the draws the whole frame would give it.
pub fn hashed(seed: u64, index: u64, salt: u64) -> f64 {
    let mut z =
        seed ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ salt.wrapping_mul(0xD1B5_4A32_D192_ED03);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_stream_and_sane_moments() {
        let mut a = Rng::new(42);
        let mut b = Rng::new(42);
        assert_eq!(a.next_u64(), b.next_u64());
        let n = 20000;
        let xs: Vec<f64> = (0..n).map(|_| a.normal()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(
            mean.abs() < 0.03 && (var - 1.0).abs() < 0.05,
            "{mean} {var}"
        );
        let u: Vec<f64> = (0..n).map(|_| a.uniform()).collect();
        assert!(u.iter().all(|v| (0.0..1.0).contains(v)));
    }

    #[test]
    fn hashed_draws_are_uniform_and_differ_by_each_input() {
        let n = 20000;
        let u: Vec<f64> = (0..n).map(|i| hashed(7, i, 0)).collect();
        let mean = u.iter().sum::<f64>() / n as f64;
        assert!(u.iter().all(|v| (0.0..1.0).contains(v)));
        assert!((mean - 0.5).abs() < 0.01, "{mean}");
        let below = u.iter().filter(|&&v| v < 0.1).count() as f64 / n as f64;
        assert!((below - 0.1).abs() < 0.01, "{below}");
        assert_eq!(hashed(7, 3, 1), hashed(7, 3, 1));
        assert_ne!(hashed(7, 3, 1), hashed(8, 3, 1));
        assert_ne!(hashed(7, 3, 1), hashed(7, 4, 1));
        assert_ne!(hashed(7, 3, 1), hashed(7, 3, 2));
    }
}
