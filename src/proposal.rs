//! Each particle's proposal draw ([`Proposal::draw`]) for the three filters, with the K-sample
//! fused proposal (docs/ALGORITHM.md, "The three filters", F1, eq. 5–6) and the fused weight
//! (F2, eq. 7).
//!
//! `rbpf` takes the motion model's sample; `gmapping` scan-matches from it and takes the match
//! (the sample when the match fails); `fusion` then fits a Gaussian to K poses around the match:
//! around the scan-matched pose x̂ a small grid of K poses `x_j` is evaluated with
//! `log τ_j = ℓ(z | m, x_j) + log p(x_j | x_{t−1}, u_t)`. Everything is kept in log space:
//! `log η = logsumexp(log τ)`, the normalised weights `τ_j/η` give the mean μ and covariance Σ
//! (angles as wrapped differences from x̂), and the new pose is drawn from `N(μ, Σ)`.
//! The fused weight factor is `η/N_e = Σ τ_j² / Σ τ_j` with `N_e = (Σ τ)² / Σ τ²`.

use nalgebra::{Matrix3, Vector3};

use crate::config::{Method, SlamConfig};
use crate::laser::PreparedScan;
use crate::likelihood::{evaluate_robot_pose, BeamEvaluation, BeamModel, BeamModelParams};
use crate::motion_model::OdometryMotionModel;
use crate::particle::Particle;
use crate::pose::{wrap_angle, Pose2};
use crate::rng::Rng;
use crate::scan_matcher::{match_scan, MatchResult, MatcherParams};

/// Offsets `(dx, dy, dθ)` of the K sample poses around x̂ (world axes, metres, radians).
#[derive(Clone, Debug)]
pub struct SampleGrid {
    /// The offsets, θ varying fastest, then y, then x.
    pub offsets: Vec<[f64; 3]>,
}

impl SampleGrid {
    /// ±`range_xy` by `step_xy` in x and y, ±`range_theta` by `step_theta` in θ
    /// (GMapping's llsamplerange/llsamplestep/lasamplerange/lasamplestep). A zero range or step
    /// keeps that axis at 0. The defaults give 3×3×3 = 27 poses.
    pub fn new(range_xy: f64, step_xy: f64, range_theta: f64, step_theta: f64) -> Self {
        fn axis(range: f64, step: f64) -> Vec<f64> {
            if range <= 0.0 || step <= 0.0 {
                return vec![0.0];
            }
            let n = (range / step + 1e-9).floor() as i64;
            (-n..=n).map(|i| i as f64 * step).collect()
        }
        let xs = axis(range_xy, step_xy);
        let ts = axis(range_theta, step_theta);
        let mut offsets = Vec::with_capacity(xs.len() * xs.len() * ts.len());
        for &dx in &xs {
            for &dy in &xs {
                for &dt in &ts {
                    offsets.push([dx, dy, dt]);
                }
            }
        }
        Self { offsets }
    }

    /// Number of sample poses K.
    pub fn len(&self) -> usize {
        self.offsets.len()
    }

    /// Whether the grid has no pose (never, for a valid configuration).
    pub fn is_empty(&self) -> bool {
        self.offsets.is_empty()
    }

    /// The sample poses around `center`.
    pub fn poses_around(&self, center: &Pose2) -> impl Iterator<Item = Pose2> + '_ {
        let c = *center;
        self.offsets
            .iter()
            .map(move |o| Pose2::new(c.x + o[0], c.y + o[1], c.theta + o[2]))
    }
}

/// `log Σ exp(v)`, stable.
pub fn log_sum_exp(values: impl Iterator<Item = f64> + Clone) -> f64 {
    let m = values.clone().fold(f64::NEG_INFINITY, f64::max);
    if !m.is_finite() {
        return m;
    }
    m + values.map(|v| (v - m).exp()).sum::<f64>().ln()
}

/// The Gaussian fitted to the τ-weighted samples, with the fused-weight statistics.
#[derive(Clone, Debug)]
pub struct FusedGaussian {
    /// Weighted mean μ.
    pub mean: Pose2,
    /// Weighted covariance Σ over (x m, y m, θ rad).
    pub covariance: Matrix3<f64>,
    /// `log η = log Σ τ_j` (eq. 6).
    pub log_eta: f64,
    /// `log Σ τ_j²`.
    pub log_sum_tau_sq: f64,
}

impl FusedGaussian {
    /// Effective number of sample points, `(Σ τ)² / Σ τ²`, in [1, K].
    pub fn sample_n_eff(&self) -> f64 {
        (2.0 * self.log_eta - self.log_sum_tau_sq).exp()
    }

    /// `log(η / N_e) = log(Σ τ² / Σ τ)`: the fused weight factor of F2 (eq. 7).
    pub fn log_fused_weight(&self) -> f64 {
        self.log_sum_tau_sq - self.log_eta
    }

    /// Draws a pose from `N(μ, Σ)`; `regularisation` (variances added to the diagonal:
    /// m², m², rad²) keeps a near-singular Σ drawable.
    pub fn draw(&self, regularisation: [f64; 3], rng: &mut Rng) -> Pose2 {
        let cov = self.covariance + Matrix3::from_diagonal(&Vector3::from(regularisation));
        let z = Vector3::new(rng.normal(), rng.normal(), rng.normal());
        let d = match cov.cholesky() {
            Some(ch) => ch.l() * z,
            None => Vector3::new(
                cov[(0, 0)].max(0.0).sqrt() * z[0],
                cov[(1, 1)].max(0.0).sqrt() * z[1],
                cov[(2, 2)].max(0.0).sqrt() * z[2],
            ),
        };
        Pose2::new(
            self.mean.x + d[0],
            self.mean.y + d[1],
            self.mean.theta + d[2],
        )
    }
}

/// Fits the Gaussian of eq. 5 to samples and their `log τ`. `center` (x̂) is the reference
/// for wrapping angle differences. Returns `None` when every τ is zero.
pub fn fuse_samples(center: &Pose2, samples: &[Pose2], log_tau: &[f64]) -> Option<FusedGaussian> {
    debug_assert_eq!(samples.len(), log_tau.len());
    let log_eta = log_sum_exp(log_tau.iter().copied());
    if !log_eta.is_finite() {
        return None;
    }
    let log_sum_tau_sq = log_sum_exp(log_tau.iter().map(|l| 2.0 * l));
    let weights: Vec<f64> = log_tau.iter().map(|l| (l - log_eta).exp()).collect();
    let diffs: Vec<Vector3<f64>> = samples
        .iter()
        .map(|s| {
            Vector3::new(
                s.x - center.x,
                s.y - center.y,
                wrap_angle(s.theta - center.theta),
            )
        })
        .collect();
    let mut mean = Vector3::zeros();
    for (w, d) in weights.iter().zip(&diffs) {
        mean += *w * d;
    }
    let mut cov = Matrix3::zeros();
    for (w, d) in weights.iter().zip(&diffs) {
        let e = d - mean;
        cov += *w * e * e.transpose();
    }
    Some(FusedGaussian {
        mean: Pose2::new(
            center.x + mean[0],
            center.y + mean[1],
            center.theta + mean[2],
        ),
        covariance: cov,
        log_eta,
        log_sum_tau_sq,
    })
}

/// What one particle's proposal gives: its new pose and weight increment, and what the
/// diagnostics report of it.
pub struct ProposalOutcome {
    /// The particle's new pose (map frame).
    pub pose: Pose2,
    /// Its log weight increment, tempered.
    pub log_weight_increment: f64,
    /// Matcher score of the match (of the pose taken, for `rbpf`).
    pub score: f64,
    /// Likelihood beams that matched the map.
    pub matched: usize,
    /// Whether the scan match failed (score ≤ min_score).
    pub failed: bool,
    /// Effective number of fused-proposal sample points (0 unless the fused Gaussian was fitted).
    pub proposal_n_eff: f64,
}

impl ProposalOutcome {
    /// The particle takes `pose`, weighted by the likelihood `ev` there (tempered by `gain`).
    fn at(pose: Pose2, ev: &BeamEvaluation, gain: f64) -> Self {
        Self {
            pose,
            log_weight_increment: gain * ev.log_likelihood,
            score: ev.score,
            matched: ev.matched,
            failed: false,
            proposal_n_eff: 0.0,
        }
    }
}

/// Everything a particle's proposal draw needs besides the particle, the scan and the motion.
#[derive(Clone, Debug)]
pub struct Proposal {
    /// Which filter's proposal.
    pub method: Method,
    /// The beam-endpoint likelihood.
    pub model: BeamModel,
    /// The scan matcher's parameters.
    pub matcher: MatcherParams,
    /// The odometry motion model: the sample and the density `p(x | x_{t−1}, u)`.
    pub motion: OdometryMotionModel,
    /// The K sample offsets of the fused proposal.
    pub samples: SampleGrid,
    /// F1: draw the pose from the fused Gaussian (else keep the matched pose).
    pub fused_proposal: bool,
    /// F2: weight by `η/N_e` (else by `η`).
    pub fused_weight: bool,
    /// slam_gmapping's `ogain`: the log-likelihoods are divided by `ogain × particles`.
    pub observation_gain: f64,
    /// The reference ratio ρ₀ of [`crate::degeneracy::NormalScatter::constrain`] (0: the match is kept).
    pub degenerate_ratio: f64,
}

impl Proposal {
    /// The proposal `config` describes: its method, beam model, matcher, motion model,
    /// sample grid and the F1/F2 switches.
    pub fn of(config: &SlamConfig) -> Self {
        Self {
            method: config.method,
            model: BeamModel::new(
                BeamModelParams {
                    kernel: config.kernel_size as i32,
                    score_sigma: config.score_sigma,
                    likelihood_sigma: config.likelihood_sigma,
                    unmatched_distance: config.unmatched_distance,
                    occ_threshold: config.occupancy_threshold(),
                },
                config.resolution,
            ),
            matcher: MatcherParams {
                linear_step: config.linear_step,
                angular_step: config.angular_step,
                iterations: config.iterations,
                min_score: config.min_score,
                max_evaluations: 60 + 40 * config.iterations,
            },
            motion: OdometryMotionModel {
                alpha1: config.alpha1,
                alpha2: config.alpha2,
                alpha3: config.alpha3,
                alpha4: config.alpha4,
                min_std_xy: config.motion_min_std_xy,
                min_std_theta: config.motion_min_std_theta,
            },
            samples: SampleGrid::new(
                config.sample_range_xy,
                config.sample_step_xy,
                config.sample_range_theta,
                config.sample_step_theta,
            ),
            fused_proposal: config.fused_proposal,
            fused_weight: config.fused_weight,
            observation_gain: config.observation_gain,
            degenerate_ratio: config.degenerate_ratio,
        }
    }

    /// The match with its move along the scan's weak direction taken back toward
    /// `predicted`, the odometry's mean (the particle's pose composed with the odometry
    /// increment, not the noisy motion sample, so that a particle does not random-walk along
    /// a corridor), by [`crate::degeneracy::NormalScatter::constrain`], and re-evaluated
    /// there; unchanged when `degenerate_ratio` is 0 or the scan constrains both directions.
    fn keep_prediction_where_degenerate(
        &self,
        m: MatchResult,
        predicted: &Pose2,
        particle: &Particle,
        scan: &PreparedScan,
        offset: &Pose2,
    ) -> MatchResult {
        let pose = scan
            .scatter
            .constrain(predicted, &m.pose, offset.theta, self.degenerate_ratio);
        if pose == m.pose {
            return m;
        }
        let evaluation = evaluate_robot_pose(&self.model, &particle.grid, scan, offset, &pose);
        MatchResult {
            pose,
            evaluation,
            ..m
        }
    }

    /// The proposal of `particle` for the odometry motion `u`, with the laser at `offset` on
    /// the robot and `particles` particles in the filter (the tempering divides by it). Nothing
    /// changes; the only randomness is `rng`'s (the motion sample, then the fused draw).
    pub fn draw(
        &self,
        particle: &Particle,
        scan: &PreparedScan,
        offset: &Pose2,
        u: &Pose2,
        particles: usize,
        rng: &mut Rng,
    ) -> ProposalOutcome {
        // slam_gmapping's tempering: log-likelihoods over ogain × particles.
        let gain = 1.0 / (self.observation_gain * particles as f64);
        let predicted = self.motion.sample(&particle.pose, u, rng);
        if self.method == Method::Rbpf {
            let ev = evaluate_robot_pose(&self.model, &particle.grid, scan, offset, &predicted);
            return ProposalOutcome::at(predicted, &ev, gain);
        }
        let m = match_scan(
            &self.model,
            &particle.grid,
            scan,
            offset,
            predicted,
            &self.matcher,
        );
        if !m.converged {
            let ev = evaluate_robot_pose(&self.model, &particle.grid, scan, offset, &predicted);
            return ProposalOutcome {
                score: m.evaluation.score,
                failed: true,
                ..ProposalOutcome::at(predicted, &ev, gain)
            };
        }
        let odometry = particle.pose.compose(u);
        let m = self.keep_prediction_where_degenerate(m, &odometry, particle, scan, offset);
        if self.method == Method::Gmapping {
            return ProposalOutcome::at(m.pose, &m.evaluation, gain);
        }
        // Fusion: K poses around the matched pose, τ_j = p(z|m,x_j)·p(x_j|x_{t-1},u).
        let poses: Vec<Pose2> = self.samples.poses_around(&m.pose).collect();
        let log_tau: Vec<f64> = poses
            .iter()
            .map(|x| {
                let ev = evaluate_robot_pose(&self.model, &particle.grid, scan, offset, x);
                ev.log_likelihood + self.motion.log_density(&particle.pose, u, x)
            })
            .collect();
        let Some(g) = fuse_samples(&m.pose, &poses, &log_tau) else {
            return ProposalOutcome::at(m.pose, &m.evaluation, gain);
        };
        let pose = if self.fused_proposal {
            let reg = [1e-8, 1e-8, 1e-8];
            g.draw(reg, rng)
        } else {
            m.pose
        };
        let log_w = if self.fused_weight {
            g.log_fused_weight()
        } else {
            g.log_eta
        };
        ProposalOutcome {
            log_weight_increment: gain * log_w,
            proposal_n_eff: g.sample_n_eff(),
            ..ProposalOutcome::at(pose, &m.evaluation, gain)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_grid_has_27_points() {
        let g = SampleGrid::new(0.01, 0.01, 0.005, 0.005);
        assert_eq!(g.len(), 27);
        assert!(g.offsets.iter().any(|o| o == &[0.0, 0.0, 0.0]));
    }

    #[test]
    fn symmetric_likelihood_centres_on_peak() {
        // A symmetric log-likelihood peaked at x̂ + (0.004, -0.002, 0.001), sampled on a grid
        // centred on that peak: the fused mean must be the peak and Σ diagonal & positive.
        let peak = Pose2::new(1.004, 1.998, 0.501);
        let grid = SampleGrid::new(0.01, 0.01, 0.005, 0.005);
        let samples: Vec<Pose2> = grid.poses_around(&peak).collect();
        let log_tau: Vec<f64> = samples
            .iter()
            .map(|s| {
                let d = peak.relative(s);
                -1000.0 * (d.x * d.x + d.y * d.y) - 4000.0 * d.theta * d.theta - 500.0
            })
            .collect();
        let g = fuse_samples(&peak, &samples, &log_tau).unwrap();
        assert!(g.mean.distance(&peak) < 1e-9, "{:?}", g.mean);
        assert!(wrap_angle(g.mean.theta - peak.theta).abs() < 1e-9);
        for i in 0..3 {
            assert!(g.covariance[(i, i)] > 0.0);
        }
        // Off-diagonals vanish for a separable symmetric likelihood.
        assert!(g.covariance[(0, 2)].abs() < 1e-12);
        // Raw likelihoods underflow (e^-500) but log space keeps everything finite.
        assert!(g.log_eta.is_finite() && g.log_eta < -400.0);
        let n = g.sample_n_eff();
        assert!(n > 1.0 && n < 27.0);
    }

    #[test]
    fn fused_weight_is_tau_weighted_mean() {
        let c = Pose2::IDENTITY;
        let samples = vec![c, c, c];
        let tau = [0.2f64, 0.3, 0.5];
        let log_tau: Vec<f64> = tau.iter().map(|t| t.ln()).collect();
        let g = fuse_samples(&c, &samples, &log_tau).unwrap();
        let expect = tau.iter().map(|t| t * t).sum::<f64>() / tau.iter().sum::<f64>();
        assert!((g.log_fused_weight().exp() - expect).abs() < 1e-12);
        let n_e = tau.iter().sum::<f64>().powi(2) / tau.iter().map(|t| t * t).sum::<f64>();
        assert!((g.sample_n_eff() - n_e).abs() < 1e-12);
    }

    #[test]
    fn wrapped_angles_average_across_pi() {
        let c = Pose2::new(0.0, 0.0, std::f64::consts::PI - 0.001);
        let samples = vec![
            Pose2::new(0.0, 0.0, std::f64::consts::PI - 0.002),
            Pose2::new(0.0, 0.0, -std::f64::consts::PI + 0.002),
        ];
        let g = fuse_samples(&c, &samples, &[0.0, 0.0]).unwrap();
        assert!((g.mean.theta.abs() - std::f64::consts::PI).abs() < 1e-9);
    }
}
