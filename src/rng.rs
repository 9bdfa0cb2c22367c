//! Small, fast, reproducible random streams (PCG-XSH-RR 32 with SplitMix64 seeding).
//!
//! Every particle draws from its own stream derived from (seed, step, slot), so the result
//! does not depend on how rayon schedules the particles over threads.

/// SplitMix64 finaliser: a good 64-bit mix used to derive stream seeds.
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A PCG32 random stream.
#[derive(Clone, Debug)]
pub struct Rng {
    state: u64,
    inc: u64,
    spare_normal: Option<f64>,
}

impl Rng {
    /// A stream determined by the seed and a list of stream keys (step, slot, purpose...).
    pub fn from_keys(seed: u64, keys: &[u64]) -> Self {
        let mut h = mix64(seed);
        for &k in keys {
            h = mix64(h ^ k.wrapping_mul(0xD6E8_FEB8_6659_FD93));
        }
        let inc = (mix64(h ^ 0xA5A5_A5A5) << 1) | 1;
        let mut rng = Rng {
            state: 0,
            inc,
            spare_normal: None,
        };
        rng.next_u32();
        rng.state = rng.state.wrapping_add(h);
        rng.next_u32();
        rng
    }

    #[inline]
    /// The next 32 random bits.
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }

    /// Uniform in [0, 1) with 53 bits.
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        let hi = (self.next_u32() >> 5) as u64; // 27 bits
        let lo = (self.next_u32() >> 6) as u64; // 26 bits
        ((hi << 26) | lo) as f64 * (1.0 / 9_007_199_254_740_992.0)
    }

    /// Standard normal (Box–Muller, polar form).
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare_normal.take() {
            return z;
        }
        loop {
            let u = 2.0 * self.uniform() - 1.0;
            let v = 2.0 * self.uniform() - 1.0;
            let s = u * u + v * v;
            if s > 0.0 && s < 1.0 {
                let f = (-2.0 * s.ln() / s).sqrt();
                self.spare_normal = Some(v * f);
                return u * f;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let mut a = Rng::from_keys(7, &[1, 2]);
        let mut b = Rng::from_keys(7, &[1, 2]);
        let mut c = Rng::from_keys(7, &[1, 3]);
        let xa: Vec<u32> = (0..8).map(|_| a.next_u32()).collect();
        let xb: Vec<u32> = (0..8).map(|_| b.next_u32()).collect();
        let xc: Vec<u32> = (0..8).map(|_| c.next_u32()).collect();
        assert_eq!(xa, xb);
        assert_ne!(xa, xc);
    }

    #[test]
    fn normal_moments() {
        let mut r = Rng::from_keys(1, &[]);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| r.normal()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.02, "var {var}");
        let u: Vec<f64> = (0..n).map(|_| r.uniform()).collect();
        assert!(u.iter().all(|&x| (0.0..1.0).contains(&x)));
        let um = u.iter().sum::<f64>() / n as f64;
        assert!((um - 0.5).abs() < 0.005);
    }
}
