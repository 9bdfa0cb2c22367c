//! Filter configuration. Field names follow ALGORITHM.md; the GMapping parameter each one
//! corresponds to is given in brackets. The Python `SlamConfig` mirrors these fields.

use crate::error::SlamError;
use crate::resampling::Resampler;

/// Which particle filter runs (ALGORITHM.md, "The three filters").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Motion-model proposal, weight by the likelihood, resample every processed scan.
    Rbpf,
    /// Motion sample then scan matching, adaptive resampling (GMapping).
    Gmapping,
    /// The fused proposal, fused weight and fused adaptive resampling of the source paper.
    Fusion,
}

impl Method {
    /// The method named `rbpf`, `gmapping` or `fusion`; `None` for any other name.
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "rbpf" => Some(Self::Rbpf),
            "gmapping" => Some(Self::Gmapping),
            "fusion" => Some(Self::Fusion),
            _ => None,
        }
    }
}

/// Every parameter of the filter.
#[derive(Clone, Debug)]
pub struct SlamConfig {
    /// Which filter: `rbpf`, `gmapping` or `fusion` (ALGORITHM.md).
    pub method: Method,
    /// Number of particles (slam_gmapping `particles`).
    pub particles: usize,
    /// Seed of all random streams.
    pub seed: u64,
    /// Worker threads; 0 = one per core. Results do not depend on it.
    pub threads: usize,

    /// Map resolution, metres per cell (slam_gmapping `delta`).
    pub resolution: f64,
    /// Occupied when hits/visits exceeds this (slam_gmapping `occ_thresh`).
    pub occ_threshold: f64,
    /// Readings at or beyond this are no-return, metres; 0 = the laser's range_max
    /// (slam_gmapping `maxRange`).
    pub max_range: f64,
    /// Beams are cut here: beyond it a return only clears free space, metres; 0 = max_range
    /// (slam_gmapping `maxUrange`).
    pub max_usable_range: f64,
    /// Whether a reading at or beyond the laser's range_max (+inf included) clears free space
    /// up to `max_usable_range` (NaN and readings at or below range_min never do).
    pub clear_no_return: bool,

    /// Search window half-width, cells (slam_gmapping `kernelSize`).
    pub kernel_size: u32,
    /// Matcher score width, m² (slam_gmapping `sigma`).
    pub score_sigma: f64,
    /// Likelihood width, m² (slam_gmapping `lsigma`).
    pub likelihood_sigma: f64,
    /// Distance counted for a beam that matches nothing, metres.
    pub unmatched_distance: f64,
    /// Weight increments are divided by this times the number of particles, as slam_gmapping
    /// does (slam_gmapping `ogain`).
    pub observation_gain: f64,
    /// Beams skipped between used beams in the likelihood (slam_gmapping `lskip`).
    pub beam_skip: usize,

    /// Matcher translation step, metres (slam_gmapping `lstep`).
    pub linear_step: f64,
    /// Matcher rotation step, radians (slam_gmapping `astep`).
    pub angular_step: f64,
    /// Matcher step halvings (slam_gmapping `iterations`).
    pub iterations: u32,
    /// A match scoring at or below this fails (slam_gmapping `minimumScore`).
    pub min_score: f64,

    /// Odometry model α1 (rotation from rotation), rad²/rad² [(stt/2)²].
    pub alpha1: f64,
    /// α2 (rotation from translation), rad²/m² [(str/2)²].
    pub alpha2: f64,
    /// α3 (translation from translation), m²/m² [(srr/2)²].
    pub alpha3: f64,
    /// α4 (translation from rotation), m²/rad² [(srt/2)²].
    pub alpha4: f64,
    /// Motion noise floor, metres (standard deviation).
    pub motion_min_std_xy: f64,
    /// Motion noise floor, radians (standard deviation).
    pub motion_min_std_theta: f64,

    /// Process a scan after this much travel, metres (slam_gmapping `linearUpdate`).
    pub linear_update: f64,
    /// ... or this much rotation, radians (slam_gmapping `angularUpdate`).
    pub angular_update: f64,
    /// ... or this much time, seconds; negative = never (slam_gmapping `temporalUpdate`).
    pub temporal_update: f64,

    /// Adaptive resampling when N_e < threshold·N (slam_gmapping `resampleThreshold`).
    pub resample_threshold: f64,
    /// Resampler of the adaptive policies (`gmapping`, and `fusion` with F3).
    pub resampler: Resampler,

    /// Fused proposal sample grid, ± metres (slam_gmapping `llsamplerange`).
    pub sample_range_xy: f64,
    /// ... step, metres (slam_gmapping `llsamplestep`).
    pub sample_step_xy: f64,
    /// ... ± radians (slam_gmapping `lasamplerange`).
    pub sample_range_theta: f64,
    /// ... step, radians (slam_gmapping `lasamplestep`).
    pub sample_step_theta: f64,
    /// F1: draw the pose from the fused Gaussian (else keep the matched pose).
    pub fused_proposal: bool,
    /// F2: weight by η/N_e (else by η, Grisetti et al. 2007).
    pub fused_weight: bool,
    /// F3: adaptive low-variance resampling (else multinomial at every processed scan).
    pub fused_resampling: bool,

    /// The scan was taken this many seconds before its stamp: odometry is interpolated at
    /// `stamp − scan_latency` (see [`crate::latency`]).
    pub scan_latency: f64,
    /// Trajectory smoother: standard deviation of a processed pose's x and y, metres.
    pub smoother_pose_std_xy: f64,
    /// ... of a processed pose's heading, radians.
    pub smoother_pose_std_theta: f64,
    /// ... odometry's translational error, metres per √(metre of motion).
    pub smoother_odom_std_xy: f64,
    /// ... odometry's heading error, radians per √(metre of motion).
    pub smoother_odom_std_theta: f64,
}

impl Default for SlamConfig {
    fn default() -> Self {
        Self {
            method: Method::Fusion,
            particles: 30,
            seed: 0,
            threads: 0,
            resolution: 0.05,
            occ_threshold: 0.25,
            max_range: 0.0,
            max_usable_range: 0.0,
            clear_no_return: false,
            kernel_size: 1,
            score_sigma: 0.05,
            likelihood_sigma: 0.075,
            // GMapping's nullLikelihood (-0.5 / lsigma) to four digits, the value benchmarked.
            #[allow(clippy::approx_constant)]
            unmatched_distance: 0.7071,
            observation_gain: 1.5,
            beam_skip: 0,
            linear_step: 0.05,
            angular_step: 0.05,
            iterations: 5,
            min_score: 0.0,
            alpha1: 0.01,
            alpha2: 0.0025,
            alpha3: 0.0025,
            alpha4: 0.01,
            motion_min_std_xy: 0.005,
            motion_min_std_theta: 0.005,
            linear_update: 0.5,
            angular_update: 0.25,
            temporal_update: -1.0,
            resample_threshold: 0.5,
            resampler: Resampler::Systematic,
            sample_range_xy: 0.01,
            sample_step_xy: 0.01,
            sample_range_theta: 0.005,
            sample_step_theta: 0.005,
            fused_proposal: true,
            fused_weight: true,
            fused_resampling: true,
            scan_latency: 0.0,
            smoother_pose_std_xy: 0.01,
            smoother_pose_std_theta: 0.005,
            smoother_odom_std_xy: 0.01,
            smoother_odom_std_theta: 0.0175,
        }
    }
}

fn positive(name: &str, v: f64) -> Result<(), SlamError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(SlamError::config(format!(
            "{name} must be a finite number > 0, got {v}"
        )))
    }
}

fn non_negative(name: &str, v: f64) -> Result<(), SlamError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(SlamError::config(format!(
            "{name} must be a finite number >= 0, got {v}"
        )))
    }
}

/// The most particles a filter may have.
pub const MAX_PARTICLES: usize = 100_000;
/// The most worker threads (0 = one per core).
pub const MAX_THREADS: usize = 1024;
/// The most matcher halvings: after 40 the step is below 1e-13 m.
pub const MAX_ITERATIONS: usize = 40;
/// The widest likelihood window, in cells each side of the endpoint.
pub const MAX_KERNEL_SIZE: u32 = 16;
/// The finest map resolution, metres: a laser's range precision is millimetres at best, and
/// at 0.1 mm the map's tile limit spans about 6.5 m, so one scan of a room would exceed it.
pub const MIN_RESOLUTION: f64 = 1e-4;
/// The longest scan latency, seconds (the odometry of that long is kept for interpolation).
pub const MAX_SCAN_LATENCY_S: f64 = 60.0;

impl SlamConfig {
    /// Checks every value; the message names the parameter and what it must be.
    pub fn validate(&self) -> Result<(), SlamError> {
        if self.particles < 1 {
            return Err(SlamError::config(format!(
                "particles must be >= 1, got {}",
                self.particles
            )));
        }
        for (name, value, most) in [
            ("particles", self.particles, MAX_PARTICLES),
            ("threads", self.threads, MAX_THREADS),
            ("iterations", self.iterations as usize, MAX_ITERATIONS),
        ] {
            if value > most {
                return Err(SlamError::config(format!(
                    "{name} must be <= {most}, got {value}"
                )));
            }
        }
        positive("resolution", self.resolution)?;
        if self.resolution < MIN_RESOLUTION {
            return Err(SlamError::config(format!(
                "resolution must be at least {MIN_RESOLUTION} m (0.1 mm), got {} m: cells that \
                 fine resolve nothing a laser measures, and the map's tile limit would be \
                 reached within metres",
                self.resolution
            )));
        }
        if !(self.occ_threshold > 0.0 && self.occ_threshold < 1.0) {
            return Err(SlamError::config(format!(
                "occ_threshold must be in (0, 1), got {}",
                self.occ_threshold
            )));
        }
        non_negative("max_range", self.max_range)?;
        non_negative("max_usable_range", self.max_usable_range)?;
        if self.kernel_size > MAX_KERNEL_SIZE {
            return Err(SlamError::config(format!(
                "kernel_size must be <= {MAX_KERNEL_SIZE} cells, got {}",
                self.kernel_size
            )));
        }
        positive("score_sigma", self.score_sigma)?;
        positive("likelihood_sigma", self.likelihood_sigma)?;
        positive("unmatched_distance", self.unmatched_distance)?;
        positive("observation_gain", self.observation_gain)?;
        positive("linear_step", self.linear_step)?;
        positive("angular_step", self.angular_step)?;
        positive("smoother_pose_std_xy", self.smoother_pose_std_xy)?;
        positive("smoother_pose_std_theta", self.smoother_pose_std_theta)?;
        positive("smoother_odom_std_xy", self.smoother_odom_std_xy)?;
        positive("smoother_odom_std_theta", self.smoother_odom_std_theta)?;
        if !self.min_score.is_finite() {
            return Err(SlamError::config("min_score must be finite"));
        }
        for (n, v) in [
            ("alpha1", self.alpha1),
            ("alpha2", self.alpha2),
            ("alpha3", self.alpha3),
            ("alpha4", self.alpha4),
            ("motion_min_std_xy", self.motion_min_std_xy),
            ("motion_min_std_theta", self.motion_min_std_theta),
            ("linear_update", self.linear_update),
            ("angular_update", self.angular_update),
            ("sample_range_xy", self.sample_range_xy),
            ("sample_step_xy", self.sample_step_xy),
            ("sample_range_theta", self.sample_range_theta),
            ("sample_step_theta", self.sample_step_theta),
            ("scan_latency", self.scan_latency),
        ] {
            non_negative(n, v)?;
        }
        if self.motion_min_std_xy <= 0.0 || self.motion_min_std_theta <= 0.0 {
            return Err(SlamError::config(
                "motion_min_std_xy and motion_min_std_theta must be > 0 (they keep the motion density finite)",
            ));
        }
        if self.scan_latency > MAX_SCAN_LATENCY_S {
            return Err(SlamError::config(format!(
                "scan_latency must be <= {MAX_SCAN_LATENCY_S} s, got {}",
                self.scan_latency
            )));
        }
        if self.temporal_update.is_nan() {
            return Err(SlamError::config(
                "temporal_update must be a number (negative = off)",
            ));
        }
        if !(self.resample_threshold.is_finite() && (0.0..=1.0).contains(&self.resample_threshold))
        {
            return Err(SlamError::config(format!(
                "resample_threshold must be in [0, 1], got {}",
                self.resample_threshold
            )));
        }
        // Counted in floating point: a tiny step must not wrap an integer.
        let k = |r: f64, s: f64| {
            if r > 0.0 && s > 0.0 {
                2.0 * (r / s + 1e-9).floor() + 1.0
            } else {
                1.0
            }
        };
        let samples = k(self.sample_range_xy, self.sample_step_xy).powi(2)
            * k(self.sample_range_theta, self.sample_step_theta);
        if samples.is_nan() || samples > 4096.0 {
            return Err(SlamError::config(format!(
                "the fused proposal grid has {samples} poses; at most 4096 are allowed"
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tiny_sample_step_is_refused_without_wrapping() {
        // 0.01 m / 1e-300 m poses per side: the count must not wrap to a small integer.
        let c = SlamConfig {
            sample_step_xy: 1e-300,
            ..SlamConfig::default()
        };
        let err = c.validate().unwrap_err().to_string();
        assert!(err.contains("fused proposal grid"), "{err}");
        assert!(SlamConfig::default().validate().is_ok());
    }

    #[test]
    fn a_resolution_under_a_tenth_of_a_millimetre_is_refused() {
        let c = |r| SlamConfig {
            resolution: r,
            ..SlamConfig::default()
        };
        let err = c(1e-6).validate().unwrap_err().to_string();
        assert!(
            err.contains("resolution must be at least 0.0001 m"),
            "{err}"
        );
        assert!(c(MIN_RESOLUTION).validate().is_ok());
        assert!(c(0.001).validate().is_ok());
    }

    #[test]
    fn scan_latency_has_an_upper_bound() {
        let c = |s| SlamConfig {
            scan_latency: s,
            ..SlamConfig::default()
        };
        assert!(c(MAX_SCAN_LATENCY_S).validate().is_ok());
        assert!(c(MAX_SCAN_LATENCY_S * 2.0).validate().is_err());
    }
}
