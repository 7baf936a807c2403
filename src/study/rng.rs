//! The random numbers of a sampled study: SplitMix64 (Steele, Lea, Flood 2014), one stream per
//! (seed, purpose, point index). gaitlab defines the stream itself, so the points of a seed are
//! the same with every version of every dependency, and a point's values do not depend on how
//! many points the study draws (point k of 100 samples is point k of 1000).

use crate::seeded::SplitMix64;

/// A SplitMix64 stream ([`crate::seeded`]), seeded per point and purpose.
#[derive(Debug, Clone)]
pub struct Rng(SplitMix64);

/// What a stream is for, so that the sampled values and the push directions of one point are
/// independent.
#[derive(Debug, Clone, Copy)]
pub enum Stream {
    Sample = 1,
    PushDirection = 2,
}

impl Rng {
    /// The stream of point `index` for `purpose`, from the study's seed.
    pub fn for_point(seed: u64, purpose: Stream, index: usize) -> Rng {
        let state = seed ^ (purpose as u64).wrapping_mul(0xD1B5_4A32_D192_ED03);
        // Decorrelate neighbouring indices: one mixing step per component.
        Rng(SplitMix64(mix(state
            .wrapping_add(index as u64)
            .wrapping_mul(0x9E37_79B9_7F4A_7C15))))
    }

    /// Uniform in [0, 1): the top 53 bits.
    pub fn uniform(&mut self) -> f64 {
        self.0.next_f64()
    }

    /// Standard normal (Box–Muller, the cosine branch).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform(); // (0, 1]
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// Uniform index in 0..n (n ≥ 1).
    pub fn index(&mut self, n: usize) -> usize {
        ((self.uniform() * n as f64) as usize).min(n.saturating_sub(1))
    }
}

/// The SplitMix64 output function (seeding the per-point streams).
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_reference_values() {
        // SplitMix64 from state 0: the first outputs of the reference implementation
        // (Vigna's splitmix64.c): 0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4, as 53-bit fractions.
        let mut r = Rng(SplitMix64(0));
        let frac = |x: u64| (x >> 11) as f64 / (1u64 << 53) as f64;
        assert_eq!(r.uniform(), frac(0xE220_A839_7B1D_CDAF));
        assert_eq!(r.uniform(), frac(0x6E78_9E6A_A1B9_65F4));
        // The seeding mix is SplitMix64's output function: state 0 advanced once, mixed.
        assert_eq!(mix(0x9E37_79B9_7F4A_7C15), 0xE220_A839_7B1D_CDAF);
    }

    #[test]
    fn uniform_moments() {
        let mut r = Rng::for_point(7, Stream::Sample, 3);
        let n = 20_000;
        let xs: Vec<f64> = (0..n).map(|_| r.uniform()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        // Mean 1/2 and variance 1/12 within a few standard errors.
        assert!((mean - 0.5).abs() < 0.01, "{mean}");
        assert!((var - 1.0 / 12.0).abs() < 0.003, "{var}");
        assert!(xs.iter().all(|x| (0.0..1.0).contains(x)));
        let zs: Vec<f64> = (0..n).map(|_| r.normal()).collect();
        let m = zs.iter().sum::<f64>() / n as f64;
        let v = zs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n as f64;
        assert!(m.abs() < 0.03 && (v - 1.0).abs() < 0.05, "{m} {v}");
    }
}
