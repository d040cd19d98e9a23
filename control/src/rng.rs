//! A small deterministic generator (SplitMix64): the same seed gives the same numbers on every
//! machine and thread, which is what seeded stones, sensor noise and study samples need. Not
//! for cryptography.

/// SplitMix64 (Steele, Lea and Flood 2014), with uniform and normal samples.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct SplitMix(u64);

impl SplitMix {
    /// A generator from `seed`.
    pub fn new(seed: u64) -> Self {
        SplitMix(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1), 53 bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Standard normal (Box-Muller; one of the pair, so each call costs two uniforms).
    pub fn normal(&mut self) -> f64 {
        // 1 - u is in (0, 1]: the logarithm stays finite.
        let u = 1.0 - self.uniform();
        let v = self.uniform();
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// A seed for item `index` of a stream seeded `seed`: independent streams for runs of one
/// study, whatever order or machine they run on.
pub fn derive(seed: u64, index: u64) -> u64 {
    let mut g = SplitMix(seed ^ index.wrapping_mul(0xD1B5_4A32_D192_ED03));
    g.next_u64()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_samples_have_unit_variance_and_zero_mean() {
        let mut g = SplitMix::new(7);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| g.normal()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        // Standard errors: 1/sqrt(n) = 0.0022 for the mean, sqrt(2/n) = 0.0032 for the variance.
        assert!(mean.abs() < 0.01, "{mean}");
        assert!((var - 1.0).abs() < 0.015, "{var}");
    }

    #[test]
    fn the_same_seed_gives_the_same_stream() {
        let a: Vec<u64> = (0..5)
            .map({
                let mut g = SplitMix::new(3);
                move |_| g.next_u64()
            })
            .collect();
        let b: Vec<u64> = (0..5)
            .map({
                let mut g = SplitMix::new(3);
                move |_| g.next_u64()
            })
            .collect();
        assert_eq!(a, b);
        assert_ne!(derive(1, 0), derive(1, 1));
    }
}
