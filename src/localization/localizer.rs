//! The Monte Carlo localizer: particles moved by the odometry motion model, weighted by the
//! SLAM filter's beam-endpoint likelihood over the frozen map's distance field, resampled
//! with KLD-sampling, and topped up with random particles over the free space when the
//! measurements fit worse than they used to (augmented MCL).
//!
//! Each update (the odometry moved `update_min_d` metres or turned `update_min_a` radians
//! since the last one, or the first step):
//! 1. every particle draws its motion from the odometry increment since the last update
//!    (its own random stream, keyed by seed, update and slot, so threads do not matter);
//! 2. its log weight grows by `ℓ / gain`, `ℓ = Σ −min(d, d_max)²/σ_l` over the used beams,
//!    `d` the endpoint's distance to the nearest occupied cell (the SLAM filter's
//!    likelihood, [`crate::likelihood`], with the frozen map's distance field for its window
//!    search, and cell centres for mean hit points);
//! 3. the averages `w_slow`, `w_fast` of the mean beam likelihood `exp(ℓ / beams)` follow it
//!    at rates `alpha_slow` and `alpha_fast`;
//! 4. when the weights have concentrated (`resample_threshold`) or the fast average fell
//!    below the slow one, new particles are drawn from the weights until there are as many as
//!    KLD-sampling asks for the bins they occupy ([`super::kld`]), at least `min_particles`,
//!    and `max(0, 1 − w_fast / w_slow) × max_particles` random free poses are added (at most
//!    `max_particles` in all): a robot carried elsewhere is searched for with a set as large
//!    as a global localization's, in proportion to how much worse the scans fit. The fast
//!    average then restarts from the slow one, so the injection repeats while the robot is
//!    not found. (AMCL draws the random share within the KLD set, which for a concentrated
//!    set of a few hundred particles is a few random poses, too few to find a kidnapped
//!    robot in a house.)
//!
//! The estimate is the weighted mean of the particles around the heaviest one (within two
//! bins), before resampling; between updates it follows the odometry.

use std::collections::HashSet;

use rayon::prelude::*;

use super::distance_field::DistanceField;
use super::kld::kld_particle_count;
use crate::config::{ConfigValue, SlamConfig};
use crate::error::{Shown, SlamError};
use crate::laser::LaserGeometry;
use crate::motion_model::OdometryMotionModel;
use crate::pool::worker_pool;
use crate::pose::{wrap_angle, Pose2};
use crate::rng::Rng;
use crate::spread::pose_spread;

/// The localizer's settings.
#[derive(Clone, Debug)]
pub struct LocalizerParams {
    /// Fewest particles after a resampling.
    pub min_particles: usize,
    /// Most particles (and the count of a global initialisation).
    pub max_particles: usize,
    /// KLD-sampling's error bound ε.
    pub kld_epsilon: f64,
    /// KLD-sampling's normal quantile z (2.326: 1 − δ = 0.99).
    pub kld_z: f64,
    /// KLD histogram bin: position, metres.
    pub bin_xy: f64,
    /// KLD histogram bin: heading, radians.
    pub bin_theta: f64,
    /// Likelihood width σ_l, m² (the SLAM filter's `likelihood_sigma`).
    pub likelihood_sigma: f64,
    /// Distance at which a beam's penalty stops growing, metres (`unmatched_distance`).
    pub unmatched_distance: f64,
    /// Most beams used per scan (evenly spread).
    pub beams: usize,
    /// Log-likelihoods are divided by this before they weigh the particles while the cloud
    /// is spread over [`GLOBAL_SPREAD_M`] or more (global localization, recovery).
    pub gain: f64,
    /// ... and by this once it is concentrated (tracking); in between the divisor goes
    /// linearly with the cloud's position spread.
    pub tracking_gain: f64,
    /// Resample when the effective sample size falls below this fraction of the particles
    /// (1: at every update); the weights accumulate over the updates in between.
    pub resample_threshold: f64,
    /// Odometry travel (metres) between updates.
    pub update_min_d: f64,
    /// Odometry rotation (radians) between updates.
    pub update_min_a: f64,
    /// Rate of the slow average of the beam likelihood.
    pub alpha_slow: f64,
    /// Rate of the fast average (above `alpha_slow`).
    pub alpha_fast: f64,
    /// The odometry motion model.
    pub motion: OdometryMotionModel,
    /// Standard deviations (metres, radians) around a given initial pose.
    pub initial_std: (f64, f64),
    /// Seed of every random draw.
    pub seed: u64,
    /// Worker threads (0: one per core); the results do not depend on it.
    pub threads: usize,
}

impl Default for LocalizerParams {
    fn default() -> Self {
        // The beam model's widths are the SLAM filter's.
        let slam = SlamConfig::default();
        Self {
            min_particles: 200,
            max_particles: 30_000,
            kld_epsilon: 0.05,
            kld_z: 2.326,
            bin_xy: 0.25,
            bin_theta: 10f64.to_radians(),
            likelihood_sigma: slam.likelihood_sigma,
            unmatched_distance: slam.unmatched_distance,
            beams: 60,
            gain: 30.0,
            tracking_gain: 2.0,
            resample_threshold: 0.5,
            update_min_d: 0.1,
            update_min_a: 0.2,
            alpha_slow: 0.01,
            alpha_fast: 0.2,
            motion: OdometryMotionModel {
                alpha1: 0.04,
                alpha2: 0.01,
                alpha3: 0.01,
                alpha4: 0.04,
                min_std_xy: 0.01,
                min_std_theta: 0.01,
            },
            initial_std: (0.25, 0.2),
            seed: 0,
            threads: 0,
        }
    }
}

/// The settings by name, in order (the Python `LocalizerConfig`'s fields).
pub const LOCALIZER_FIELDS: &[&str] = &[
    "min_particles",
    "max_particles",
    "kld_epsilon",
    "kld_z",
    "bin_xy",
    "bin_theta",
    "likelihood_sigma",
    "unmatched_distance",
    "beams",
    "gain",
    "tracking_gain",
    "resample_threshold",
    "update_min_d",
    "update_min_a",
    "alpha_slow",
    "alpha_fast",
    "alpha1",
    "alpha2",
    "alpha3",
    "alpha4",
    "motion_min_std_xy",
    "motion_min_std_theta",
    "initial_std_xy",
    "initial_std_theta",
    "seed",
    "threads",
];

impl LocalizerParams {
    /// The place of setting `name`: an integer or a number.
    fn slot(&mut self, name: &str) -> Option<Slot<'_>> {
        let m = &mut self.motion;
        Some(match name {
            "min_particles" => Slot::Count(&mut self.min_particles),
            "max_particles" => Slot::Count(&mut self.max_particles),
            "beams" => Slot::Count(&mut self.beams),
            "threads" => Slot::Count(&mut self.threads),
            "seed" => Slot::Seed(&mut self.seed),
            "kld_epsilon" => Slot::Real(&mut self.kld_epsilon),
            "kld_z" => Slot::Real(&mut self.kld_z),
            "bin_xy" => Slot::Real(&mut self.bin_xy),
            "bin_theta" => Slot::Real(&mut self.bin_theta),
            "likelihood_sigma" => Slot::Real(&mut self.likelihood_sigma),
            "unmatched_distance" => Slot::Real(&mut self.unmatched_distance),
            "gain" => Slot::Real(&mut self.gain),
            "tracking_gain" => Slot::Real(&mut self.tracking_gain),
            "resample_threshold" => Slot::Real(&mut self.resample_threshold),
            "update_min_d" => Slot::Real(&mut self.update_min_d),
            "update_min_a" => Slot::Real(&mut self.update_min_a),
            "alpha_slow" => Slot::Real(&mut self.alpha_slow),
            "alpha_fast" => Slot::Real(&mut self.alpha_fast),
            "alpha1" => Slot::Real(&mut m.alpha1),
            "alpha2" => Slot::Real(&mut m.alpha2),
            "alpha3" => Slot::Real(&mut m.alpha3),
            "alpha4" => Slot::Real(&mut m.alpha4),
            "motion_min_std_xy" => Slot::Real(&mut m.min_std_xy),
            "motion_min_std_theta" => Slot::Real(&mut m.min_std_theta),
            "initial_std_xy" => Slot::Real(&mut self.initial_std.0),
            "initial_std_theta" => Slot::Real(&mut self.initial_std.1),
            _ => return None,
        })
    }

    /// Sets `name` to `value` (an `Int` for the counts and the seed, a number otherwise).
    pub fn set(&mut self, name: &str, value: ConfigValue) -> Result<(), SlamError> {
        let unknown = || {
            SlamError::config(format!(
                "unknown localizer setting {name:?}; known: {}",
                LOCALIZER_FIELDS.join(", ")
            ))
        };
        match (self.slot(name).ok_or_else(unknown)?, value) {
            (Slot::Count(c), ConfigValue::Int(i)) if (0..=u32::MAX as i128).contains(&i) => {
                *c = i as usize
            }
            (Slot::Seed(s), ConfigValue::Int(i)) if (0..=u64::MAX as i128).contains(&i) => {
                *s = i as u64
            }
            (Slot::Real(r), ConfigValue::Float(f)) => *r = f,
            (Slot::Real(r), ConfigValue::Int(i)) => *r = i as f64,
            (slot, v) => {
                let want = match slot {
                    Slot::Count(_) => "a whole number from 0 to 4294967295",
                    Slot::Seed(_) => "a whole number from 0 to 2^64 - 1",
                    Slot::Real(_) => "a number",
                };
                let got = match v {
                    ConfigValue::Int(i) => i.to_string(),
                    ConfigValue::Float(f) => f.to_string(),
                    ConfigValue::Bool(b) => b.to_string(),
                    ConfigValue::Str(s) => format!("{s:?}"),
                };
                return Err(SlamError::config(format!(
                    "localizer setting {name} must be {want}, got {got}"
                )));
            }
        }
        Ok(())
    }

    /// Every setting's value, in [`LOCALIZER_FIELDS`] order.
    pub fn values(&self) -> Vec<(&'static str, ConfigValue)> {
        let mut copy = self.clone();
        LOCALIZER_FIELDS
            .iter()
            .map(|&name| {
                let v = match copy.slot(name).expect("listed") {
                    Slot::Count(c) => ConfigValue::Int(*c as i128),
                    Slot::Seed(s) => ConfigValue::Int(*s as i128),
                    Slot::Real(r) => ConfigValue::Float(*r),
                };
                (name, v)
            })
            .collect()
    }

    /// Checks every setting, naming the one that is wrong.
    pub fn validate(&self) -> Result<(), SlamError> {
        let fail = |m: String| Err(SlamError::config(m));
        if self.min_particles < 1 || self.max_particles < self.min_particles {
            return fail(format!(
                "min_particles ({}) must be >= 1 and <= max_particles ({})",
                self.min_particles, self.max_particles
            ));
        }
        if self.max_particles > 1_000_000 {
            return fail(format!(
                "max_particles must be <= 1000000, got {}",
                self.max_particles
            ));
        }
        for (name, v) in [
            ("kld_epsilon", self.kld_epsilon),
            ("kld_z", self.kld_z),
            ("bin_xy", self.bin_xy),
            ("bin_theta", self.bin_theta),
            ("likelihood_sigma", self.likelihood_sigma),
            ("unmatched_distance", self.unmatched_distance),
            ("gain", self.gain),
            ("tracking_gain", self.tracking_gain),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return fail(format!("{name} must be a number > 0, got {v}"));
            }
        }
        for (name, v) in [
            ("update_min_d", self.update_min_d),
            ("update_min_a", self.update_min_a),
            ("initial_std_xy", self.initial_std.0),
            ("initial_std_theta", self.initial_std.1),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return fail(format!("{name} must be a number >= 0, got {v}"));
            }
        }
        if !(0.0 <= self.alpha_slow && self.alpha_slow < self.alpha_fast && self.alpha_fast <= 1.0)
        {
            return fail(format!(
                "alpha_slow ({}) and alpha_fast ({}) must satisfy 0 <= alpha_slow < alpha_fast <= 1",
                self.alpha_slow, self.alpha_fast
            ));
        }
        if !(self.resample_threshold > 0.0 && self.resample_threshold <= 1.0) {
            return fail(format!(
                "resample_threshold must be in (0, 1], got {}",
                self.resample_threshold
            ));
        }
        if self.beams < 1 {
            return fail("beams must be >= 1".into());
        }
        let m = &self.motion;
        for (name, v) in [
            ("alpha1", m.alpha1),
            ("alpha2", m.alpha2),
            ("alpha3", m.alpha3),
            ("alpha4", m.alpha4),
            ("motion_min_std_xy", m.min_std_xy),
            ("motion_min_std_theta", m.min_std_theta),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return fail(format!("{name} must be a number >= 0, got {v}"));
            }
        }
        Ok(())
    }
}

enum Slot<'a> {
    Count(&'a mut usize),
    Seed(&'a mut u64),
    Real(&'a mut f64),
}

/// What the last step did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LocalizerDiagnostics {
    /// Whether the step updated the particles (else they only followed the odometry).
    pub updated: bool,
    /// Particles now.
    pub particles: usize,
    /// Effective sample size of the weights before the last resampling.
    pub n_eff: f64,
    /// Weighted standard deviation of the positions along the widest axis, metres.
    pub position_spread_m: f64,
    /// Weighted standard deviation of the headings, radians.
    pub heading_spread_rad: f64,
    /// Random particles injected at the last resampling (0 when it did not resample).
    pub injected: usize,
    /// Mean over the particles of `exp(ℓ / beams)`, the last update's beam likelihood (0–1).
    pub beam_likelihood: f64,
    /// The slow and fast averages of `beam_likelihood`.
    pub w_slow: f64,
    /// See `w_slow`.
    pub w_fast: f64,
}

/// The position spread (metres) at and above which the weights take [`LocalizerParams::gain`].
pub const GLOBAL_SPREAD_M: f64 = 1.0;
/// The position spread (metres) at and below which they take
/// [`LocalizerParams::tracking_gain`].
pub const TRACKING_SPREAD_M: f64 = 0.25;

const KEY_INIT: u64 = 0x4c4f_4341_0001;
const KEY_MOTION: u64 = 0x4c4f_4341_0002;
const KEY_RESAMPLE: u64 = 0x4c4f_4341_0003;

/// Monte Carlo localization on a [`DistanceField`].
pub struct Localizer {
    params: LocalizerParams,
    field: DistanceField,
    laser: LaserGeometry,
    poses: Vec<Pose2>,
    log_weights: Vec<f64>,
    /// Stamp and odometry of the last step.
    last: Option<(f64, Pose2)>,
    /// Odometry at the last update, and the estimate then.
    at_update: Option<(Pose2, Pose2)>,
    travel: (f64, f64),
    updates: u64,
    w_slow: f64,
    w_fast: f64,
    diagnostics: LocalizerDiagnostics,
    trajectory: Vec<(f64, Pose2)>,
    pool: rayon::ThreadPool,
}

impl Localizer {
    /// A localizer in `field` for scans of `laser`. With `initial_pose` (map frame), the
    /// particles start around it (`initial_std`); without, spread over the free space.
    pub fn new(
        params: LocalizerParams,
        field: DistanceField,
        laser: LaserGeometry,
        initial_pose: Option<Pose2>,
    ) -> Result<Self, SlamError> {
        params.validate()?;
        if let Some(p) = initial_pose {
            if !p.is_finite() {
                return Err(SlamError::config("initial_pose must be finite"));
            }
            if !field.is_free(p.x, p.y) {
                return Err(SlamError::config(format!(
                    "initial_pose ({}, {}) m is not in a free cell of the map: give a pose in \
                     its free space, or none for a global localization",
                    Shown(p.x),
                    Shown(p.y)
                )));
            }
        }
        let pool = worker_pool(params.threads)?;
        let mut loc = Self {
            params,
            field,
            laser,
            poses: Vec::new(),
            log_weights: Vec::new(),
            last: None,
            at_update: None,
            travel: (0.0, 0.0),
            updates: 0,
            w_slow: 0.0,
            w_fast: 0.0,
            diagnostics: LocalizerDiagnostics::default(),
            trajectory: Vec::new(),
            pool,
        };
        match initial_pose {
            Some(p) => loc.start_at(p),
            None => loc.start_global(),
        }
        Ok(loc)
    }

    /// Spreads `max_particles` over the free space (global localization).
    pub fn start_global(&mut self) {
        let mut rng = Rng::from_keys(self.params.seed, &[KEY_INIT, self.updates]);
        self.poses = (0..self.params.max_particles)
            .map(|_| self.random_free_pose(&mut rng))
            .collect();
        self.reset_weights();
    }

    /// Puts the particles around `pose` (map frame) with the `initial_std` spread.
    pub fn start_at(&mut self, pose: Pose2) {
        let mut rng = Rng::from_keys(self.params.seed, &[KEY_INIT, self.updates, 1]);
        let (sxy, st) = self.params.initial_std;
        let n = 1000.clamp(self.params.min_particles, self.params.max_particles);
        self.poses = (0..n)
            .map(|_| {
                Pose2::new(
                    pose.x + sxy * rng.normal(),
                    pose.y + sxy * rng.normal(),
                    pose.theta + st * rng.normal(),
                )
            })
            .collect();
        self.reset_weights();
    }

    fn reset_weights(&mut self) {
        self.log_weights = vec![0.0; self.poses.len()];
        self.w_slow = 0.0;
        self.w_fast = 0.0;
        self.at_update = None;
    }

    fn random_free_pose(&self, rng: &mut Rng) -> Pose2 {
        let n = self.field.free_cells();
        let k = ((rng.uniform() * n as f64) as usize).min(n - 1);
        let (x, y) = self.field.free_cell_corner(k);
        let res = self.field.resolution();
        Pose2::new(
            x + res * rng.uniform(),
            y + res * rng.uniform(),
            (2.0 * rng.uniform() - 1.0) * std::f64::consts::PI,
        )
    }

    /// The particles' poses now (map frame) and their normalised weights.
    pub fn particles(&self) -> (Vec<Pose2>, Vec<f64>) {
        let u = self.since_update();
        let poses = self.poses.iter().map(|p| p.compose(&u)).collect();
        (poses, normalised(&self.log_weights))
    }

    /// The estimate now, `None` before the first step.
    pub fn pose(&self) -> Option<Pose2> {
        let (_, estimate) = self.at_update?;
        Some(estimate.compose(&self.since_update()))
    }

    /// `(stamp s, estimate)` of every step.
    pub fn trajectory(&self) -> &[(f64, Pose2)] {
        &self.trajectory
    }

    /// What the last step did.
    pub fn diagnostics(&self) -> &LocalizerDiagnostics {
        &self.diagnostics
    }

    /// The odometry motion since the last update (robot frame).
    fn since_update(&self) -> Pose2 {
        match (self.at_update, self.last) {
            (Some((odom_then, _)), Some((_, odom_now))) => odom_then.relative(&odom_now),
            _ => Pose2::IDENTITY,
        }
    }

    /// One scan (`laser.count()` ranges, metres) at odometry `odom` and `stamp` (seconds,
    /// non-decreasing); returns the estimate. A refused step changes nothing.
    pub fn step(&mut self, ranges: &[f64], odom: Pose2, stamp: f64) -> Result<Pose2, SlamError> {
        if ranges.len() != self.laser.count() {
            return Err(SlamError::input(format!(
                "ranges has {} values but the laser has {} beams",
                ranges.len(),
                self.laser.count()
            )));
        }
        if !odom.is_finite() || !stamp.is_finite() {
            return Err(SlamError::input("odometry and stamp must be finite"));
        }
        if let Some((t, o)) = self.last {
            if stamp < t {
                return Err(SlamError::input(format!(
                    "stamps must not decrease: got {stamp} s after {t} s"
                )));
            }
            let d = o.relative(&odom);
            self.travel.0 += d.x.hypot(d.y);
            self.travel.1 += d.theta.abs();
        }
        self.last = Some((stamp, odom));
        let due = match self.at_update {
            None => true,
            Some(_) => {
                self.travel.0 >= self.params.update_min_d
                    || self.travel.1 >= self.params.update_min_a
            }
        };
        self.diagnostics.updated = due;
        if due {
            self.update(ranges, odom);
        }
        let pose = self.pose().expect("updated at the first step");
        self.trajectory.push((stamp, pose));
        Ok(pose)
    }

    fn update(&mut self, ranges: &[f64], odom: Pose2) {
        let u = self.at_update.map(|(o, _)| o.relative(&odom));
        let points = self.endpoints(ranges);
        let (params, field, updates) = (&self.params, &self.field, self.updates);
        let d_max = params.unmatched_distance;
        let inv_sigma = 1.0 / params.likelihood_sigma;
        let scored: Vec<(Pose2, f64)> = self.pool.install(|| {
            self.poses
                .par_iter()
                .enumerate()
                .map(|(i, p)| {
                    let moved = match u {
                        Some(u) => {
                            let mut rng =
                                Rng::from_keys(params.seed, &[KEY_MOTION, updates, i as u64]);
                            params.motion.sample(p, &u, &mut rng)
                        }
                        None => *p,
                    };
                    let (s, c) = moved.theta.sin_cos();
                    let ell: f64 = points
                        .iter()
                        .map(|q| {
                            let x = moved.x + c * q[0] - s * q[1];
                            let y = moved.y + s * q[0] + c * q[1];
                            let d = field.distance_at(x, y).min(d_max);
                            -d * d * inv_sigma
                        })
                        .sum();
                    (moved, ell)
                })
                .collect()
        });
        let beams = points.len().max(1) as f64;
        let prior = normalised(&self.log_weights);
        let spread = pose_spread(&self.poses, &prior).0;
        let f =
            ((spread - TRACKING_SPREAD_M) / (GLOBAL_SPREAD_M - TRACKING_SPREAD_M)).clamp(0.0, 1.0);
        let gain = self.params.tracking_gain + f * (self.params.gain - self.params.tracking_gain);
        let mut beam_likelihood = 0.0;
        for (i, (pose, ell)) in scored.iter().enumerate() {
            self.poses[i] = *pose;
            self.log_weights[i] += ell / gain;
            beam_likelihood += prior[i] * (ell / beams).exp();
        }
        if self.w_slow == 0.0 {
            (self.w_slow, self.w_fast) = (beam_likelihood, beam_likelihood);
        } else {
            self.w_slow += self.params.alpha_slow * (beam_likelihood - self.w_slow);
            self.w_fast += self.params.alpha_fast * (beam_likelihood - self.w_fast);
        }
        let weights = normalised(&self.log_weights);
        let estimate = self.cluster_mean(&weights);
        let n_eff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let inject = if self.w_slow > 0.0 {
            (1.0 - self.w_fast / self.w_slow).max(0.0)
        } else {
            0.0
        };
        let injected =
            if inject > 0.0 || n_eff < self.params.resample_threshold * weights.len() as f64 {
                self.resample(&weights, inject)
            } else {
                0
            };
        let (spread_xy, spread_theta) = pose_spread(
            &self.poses,
            &vec![1.0 / self.poses.len() as f64; self.poses.len()],
        );
        self.diagnostics = LocalizerDiagnostics {
            updated: true,
            particles: self.poses.len(),
            n_eff,
            position_spread_m: spread_xy,
            heading_spread_rad: spread_theta,
            injected,
            beam_likelihood,
            w_slow: self.w_slow,
            w_fast: self.w_fast,
        };
        self.at_update = Some((odom, estimate));
        self.travel = (0.0, 0.0);
        self.updates += 1;
    }

    /// The used beams' endpoints in the robot frame, at most `beams` of them, evenly spread.
    fn endpoints(&self, ranges: &[f64]) -> Vec<[f64; 2]> {
        let returns: Vec<usize> = (0..ranges.len())
            .filter(|&k| self.laser.is_return(ranges[k]))
            .collect();
        let every = returns.len().div_ceil(self.params.beams).max(1);
        returns
            .iter()
            .step_by(every)
            .map(|&k| {
                let (c, s) = self.laser.direction(k);
                let (x, y) = self
                    .laser
                    .offset
                    .transform_point(ranges[k] * c, ranges[k] * s);
                [x, y]
            })
            .collect()
    }

    /// The weighted mean of the particles within two bins of the heaviest one.
    fn cluster_mean(&self, weights: &[f64]) -> Pose2 {
        let best = (0..weights.len())
            .max_by(|&a, &b| weights[a].total_cmp(&weights[b]).then(b.cmp(&a)))
            .unwrap_or(0);
        let centre = self.poses[best];
        let (rxy, rt) = (2.0 * self.params.bin_xy, 2.0 * self.params.bin_theta);
        let (mut sw, mut sx, mut sy, mut st) = (0.0, 0.0, 0.0, 0.0);
        for (p, w) in self.poses.iter().zip(weights) {
            let dt = wrap_angle(p.theta - centre.theta);
            if p.distance(&centre) <= rxy && dt.abs() <= rt {
                sw += w;
                sx += w * (p.x - centre.x);
                sy += w * (p.y - centre.y);
                st += w * dt;
            }
        }
        Pose2::new(
            centre.x + sx / sw,
            centre.y + sy / sw,
            centre.theta + st / sw,
        )
    }

    /// KLD-sampling from the weights, then `inject × max_particles` random free poses (at
    /// most up to `max_particles` in all); returns the injected count.
    fn resample(&mut self, weights: &[f64], inject: f64) -> usize {
        let p = &self.params;
        let mut cumulative = Vec::with_capacity(weights.len());
        let mut total = 0.0;
        for w in weights {
            total += w;
            cumulative.push(total);
        }
        let mut rng = Rng::from_keys(p.seed, &[KEY_RESAMPLE, self.updates]);
        let mut bins = HashSet::new();
        let mut out = Vec::with_capacity(self.poses.len());
        let mut needed = p.min_particles;
        while out.len() < p.max_particles && out.len() < needed.max(p.min_particles) {
            let r = rng.uniform() * total;
            let i = cumulative
                .partition_point(|&c| c < r)
                .min(self.poses.len() - 1);
            let pose = self.poses[i];
            let bin = (
                (pose.x / p.bin_xy).floor() as i64,
                (pose.y / p.bin_xy).floor() as i64,
                (wrap_angle(pose.theta) / p.bin_theta).floor() as i64,
            );
            if bins.insert(bin) {
                needed = kld_particle_count(bins.len(), p.kld_epsilon, p.kld_z);
            }
            out.push(pose);
        }
        let injected =
            ((inject * p.max_particles as f64).round() as usize).min(p.max_particles - out.len());
        for _ in 0..injected {
            out.push(self.random_free_pose(&mut rng));
        }
        self.poses = out;
        self.log_weights = vec![0.0; self.poses.len()];
        if injected > 0 {
            // The fast average starts again from the slow one: injection stops until the
            // scans fit worse again, and goes on while the robot is not found.
            self.w_fast = self.w_slow;
        }
        injected
    }
}

/// Normalised weights of log weights.
fn normalised(log_weights: &[f64]) -> Vec<f64> {
    let m = log_weights
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    let w: Vec<f64> = log_weights.iter().map(|l| (l - m).exp()).collect();
    let s: f64 = w.iter().sum();
    w.into_iter().map(|x| x / s).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synthetic::{laser360, Room};

    /// The room's walls rasterised at 0.05 m: cells a wall passes through are occupied, the
    /// rest free (0, 0 is the map's corner).
    fn field(room: &Room) -> DistanceField {
        let (w, h, res) = (140usize, 100usize, 0.05);
        let mut v = vec![0i8; w * h];
        for s in &room.segments {
            let n = (((s[2] - s[0]).hypot(s[3] - s[1]) / 0.01).ceil() as usize).max(1);
            for k in 0..=n {
                let t = k as f64 / n as f64;
                let (x, y) = (s[0] + t * (s[2] - s[0]), s[1] + t * (s[3] - s[1]));
                let (cx, cy) = ((x / res) as usize, (y / res) as usize);
                if cx < w && cy < h {
                    v[cy * w + cx] = 100;
                }
            }
        }
        DistanceField::new(&v, w, h, res, (0.0, 0.0), 1.5).unwrap()
    }

    fn drive(loc: &mut Localizer, room: &Room, steps: usize) -> Vec<(Pose2, Pose2)> {
        let laser = laser360();
        (0..steps)
            .map(|i| {
                let t = i as f64 * 0.1;
                let truth = Pose2::new(3.0 + 1.5 * t.cos(), 2.0 + 1.0 * t.sin(), t + 1.57);
                // Odometry in its own frame: the truth moved by a fixed offset.
                let odom = Pose2::new(-5.0, 7.0, 0.3).compose(&truth);
                let est = loc
                    .step(&room.scan(&laser, &truth), odom, i as f64 * 0.2)
                    .unwrap();
                (truth, est)
            })
            .collect()
    }

    #[test]
    fn it_tracks_and_finds_the_robot_in_a_room() {
        let room = Room::new();
        let params = LocalizerParams {
            seed: 3,
            threads: 1,
            max_particles: 20_000,
            ..LocalizerParams::default()
        };
        let start = Pose2::new(4.5, 2.0, 1.57);
        // Tracking from the true start.
        let mut loc =
            Localizer::new(params.clone(), field(&room), laser360(), Some(start)).unwrap();
        let run = drive(&mut loc, &room, 120);
        let errors: Vec<f64> = run[20..].iter().map(|(t, e)| t.distance(e)).collect();
        let rmse = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
        let worst = errors.iter().copied().fold(0.0, f64::max);
        assert!(
            rmse < 0.05 && worst < 0.1,
            "tracking RMSE {rmse} m, worst {worst} m"
        );
        // Global: found within the drive, and the same on two threads.
        let mut a = Localizer::new(params.clone(), field(&room), laser360(), None).unwrap();
        let run = drive(&mut a, &room, 120);
        let (t, e) = run[119];
        assert!(t.distance(&e) < 0.1, "global: {e:?} against {t:?}");
        let mut b = Localizer::new(
            LocalizerParams {
                threads: 2,
                ..params
            },
            field(&room),
            laser360(),
            None,
        )
        .unwrap();
        assert_eq!(drive(&mut b, &room, 120), run);
    }

    #[test]
    fn settings_by_name_and_their_checks() {
        let mut p = LocalizerParams::default();
        p.set("max_particles", ConfigValue::Int(500)).unwrap();
        p.set("gain", ConfigValue::Float(4.0)).unwrap();
        assert_eq!((p.max_particles, p.gain), (500, 4.0));
        assert!(p
            .set("nope", ConfigValue::Int(1))
            .unwrap_err()
            .to_string()
            .contains("unknown"));
        assert!(p.set("beams", ConfigValue::Float(2.5)).is_err());
        p.min_particles = 600;
        assert!(p
            .validate()
            .unwrap_err()
            .to_string()
            .contains("min_particles"));
        let names: Vec<&str> = LocalizerParams::default()
            .values()
            .iter()
            .map(|v| v.0)
            .collect();
        assert_eq!(names, LOCALIZER_FIELDS);
    }
}
