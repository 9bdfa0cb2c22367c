//! Odometry motion model of Thrun, Burgard and Fox, *Probabilistic Robotics* (2005), §5.4:
//! the motion between two odometry poses is split into a first rotation `rot1`, a translation
//! `trans` and a second rotation `rot2`, each perturbed by zero-mean Gaussian noise with variance
//! - `rot1`:  α1·rot1² + α2·trans²
//! - `trans`: α3·trans² + α4·(rot1² + rot2²)
//! - `rot2`:  α1·rot2² + α2·trans²
//!
//! plus a small floor so a stationary robot still has some uncertainty. Backward motion is
//! treated as a negative translation (not as two half turns).
//!
//! For a turn on the spot the direction of travel `rot1 = atan2(Δy, Δx)` of a few millimetres
//! of translation is arbitrary (up to ±90°), and feeding it into the noise would give a quarter
//! turn of heading noise to a robot that turned 10°. The mean motion always uses the exact
//! decomposition; the noise uses `rot1`, `rot2` blended towards half the total turn each (what a
//! differential drive does on an arc), with weight (trans / blend)², as the translation falls below
//! [`NOISE_BLEND_TRANSLATION`].
//!
//! GMapping's `srr, srt, str, stt` are standard-deviation coefficients of the same four
//! couplings (translation from translation, translation from rotation, rotation from
//! translation, rotation from rotation). GMapping draws at every odometry reading, this model
//! once per update interval, so the Python `SlamConfig.from_gmapping` maps α3 = (srr/2)²,
//! α4 = (srt/2)², α2 = (str/2)², α1 = (stt/2)².
//!
//! The density used by the fused proposal is the first-order (linearised) Gaussian of this
//! model around the predicted pose, in the predicted pose's frame (along-track, cross-track,
//! heading). It stays well defined for pure rotations, where `rot1` of a nearby pose is not, and
//! gives the translation noise from rotation (α4) to both position axes.

use crate::pose::{wrap_angle, Pose2};
use crate::rng::Rng;

/// Noise parameters of the odometry model.
#[derive(Clone, Debug)]
pub struct OdometryMotionModel {
    /// Rotation noise from rotation, rad²/rad².
    pub alpha1: f64,
    /// Rotation noise from translation, rad²/m².
    pub alpha2: f64,
    /// Translation noise from translation, m²/m².
    pub alpha3: f64,
    /// Translation noise from rotation, m²/rad².
    pub alpha4: f64,
    /// Standard-deviation floor on each translation component, metres.
    pub min_std_xy: f64,
    /// Standard-deviation floor on each rotation, radians.
    pub min_std_theta: f64,
}

/// Below this translation (metres) the noise of `rot1`/`rot2` is driven by half the total turn
/// instead of by the (ill-defined) direction of travel.
pub const NOISE_BLEND_TRANSLATION: f64 = 0.05;

/// `(rot1, trans, rot2)` of a relative motion; `trans` is negative for backward motion.
pub fn decompose(u: &Pose2) -> (f64, f64, f64) {
    let mut trans = u.x.hypot(u.y);
    if trans < 1e-6 {
        return (0.0, 0.0, u.theta);
    }
    let mut rot1 = u.y.atan2(u.x);
    if rot1.abs() > std::f64::consts::FRAC_PI_2 {
        rot1 = wrap_angle(rot1 - std::f64::consts::PI);
        trans = -trans;
    }
    (rot1, trans, wrap_angle(u.theta - rot1))
}

/// The rotations that drive the noise (see the module notes).
fn noise_rotations(rot1: f64, trans: f64, rot2: f64) -> (f64, f64) {
    let w = (trans / NOISE_BLEND_TRANSLATION).powi(2).min(1.0);
    let half = 0.5 * (rot1 + rot2);
    (w * rot1 + (1.0 - w) * half, w * rot2 + (1.0 - w) * half)
}

impl OdometryMotionModel {
    fn variances(&self, rot1: f64, trans: f64, rot2: f64) -> (f64, f64, f64) {
        let (rot1, rot2) = noise_rotations(rot1, trans, rot2);
        let t2 = trans * trans;
        let fxy = self.min_std_xy * self.min_std_xy;
        let ft = self.min_std_theta * self.min_std_theta;
        (
            self.alpha1 * rot1 * rot1 + self.alpha2 * t2 + ft,
            self.alpha3 * t2 + self.alpha4 * (rot1 * rot1 + rot2 * rot2) + fxy,
            self.alpha1 * rot2 * rot2 + self.alpha2 * t2 + ft,
        )
    }

    /// Draws a pose after moving by the odometry increment `u` (robot frame) from `prev`.
    pub fn sample(&self, prev: &Pose2, u: &Pose2, rng: &mut Rng) -> Pose2 {
        let (rot1, trans, rot2) = decompose(u);
        let (v1, vt, v2) = self.variances(rot1, trans, rot2);
        let r1 = rot1 + v1.sqrt() * rng.normal();
        let t = trans + vt.sqrt() * rng.normal();
        let r2 = rot2 + v2.sqrt() * rng.normal();
        let (s, c) = r1.sin_cos();
        prev.compose(&Pose2::new(t * c, t * s, r1 + r2))
    }

    /// Predicted pose `prev ⊕ u` and the diagonal covariance (along, cross, heading) of the
    /// linearised model in its frame.
    pub fn predicted_gaussian(&self, prev: &Pose2, u: &Pose2) -> (Pose2, [f64; 3]) {
        let (rot1, trans, rot2) = decompose(u);
        let (v1, vt, v2) = self.variances(rot1, trans, rot2);
        // Heading error: rot1 + rot2 noise. Cross-track: trans·(rot1 noise). Along: trans noise.
        let var_along = vt;
        // Translation noise from rotation goes cross-track too: on a turn on the spot the
        // exact model puts it along an arbitrary direction of travel.
        let (n1, n2) = noise_rotations(rot1, trans, rot2);
        let var_cross = trans * trans * v1
            + self.alpha4 * (n1 * n1 + n2 * n2)
            + self.min_std_xy * self.min_std_xy;
        let var_theta = v1 + v2;
        (prev.compose(u), [var_along, var_cross, var_theta])
    }

    /// Log density (up to the constant) of reaching `x` from `prev` by odometry `u`.
    pub fn log_density(&self, prev: &Pose2, u: &Pose2, x: &Pose2) -> f64 {
        let (mean, var) = self.predicted_gaussian(prev, u);
        let e = mean.relative(x);
        -0.5 * (e.x * e.x / var[0] + e.y * e.y / var[1] + e.theta * e.theta / var[2])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> OdometryMotionModel {
        OdometryMotionModel {
            alpha1: 0.04,
            alpha2: 0.01,
            alpha3: 0.01,
            alpha4: 0.04,
            min_std_xy: 0.0,
            min_std_theta: 0.0,
        }
    }

    #[test]
    fn decompose_forward_backward_and_turn() {
        let (r1, t, r2) = decompose(&Pose2::new(1.0, 1.0, 0.0));
        assert!((r1 - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        assert!((t - 2f64.sqrt()).abs() < 1e-12);
        assert!((r2 + std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        let (r1, t, r2) = decompose(&Pose2::new(-1.0, 0.0, 0.0));
        assert!(r1.abs() < 1e-12 && (t + 1.0).abs() < 1e-12 && r2.abs() < 1e-12);
        let (r1, t, r2) = decompose(&Pose2::new(0.0, 0.0, 1.0));
        assert_eq!((r1, t), (0.0, 0.0));
        assert!((r2 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn sample_statistics_match_model() {
        // Straight 1 m: trans variance α3 = 0.01, heading variance 2·α2 = 0.02.
        let m = model();
        let mut rng = Rng::from_keys(3, &[]);
        let u = Pose2::new(1.0, 0.0, 0.0);
        let n = 40_000;
        let samples: Vec<Pose2> = (0..n)
            .map(|_| m.sample(&Pose2::IDENTITY, &u, &mut rng))
            .collect();
        let mean_x = samples.iter().map(|p| p.x).sum::<f64>() / n as f64;
        let var_th = samples.iter().map(|p| p.theta * p.theta).sum::<f64>() / n as f64;
        let var_x = samples.iter().map(|p| (p.x - mean_x).powi(2)).sum::<f64>() / n as f64;
        assert!((mean_x - 1.0).abs() < 0.01, "{mean_x}");
        assert!((var_x - 0.01).abs() < 0.001, "{var_x}");
        assert!((var_th - 0.02).abs() < 0.001, "{var_th}");
        // With no noise at all, sampling returns the odometry.
        let exact = OdometryMotionModel {
            alpha1: 0.0,
            alpha2: 0.0,
            alpha3: 0.0,
            alpha4: 0.0,
            ..m
        };
        let p = exact.sample(
            &Pose2::new(1.0, 2.0, 0.5),
            &Pose2::new(0.3, 0.1, 0.2),
            &mut rng,
        );
        let q = Pose2::new(1.0, 2.0, 0.5).compose(&Pose2::new(0.3, 0.1, 0.2));
        assert!(p.distance(&q) < 1e-12 && (p.theta - q.theta).abs() < 1e-12);
    }

    #[test]
    fn turn_on_the_spot_gets_turn_sized_noise() {
        // 0.3 rad turn with 3 mm of sideways slip: heading std must be about
        // sqrt(2·α1·0.15²) ≈ 0.042 rad, not sqrt(α1·(π/2)²·2) ≈ 0.22 rad.
        let m = model();
        let mut rng = Rng::from_keys(8, &[]);
        let u = Pose2::new(0.0, 0.003, 0.3);
        let n = 20_000;
        let var: f64 = (0..n)
            .map(|_| (m.sample(&Pose2::IDENTITY, &u, &mut rng).theta - 0.3).powi(2))
            .sum::<f64>()
            / n as f64;
        let expect = 2.0 * 0.04 * 0.15f64.powi(2);
        assert!((var - expect).abs() < 0.15 * expect, "{var} vs {expect}");
    }

    #[test]
    fn density_peaks_at_prediction() {
        let m = OdometryMotionModel {
            min_std_xy: 0.01,
            min_std_theta: 0.01,
            ..model()
        };
        let prev = Pose2::new(2.0, -1.0, 0.7);
        let u = Pose2::new(0.5, 0.0, 0.1);
        let mean = prev.compose(&u);
        let at_mean = m.log_density(&prev, &u, &mean);
        assert!(at_mean.abs() < 1e-12);
        let off = mean.compose(&Pose2::new(0.05, 0.0, 0.0));
        // along-track variance = 0.01·0.25 + 0.04·(0.1²) + 1e-4 (floor)
        let var = 0.01 * 0.25 + 0.04 * 0.01 + 1e-4;
        assert!((m.log_density(&prev, &u, &off) + 0.5 * 0.0025 / var).abs() < 1e-9);
    }
}
