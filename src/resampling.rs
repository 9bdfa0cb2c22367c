//! Resampling: systematic, residual and multinomial; the effective sample size N_e (eq. 2) and
//! the sample variance SV that resampling adds (eq. 3).

use crate::rng::Rng;

/// Which resampler to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Resampler {
    /// One uniform offset, N evenly spaced pointers (low variance).
    Systematic,
    /// ⌊N·w⌋ deterministic copies, the rest multinomial on the residuals (low variance).
    Residual,
    /// N independent draws (the simple particle filter's resampler; highest variance).
    Multinomial,
}

impl Resampler {
    /// The resampler named `systematic`, `residual` or `multinomial`; `None` otherwise.
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "systematic" => Some(Self::Systematic),
            "residual" => Some(Self::Residual),
            "multinomial" => Some(Self::Multinomial),
            _ => None,
        }
    }

    /// The resampler's name, as `parse` reads it.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Systematic => "systematic",
            Self::Residual => "residual",
            Self::Multinomial => "multinomial",
        }
    }
}

/// `N_e = 1 / Σ w²` for normalised weights (eq. 2).
pub fn effective_sample_size(weights: &[f64]) -> f64 {
    1.0 / weights.iter().map(|w| w * w).sum::<f64>()
}

/// `SV = (1/N) Σ_m (n_m − N·w_m)²` with `n_m` the copies particle m received (eq. 3).
pub fn sample_variance(weights: &[f64], parents: &[usize]) -> f64 {
    let n = weights.len();
    let mut counts = vec![0usize; n];
    for &p in parents {
        counts[p] += 1;
    }
    let nf = parents.len() as f64;
    counts
        .iter()
        .zip(weights)
        .map(|(&c, &w)| (c as f64 - nf * w).powi(2))
        .sum::<f64>()
        / n as f64
}

fn cumulative(weights: &[f64]) -> Vec<f64> {
    let mut acc = 0.0;
    let mut c: Vec<f64> = weights
        .iter()
        .map(|w| {
            acc += w;
            acc
        })
        .collect();
    if let Some(last) = c.last_mut() {
        *last = f64::INFINITY; // guard against rounding at the top end
    }
    c
}

fn multinomial(weights: &[f64], n: usize, rng: &mut Rng) -> Vec<usize> {
    let total: f64 = weights.iter().sum();
    let cum = cumulative(weights);
    let mut out: Vec<usize> = (0..n)
        .map(|_| {
            let u = rng.uniform() * total;
            cum.partition_point(|&c| c <= u).min(weights.len() - 1)
        })
        .collect();
    out.sort_unstable();
    out
}

/// Parent index of each of the `n` new particles, in increasing order. `weights` must be
/// non-negative with a positive sum (normalised or not).
pub fn resample(weights: &[f64], n: usize, kind: Resampler, rng: &mut Rng) -> Vec<usize> {
    assert!(!weights.is_empty());
    match kind {
        Resampler::Multinomial => multinomial(weights, n, rng),
        Resampler::Systematic => {
            let total: f64 = weights.iter().sum();
            let step = total / n as f64;
            let mut u = rng.uniform() * step;
            let mut out = Vec::with_capacity(n);
            let mut acc = weights[0];
            let mut i = 0;
            for _ in 0..n {
                while u >= acc && i + 1 < weights.len() {
                    i += 1;
                    acc += weights[i];
                }
                out.push(i);
                u += step;
            }
            out
        }
        Resampler::Residual => {
            let total: f64 = weights.iter().sum();
            let mut out = Vec::with_capacity(n);
            let mut residual = Vec::with_capacity(weights.len());
            for (i, w) in weights.iter().enumerate() {
                let expected = n as f64 * w / total;
                let copies = expected.floor() as usize;
                out.extend(std::iter::repeat_n(i, copies));
                residual.push(expected - copies as f64);
            }
            let rest = n - out.len();
            if rest > 0 {
                out.extend(multinomial(&residual, rest, rng));
            }
            out.sort_unstable();
            out
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn random_weights(rng: &mut Rng, n: usize) -> Vec<f64> {
        let w: Vec<f64> = (0..n).map(|_| (3.0 * rng.normal()).exp()).collect();
        let s: f64 = w.iter().sum();
        w.into_iter().map(|x| x / s).collect()
    }

    #[test]
    fn every_resampler_returns_n_valid_parents() {
        let mut rng = Rng::from_keys(5, &[]);
        for kind in [
            Resampler::Systematic,
            Resampler::Residual,
            Resampler::Multinomial,
        ] {
            let w = random_weights(&mut rng, 30);
            let p = resample(&w, 30, kind, &mut rng);
            assert_eq!(p.len(), 30);
            assert!(p.windows(2).all(|a| a[0] <= a[1]));
            assert!(p.iter().all(|&i| i < 30));
        }
        // A single heavy particle takes every slot.
        let mut w = vec![0.0; 10];
        w[3] = 1.0;
        for kind in [
            Resampler::Systematic,
            Resampler::Residual,
            Resampler::Multinomial,
        ] {
            assert_eq!(resample(&w, 10, kind, &mut rng), vec![3; 10]);
        }
    }

    #[test]
    fn systematic_sv_below_multinomial() {
        let mut rng = Rng::from_keys(11, &[]);
        let (mut sys, mut res, mut mul) = (0.0, 0.0, 0.0);
        let trials = 500;
        for _ in 0..trials {
            let w = random_weights(&mut rng, 30);
            sys += sample_variance(&w, &resample(&w, 30, Resampler::Systematic, &mut rng));
            res += sample_variance(&w, &resample(&w, 30, Resampler::Residual, &mut rng));
            mul += sample_variance(&w, &resample(&w, 30, Resampler::Multinomial, &mut rng));
        }
        assert!(sys < 0.5 * mul, "systematic {sys} vs multinomial {mul}");
        assert!(res < mul, "residual {res} vs multinomial {mul}");
        // Systematic copies are within one of N·w: SV < 1.
        assert!(sys / (trials as f64) < 1.0);
    }

    #[test]
    fn effective_sample_size_by_hand() {
        assert!((effective_sample_size(&[0.25; 4]) - 4.0).abs() < 1e-12);
        assert!((effective_sample_size(&[1.0, 0.0, 0.0]) - 1.0).abs() < 1e-12);
        assert!((effective_sample_size(&[0.5, 0.5, 0.0]) - 2.0).abs() < 1e-12);
    }
}
