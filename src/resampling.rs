//! Resampling: when each filter resamples ([`ResamplingPolicy`], docs/ALGORITHM.md, "The three
//! filters", F3), the resamplers (systematic, residual and multinomial), the effective sample
//! size N_e (eq. 2), the sample variance SV that resampling adds (eq. 3), and the replacement of
//! the particle set by the drawn children, which copies map tile pointers, never grids (F4).

use crate::config::Method;
use crate::particle::Particle;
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

/// When and how a filter resamples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ResamplingPolicy {
    /// Resample only when `N_e < threshold · N`; otherwise at every processed scan.
    pub adaptive: bool,
    /// The resampler that draws the parents.
    pub resampler: Resampler,
    /// The adaptive threshold, a fraction of the particle count (`resample_threshold`).
    pub threshold: f64,
}

impl ResamplingPolicy {
    /// The policy of `method`: `rbpf` resamples multinomially at every processed scan;
    /// `gmapping` adaptively with `resampler`; `fusion` too when F3 (`fused_resampling`) is on,
    /// else as `rbpf`.
    pub fn of(
        method: Method,
        fused_resampling: bool,
        resampler: Resampler,
        threshold: f64,
    ) -> Self {
        let (adaptive, resampler) = match method {
            Method::Rbpf => (false, Resampler::Multinomial),
            Method::Gmapping => (true, resampler),
            Method::Fusion if fused_resampling => (true, resampler),
            Method::Fusion => (false, Resampler::Multinomial),
        };
        Self {
            adaptive,
            resampler,
            threshold,
        }
    }

    /// Whether a set of `n` particles whose effective sample size is `n_eff` is resampled.
    pub fn is_due(&self, n_eff: f64, n: usize) -> bool {
        !self.adaptive || n_eff < self.threshold * n as f64
    }

    /// The resampling of one processed scan, for the normalised `weights` whose effective
    /// sample size is `n_eff`. The parents are drawn (from `rng`) even when no resampling is
    /// due, so that its sample variance is reported either way.
    pub fn decide(&self, weights: &[f64], n_eff: f64, rng: &mut Rng) -> ResamplingDecision {
        let n = weights.len();
        let due = self.is_due(n_eff, n);
        let parents = resample(weights, n, self.resampler, rng);
        let sample_variance = sample_variance(weights, &parents);
        ResamplingDecision {
            parents,
            sample_variance,
            due,
        }
    }
}

/// What [`ResamplingPolicy::decide`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct ResamplingDecision {
    /// The parent of each new particle, in increasing order.
    pub parents: Vec<usize>,
    /// The sample variance of these parents (eq. 3).
    pub sample_variance: f64,
    /// Whether the particle set is to be replaced by these children.
    pub due: bool,
}

/// Replaces the particle set by the children of `parents` (sorted), moving each parent's
/// last child so that a particle that survives once keeps its tiles unshared. The children's
/// log weights start at 0; their path log weights are the parents'.
pub fn apply_resampling(particles: &mut Vec<Particle>, parents: &[usize]) {
    let mut remaining = vec![0usize; particles.len()];
    for &p in parents {
        remaining[p] += 1;
    }
    let mut old: Vec<Option<Particle>> = std::mem::take(particles).into_iter().map(Some).collect();
    let mut next = Vec::with_capacity(parents.len());
    for &p in parents {
        remaining[p] -= 1;
        let mut child = if remaining[p] == 0 {
            old[p].take().expect("parent used after its last child")
        } else {
            old[p].as_ref().expect("parent present").clone()
        };
        child.log_weight = 0.0;
        next.push(child);
    }
    drop(old);
    *particles = next;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::OccupancyGrid;
    use crate::pose::Pose2;
    use crate::trajectory::ParticlePath;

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

    #[test]
    fn each_filter_resamples_by_its_policy() {
        let sys = Resampler::Systematic;
        let rbpf = ResamplingPolicy::of(Method::Rbpf, true, sys, 0.5);
        assert_eq!(
            (rbpf.adaptive, rbpf.resampler),
            (false, Resampler::Multinomial)
        );
        let gmapping = ResamplingPolicy::of(Method::Gmapping, false, sys, 0.5);
        assert_eq!((gmapping.adaptive, gmapping.resampler), (true, sys));
        let f3 = ResamplingPolicy::of(Method::Fusion, true, Resampler::Residual, 0.5);
        assert_eq!((f3.adaptive, f3.resampler), (true, Resampler::Residual));
        let no_f3 = ResamplingPolicy::of(Method::Fusion, false, sys, 0.5);
        assert_eq!(
            (no_f3.adaptive, no_f3.resampler),
            (false, Resampler::Multinomial)
        );
        // Adaptive: due below threshold · N only; otherwise always due.
        assert!(gmapping.is_due(4.9, 10) && !gmapping.is_due(5.0, 10));
        assert!(rbpf.is_due(10.0, 10));
        // The parents are drawn and their SV reported even when no resampling is due.
        let w = [0.25; 4];
        let d = gmapping.decide(&w, 4.0, &mut Rng::from_keys(3, &[]));
        assert!(!d.due);
        assert_eq!(d.parents, vec![0, 1, 2, 3]);
        assert_eq!(d.sample_variance, 0.0);
    }

    #[test]
    fn resampled_children_share_their_parents_tiles() {
        let mut grid = OccupancyGrid::new(0.05, 0.25);
        grid.trace_beam((0.0, 0.0), (2.0, 0.0), true);
        let particle = |x: f64| Particle {
            pose: Pose2::new(x, 0.0, 0.0),
            log_weight: -x,
            path_log_weight: -x,
            grid: grid.clone(),
            path: ParticlePath::default(),
        };
        let mut set = vec![particle(0.0), particle(1.0), particle(2.0)];
        apply_resampling(&mut set, &[0, 0, 2]);
        let xs: Vec<f64> = set.iter().map(|p| p.pose.x).collect();
        assert_eq!(xs, [0.0, 0.0, 2.0]);
        assert!(set.iter().all(|p| p.log_weight == 0.0));
        assert_eq!(set[2].path_log_weight, -2.0);
        // Every child holds the same tiles as its parent did: pointers were copied.
        let tiles: Vec<Vec<usize>> = set
            .iter()
            .map(|p| p.grid.tile_addresses().collect())
            .collect();
        assert_eq!(tiles[0], tiles[1]);
        assert_eq!(tiles[0], grid.tile_addresses().collect::<Vec<_>>());
    }
}
