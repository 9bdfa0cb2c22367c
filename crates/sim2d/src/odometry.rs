//! Wheel-encoder odometry with slip noise and systematic calibration errors.
//!
//! # Model
//! Each step the robot's wheels roll `l` and `r` metres (see [`crate::robot::WheelTravel`]).
//! The odometry sees
//!
//! ```text
//! l_meas = (l + ε_l) · (1 + e_l)      ε_l ~ N(0, k² · |l|)
//! r_meas = (r + ε_r) · (1 + e_r)      ε_r ~ N(0, k² · |r|)
//! ```
//!
//! - `k` = [`OdometryNoise::slip_std`] (√m): random slip whose *variance* grows with the
//!   distance each wheel rolls (the Borenstein/Siegwart model), so the error is a random walk in
//!   distance, independent of the step size;
//! - `e_l`, `e_r` = [`OdometryNoise::left_radius_error`], [`OdometryNoise::right_radius_error`]:
//!   relative error of the wheel radius the odometry assumes (a systematic curve);
//! - `e_b` = [`OdometryNoise::separation_error`]: the odometry assumes a wheel separation of
//!   `b · (1 + e_b)` (a systematic error on every turn).
//!
//! It integrates them as the TurtleBot3 firmware does: `Δs = (l_meas + r_meas) / 2`,
//! `Δθ = (r_meas − l_meas) / (b (1 + e_b))`, `x += Δs cos(θ + Δθ/2)`, `y += Δs sin(θ + Δθ/2)`,
//! `θ += Δθ`. With every term zero the odometry equals the true pose.
//!
//! For a straight run of `D` metres the heading error then has variance `2 k² D / b²`; a turn
//! in place by `φ` radians adds `k² |φ| / b`.

use crate::error::SimError;
use crate::pose::{wrap_angle, Pose2};
use crate::rng::Pcg32;
use crate::robot::WheelTravel;

/// Parameters of the odometry error model (see the [module docs](self)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OdometryNoise {
    /// Slip noise `k`: each wheel's travel error has standard deviation `k·sqrt(|travel|)`,
    /// √m (so 0.002 means 2 mm after 1 m).
    pub slip_std: f64,
    /// Relative error of the left wheel radius used by the odometry (0.001 = +0.1 %).
    pub left_radius_error: f64,
    /// Relative error of the right wheel radius used by the odometry.
    pub right_radius_error: f64,
    /// Relative error of the wheel separation used by the odometry.
    pub separation_error: f64,
}

impl OdometryNoise {
    /// No error at all: odometry equals the true pose.
    pub const NONE: OdometryNoise = OdometryNoise {
        slip_std: 0.0,
        left_radius_error: 0.0,
        right_radius_error: 0.0,
        separation_error: 0.0,
    };

    /// Defaults resembling an uncalibrated Burger (chosen, not measured on a robot): slip
    /// 0.002 √m, wheel radii +0.02 % / −0.02 % (a curve of 0.14°/m) and separation +0.3 %
    /// (0.3 % of every turn). Over the exploration routes (8 seeds) the final odometry error
    /// averages 0.2 m / 6° in `turtlebot3_world` (20 m driven), 1.4 m / 22° in
    /// `turtlebot3_house` (90 m), 5.0 m / 30° in `office_loop` (134 m) and 10 m / 28° in
    /// `long_corridor` (119 m).
    pub fn burger_default() -> Self {
        Self {
            slip_std: 0.002,
            left_radius_error: 0.0002,
            right_radius_error: -0.0002,
            separation_error: 0.003,
        }
    }

    /// Every term multiplied by `factor` (0 turns the noise off).
    pub fn scaled(&self, factor: f64) -> Self {
        Self {
            slip_std: self.slip_std * factor,
            left_radius_error: self.left_radius_error * factor,
            right_radius_error: self.right_radius_error * factor,
            separation_error: self.separation_error * factor,
        }
    }

    /// Checks that the terms are finite, `slip_std >= 0` and the relative errors > −1.
    pub fn validate(&self) -> Result<(), SimError> {
        let rel = [
            self.left_radius_error,
            self.right_radius_error,
            self.separation_error,
        ];
        if self.slip_std.is_finite()
            && self.slip_std >= 0.0
            && rel.iter().all(|e| e.is_finite() && *e > -1.0)
        {
            Ok(())
        } else {
            Err(SimError::InvalidParameter(format!(
                "odometry noise: need slip_std >= 0 and finite relative errors > -1, got {self:?}"
            )))
        }
    }
}

/// Dead reckoning from (noisy) wheel travel, started at a given pose.
#[derive(Clone, Debug)]
pub struct WheelOdometry {
    pose: Pose2,
    noise: OdometryNoise,
    model_separation: f64,
    rng: Pcg32,
}

impl WheelOdometry {
    /// Odometry starting at `start` for wheels `wheel_separation` metres apart, drawing slip
    /// noise from `rng`.
    pub fn new(start: Pose2, wheel_separation: f64, noise: OdometryNoise, rng: Pcg32) -> Self {
        Self {
            pose: start,
            noise,
            model_separation: wheel_separation * (1.0 + noise.separation_error),
            rng,
        }
    }

    /// The odometry pose (metres, radians).
    pub fn pose(&self) -> Pose2 {
        self.pose
    }

    /// Integrates one step of true wheel travel.
    pub fn update(&mut self, travel: WheelTravel) {
        let k = self.noise.slip_std;
        let slip_l = self.rng.normal(k * travel.left.abs().sqrt());
        let slip_r = self.rng.normal(k * travel.right.abs().sqrt());
        let left = (travel.left + slip_l) * (1.0 + self.noise.left_radius_error);
        let right = (travel.right + slip_r) * (1.0 + self.noise.right_radius_error);
        let ds = 0.5 * (left + right);
        let dtheta = (right - left) / self.model_separation;
        let heading = self.pose.theta + 0.5 * dtheta;
        self.pose = Pose2 {
            x: self.pose.x + ds * heading.cos(),
            y: self.pose.y + ds * heading.sin(),
            theta: wrap_angle(self.pose.theta + dtheta),
        };
    }
}
