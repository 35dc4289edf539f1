//! The project's one seeded pseudorandom generator, shared by both halves: the sweeps of the
//! mechanics library draw their uniform samples from it, the simulator its FT noise and the
//! fault-injection suite its fault times.
//!
//! Written out here (a dozen lines) rather than pulled from a crate so the stream is fixed by
//! this file alone: equal seeds give bit-identical sweeps and runs on every build. There is no
//! global state; every use names its seed.

/// The SplitMix64 generator (Steele, Lea & Flood, "Fast splittable pseudorandom number
/// generators", OOPSLA 2014; the version of Vigna's `splitmix64.c`, also the JDK's
/// `SplittableRandom`): a 64-bit counter advanced by the golden-ratio increment
/// `0x9E3779B97F4A7C15`, each output a bijective mix of the counter. Small, fast, and fully
/// determined by its seed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator whose first output mixes `seed + 0x9E3779B97F4A7C15`.
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The next 64 uniformly distributed bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform number in `[0, 1)`: the top 53 bits of [`SplitMix64::next_u64`] times 2⁻⁵³.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * UNIT
    }

    /// A uniform number in `(0, 1]` with 53 random bits (never 0, so its logarithm is finite).
    pub fn next_f64_open_closed(&mut self) -> f64 {
        // The top 53 bits as an integer in [0, 2^53), shifted to (0, 2^53]; exact in f64.
        ((self.next_u64() >> 11) + 1) as f64 * UNIT
    }
}

/// 2⁻⁵³: one step of the 53-bit uniform grid.
const UNIT: f64 = 1.0 / (1u64 << 53) as f64;

/// A deterministic standard-normal generator: [`SplitMix64`] plus Box–Muller.
#[derive(Debug, Clone)]
pub struct GaussianRng {
    uniform: SplitMix64,
    /// The second value of the last Box–Muller pair, not yet handed out.
    spare: Option<f64>,
}

impl GaussianRng {
    /// A generator seeded with `seed` (e.g. `ft_sensor.seed` of a simulated world).
    pub fn new(seed: u64) -> Self {
        Self {
            uniform: SplitMix64::new(seed),
            spare: None,
        }
    }

    /// The next SplitMix64 output of the underlying stream.
    pub fn next_u64(&mut self) -> u64 {
        self.uniform.next_u64()
    }

    /// A standard-normal sample (Box–Muller; the pair's second value is kept for the next call).
    pub fn standard_normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let u1 = self.uniform.next_f64_open_closed();
        let u2 = self.uniform.next_f64_open_closed();
        let radius = (-2.0 * u1.ln()).sqrt();
        let angle = std::f64::consts::TAU * u2;
        self.spare = Some(radius * angle.sin());
        radius * angle.cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_matches_the_reference_streams() {
        // Reference values of Vigna's splitmix64.c, seeds 0 and 1234567.
        let mut rng = SplitMix64::new(0);
        assert_eq!(rng.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(rng.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(rng.next_u64(), 0x06C4_5D18_8009_454F);
        let mut rng = SplitMix64::new(1_234_567);
        let got: Vec<u64> = (0..5).map(|_| rng.next_u64()).collect();
        assert_eq!(
            got,
            [
                6_457_827_717_110_365_317,
                3_203_168_211_198_807_973,
                9_817_491_932_198_370_423,
                4_593_380_528_125_082_431,
                16_408_922_859_458_223_821,
            ]
        );
    }

    #[test]
    fn uniform_draws_stay_in_their_intervals() {
        let mut rng = SplitMix64::new(7);
        for _ in 0..1000 {
            let u = rng.next_f64();
            assert!((0.0..1.0).contains(&u), "{u}");
            let v = rng.next_f64_open_closed();
            assert!(v > 0.0 && v <= 1.0, "{v}");
        }
    }

    #[test]
    fn normals_have_zero_mean_and_unit_variance() {
        let mut rng = GaussianRng::new(42);
        let n = 200_000;
        let samples: Vec<f64> = (0..n).map(|_| rng.standard_normal()).collect();
        let mean = samples.iter().sum::<f64>() / f64::from(n);
        let var = samples.iter().map(|z| (z - mean).powi(2)).sum::<f64>() / f64::from(n);
        // Standard error of the mean is 1/sqrt(n) ≈ 0.0022; of the variance ≈ sqrt(2/n) ≈ 0.0032.
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.015, "variance {var}");
        let within_one = samples.iter().filter(|z| z.abs() < 1.0).count();
        let fraction = within_one as f64 / f64::from(n);
        assert!((fraction - 0.6827).abs() < 0.005, "P(|z| < 1) = {fraction}");
    }

    #[test]
    fn equal_seeds_give_equal_streams() {
        let mut a = GaussianRng::new(7);
        let mut b = GaussianRng::new(7);
        for _ in 0..100 {
            assert_eq!(a.standard_normal().to_bits(), b.standard_normal().to_bits());
        }
        let mut c = GaussianRng::new(8);
        assert_ne!(a.standard_normal().to_bits(), c.standard_normal().to_bits());
    }
}
