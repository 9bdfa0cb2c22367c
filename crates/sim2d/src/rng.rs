//! A small deterministic random number generator: PCG32 (XSH-RR variant, O'Neill 2014) with
//! independent streams, and Box–Muller Gaussians.
//!
//! Every source of noise in the simulator owns one of these, seeded from the user's seed and a
//! fixed stream id, so that e.g. changing the lidar noise never changes the odometry draws.
//! It is separate from the SLAM crate's generator (`src/rng.rs`) for the reason given in
//! [`crate::pose`]: the ground truth shares no code with what it tests.

/// Multiplier of the PCG32 linear congruential step.
const PCG_MULTIPLIER: u64 = 6_364_136_223_846_793_005;

/// The SplitMix64 finaliser: a bijective 64-bit hash used to derive seeds.
pub fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// PCG32 generator with a selectable stream; same `(seed, stream)` → same sequence.
#[derive(Clone, Debug)]
pub struct Pcg32 {
    state: u64,
    increment: u64,
    spare_gaussian: Option<f64>,
}

impl Pcg32 {
    /// A generator for `seed` on stream `stream` (streams with different ids are independent).
    pub fn new(seed: u64, stream: u64) -> Self {
        let mut rng = Self {
            state: 0,
            increment: (splitmix64(stream) << 1) | 1,
            spare_gaussian: None,
        };
        rng.next_u32();
        rng.state = rng.state.wrapping_add(splitmix64(seed));
        rng.next_u32();
        rng
    }

    /// The next uniformly distributed 32-bit value.
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old
            .wrapping_mul(PCG_MULTIPLIER)
            .wrapping_add(self.increment);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }

    /// A uniform draw in `[0, 1)` with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        let hi = u64::from(self.next_u32()) << 21;
        let lo = u64::from(self.next_u32()) >> 11;
        ((hi | lo) as f64) * (1.0 / (1u64 << 53) as f64)
    }

    /// A standard normal draw (Box–Muller; the second value of each pair is kept for the next
    /// call).
    pub fn gaussian(&mut self) -> f64 {
        if let Some(z) = self.spare_gaussian.take() {
            return z;
        }
        // 1 - u lies in (0, 1], so the logarithm is finite.
        let radius = (-2.0 * (1.0 - self.uniform()).ln()).sqrt();
        let angle = 2.0 * std::f64::consts::PI * self.uniform();
        let (s, c) = angle.sin_cos();
        self.spare_gaussian = Some(radius * s);
        radius * c
    }

    /// A normal draw with standard deviation `std` (0 gives exactly 0 without consuming a draw).
    pub fn normal(&mut self, std: f64) -> f64 {
        if std == 0.0 {
            0.0
        } else {
            std * self.gaussian()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_sequence_and_streams_differ() {
        let mut a = Pcg32::new(7, 1);
        let mut b = Pcg32::new(7, 1);
        let mut c = Pcg32::new(7, 2);
        let mut d = Pcg32::new(8, 1);
        let va: Vec<u32> = (0..16).map(|_| a.next_u32()).collect();
        let vb: Vec<u32> = (0..16).map(|_| b.next_u32()).collect();
        let vc: Vec<u32> = (0..16).map(|_| c.next_u32()).collect();
        let vd: Vec<u32> = (0..16).map(|_| d.next_u32()).collect();
        assert_eq!(va, vb);
        assert_ne!(va, vc);
        assert_ne!(va, vd);
    }

    #[test]
    fn gaussian_moments() {
        let mut rng = Pcg32::new(1, 0);
        let n = 200_000;
        let draws: Vec<f64> = (0..n).map(|_| rng.gaussian()).collect();
        let mean = draws.iter().sum::<f64>() / n as f64;
        let var = draws.iter().map(|z| (z - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.01, "variance {var}");
        let u = (0..n).map(|_| rng.uniform()).sum::<f64>() / n as f64;
        assert!((u - 0.5).abs() < 0.005);
    }
}
