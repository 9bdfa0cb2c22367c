//! A go-to-goal waypoint follower for a differential-drive robot.
//!
//! It steers towards the current waypoint with a proportional heading law, turns in place when
//! the waypoint is far off the heading (so the robot drives the straight legs between waypoints
//! instead of cutting corners), slows down on the approach, and skips a waypoint it makes no
//! progress towards for `stall_timeout` seconds (e.g. one behind a wall). It steers from the
//! true pose: the route is a ground-truth path, like a perfectly localised driver.

use crate::error::SimError;
use crate::pose::{wrap_angle, Pose2};

/// Tuning of the [`WaypointFollower`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FollowerConfig {
    /// Cruise speed, m/s (the robot's own limit still applies).
    pub cruise_speed: f64,
    /// Largest commanded turn rate, rad/s: 0.8 rad/s is 9° between 5 Hz scans, gentle enough
    /// for scan matching.
    pub max_turn_rate: f64,
    /// Turn rate per radian of heading error, 1/s.
    pub heading_gain: f64,
    /// Heading error above which the robot stops and turns in place, radians.
    pub turn_in_place_above: f64,
    /// Speed per metre of remaining distance on the approach, 1/s.
    pub approach_gain: f64,
    /// A waypoint counts as reached within this distance, metres.
    pub goal_tolerance: f64,
    /// Seconds without getting 1 cm closer after which a waypoint is skipped.
    pub stall_timeout: f64,
}

impl Default for FollowerConfig {
    fn default() -> Self {
        Self {
            cruise_speed: 0.2,
            max_turn_rate: 0.8,
            heading_gain: 2.0,
            turn_in_place_above: 0.35,
            approach_gain: 1.0,
            goal_tolerance: 0.05,
            stall_timeout: 10.0,
        }
    }
}

impl FollowerConfig {
    /// Checks that every value is positive and finite.
    pub fn validate(&self) -> Result<(), SimError> {
        let v = [
            self.cruise_speed,
            self.max_turn_rate,
            self.heading_gain,
            self.turn_in_place_above,
            self.approach_gain,
            self.goal_tolerance,
            self.stall_timeout,
        ];
        if v.iter().all(|x| x.is_finite() && *x > 0.0) {
            Ok(())
        } else {
            Err(SimError::InvalidParameter(format!(
                "follower config: every value must be > 0 and finite, got {self:?}"
            )))
        }
    }
}

/// Drives through a list of waypoints in order.
#[derive(Clone, Debug)]
pub struct WaypointFollower {
    config: FollowerConfig,
    waypoints: Vec<[f64; 2]>,
    current: usize,
    skipped: Vec<usize>,
    best_distance: f64,
    time_since_progress: f64,
}

impl WaypointFollower {
    /// A follower for `waypoints` (metres); fails on non-finite waypoints or a bad config.
    pub fn new(waypoints: Vec<[f64; 2]>, config: FollowerConfig) -> Result<Self, SimError> {
        config.validate()?;
        if !waypoints.iter().flatten().all(|v| v.is_finite()) {
            return Err(SimError::InvalidParameter(
                "route waypoints must be finite (metres)".into(),
            ));
        }
        Ok(Self {
            config,
            waypoints,
            current: 0,
            skipped: Vec::new(),
            best_distance: f64::INFINITY,
            time_since_progress: 0.0,
        })
    }

    /// The waypoints, metres.
    pub fn waypoints(&self) -> &[[f64; 2]] {
        &self.waypoints
    }

    /// Index of the waypoint being driven to (== number of waypoints when done).
    pub fn current(&self) -> usize {
        self.current
    }

    /// Whether every waypoint has been reached or skipped.
    pub fn is_done(&self) -> bool {
        self.current >= self.waypoints.len()
    }

    /// Indices of the waypoints given up on.
    pub fn skipped(&self) -> &[usize] {
        &self.skipped
    }

    fn advance(&mut self) {
        self.current += 1;
        self.best_distance = f64::INFINITY;
        self.time_since_progress = 0.0;
    }

    /// The velocity command `(linear m/s, angular rad/s)` for a robot at `pose`, `dt` seconds
    /// after the previous call; `None` once the route is done.
    pub fn command(&mut self, pose: &Pose2, dt: f64) -> Option<(f64, f64)> {
        let c = self.config;
        loop {
            let goal = *self.waypoints.get(self.current)?;
            let (dx, dy) = (goal[0] - pose.x, goal[1] - pose.y);
            let distance = dx.hypot(dy);
            if distance <= c.goal_tolerance {
                self.advance();
                continue;
            }
            if distance < self.best_distance - 0.01 {
                self.best_distance = distance;
                self.time_since_progress = 0.0;
            } else {
                self.time_since_progress += dt;
                if self.time_since_progress > c.stall_timeout {
                    self.skipped.push(self.current);
                    self.advance();
                    continue;
                }
            }
            let error = wrap_angle(dy.atan2(dx) - pose.theta);
            let angular = (c.heading_gain * error).clamp(-c.max_turn_rate, c.max_turn_rate);
            let linear = if error.abs() > c.turn_in_place_above {
                0.0
            } else {
                (c.approach_gain * distance).min(c.cruise_speed) * error.cos()
            };
            return Some((linear, angular));
        }
    }
}
