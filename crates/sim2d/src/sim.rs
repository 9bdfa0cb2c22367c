//! The simulator: a world, a robot, its odometry and its lidar, advanced frame by frame.

use std::sync::Arc;

use rayon::prelude::*;

use crate::controller::{FollowerConfig, WaypointFollower};
use crate::error::SimError;
use crate::fan::BeamFan;
use crate::lidar::LidarSpec;
use crate::odometry::{OdometryNoise, WheelOdometry};
use crate::pose::Pose2;
use crate::rng::{splitmix64, Pcg32};
use crate::robot::{DiffDriveRobot, RobotParams};
use crate::route::Route;
use crate::world::World;

/// RNG stream of the lidar range noise.
const STREAM_LIDAR: u64 = 0x004C_4944_4152; // "LIDAR"
/// RNG stream of the odometry slip noise.
const STREAM_ODOMETRY: u64 = 0x4F44_4F4D; // "ODOM"

/// Everything that parameterises a simulation besides the world.
#[derive(Clone, Debug, PartialEq)]
pub struct SimConfig {
    /// The robot.
    pub robot: RobotParams,
    /// The lidar (its `rate_hz` sets the frame rate).
    pub lidar: LidarSpec,
    /// The odometry error model.
    pub odometry: OdometryNoise,
    /// The route follower's tuning.
    pub follower: FollowerConfig,
    /// Seed of every random draw.
    pub seed: u64,
    /// Largest physics step, seconds; each lidar period is split into equal steps no longer
    /// than this.
    pub max_physics_dt: f64,
}

impl Default for SimConfig {
    /// TurtleBot3 Burger with an LDS-01, default odometry noise, seed 0, 10 ms physics.
    fn default() -> Self {
        Self {
            robot: RobotParams::burger(),
            lidar: LidarSpec::lds01(),
            odometry: OdometryNoise::burger_default(),
            follower: FollowerConfig::default(),
            seed: 0,
            max_physics_dt: 0.01,
        }
    }
}

impl SimConfig {
    /// Checks every part.
    pub fn validate(&self) -> Result<(), SimError> {
        self.robot.validate()?;
        self.lidar.validate()?;
        self.odometry.validate()?;
        self.follower.validate()?;
        if !(self.max_physics_dt > 0.0 && self.max_physics_dt <= 0.1) {
            return Err(SimError::InvalidParameter(format!(
                "max_physics_dt must be in (0, 0.1] seconds, got {}",
                self.max_physics_dt
            )));
        }
        Ok(())
    }
}

/// The state of the simulation at one lidar frame, without the scan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameState {
    /// Frame number since the start (0 at time 0).
    pub index: u64,
    /// Simulated time, seconds.
    pub stamp: f64,
    /// Odometry pose (metres, radians).
    pub odom: Pose2,
    /// True pose (metres, radians).
    pub truth: Pose2,
    /// Velocity command of the last physics step before the frame `(m/s, rad/s)`, after
    /// clamping to the robot's limits.
    pub command: (f64, f64),
}

/// One lidar frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Pose and time of the frame.
    pub state: FrameState,
    /// Ranges, metres (`+inf` = no return), one per beam.
    pub ranges: Vec<f32>,
}

/// A route being driven: the follower and when to stop.
#[derive(Clone, Debug)]
pub struct RouteRun {
    follower: WaypointFollower,
    end_time: f64,
    route_done: bool,
    finished: bool,
}

impl RouteRun {
    /// Whether the run has produced its last frame.
    pub fn is_finished(&self) -> bool {
        self.finished
    }

    /// Whether every waypoint was reached or skipped.
    pub fn route_done(&self) -> bool {
        self.route_done
    }

    /// The follower (waypoints, progress, skipped waypoints).
    pub fn follower(&self) -> &WaypointFollower {
        &self.follower
    }
}

/// A simulated robot in a world.
///
/// Time advances in whole lidar periods (`1 / rate_hz`), each split into physics steps of at
/// most `max_physics_dt`. A frame is captured at time 0 and after every period. Scans are
/// computed from the true pose at the frame time; their noise depends only on the seed and the
/// frame index, so scans can be computed in parallel and in any order.
pub struct Simulator {
    world: Arc<World>,
    config: SimConfig,
    fan: BeamFan,
    robot: DiffDriveRobot,
    odometry: WheelOdometry,
    steps_per_frame: u64,
    physics_steps: u64,
    next_frame: u64,
    last_command: (f64, f64),
    /// The control of [`Simulator::advance`] said stop; cleared by `reset` and `start_route`.
    halted: bool,
}

impl Simulator {
    /// A simulator with the robot at the world's spawn pose.
    pub fn new(world: Arc<World>, config: SimConfig) -> Result<Self, SimError> {
        config.validate()?;
        let spawn = world.spawn();
        let robot = DiffDriveRobot::new(&world, config.robot.clone(), spawn)?;
        let odometry = Self::fresh_odometry(&config, spawn);
        let period = 1.0 / config.lidar.rate_hz;
        let steps_per_frame = (period / config.max_physics_dt - 1e-9).ceil().max(1.0) as u64;
        Ok(Self {
            fan: config.lidar.beam_fan(),
            world,
            config,
            robot,
            odometry,
            steps_per_frame,
            physics_steps: 0,
            next_frame: 0,
            last_command: (0.0, 0.0),
            halted: false,
        })
    }

    fn fresh_odometry(config: &SimConfig, start: Pose2) -> WheelOdometry {
        WheelOdometry::new(
            start,
            config.robot.wheel_separation,
            config.odometry,
            Pcg32::new(config.seed, STREAM_ODOMETRY),
        )
    }

    /// Back to time 0: robot at `start` (the spawn pose if `None`), odometry restarted there
    /// with fresh noise draws, frame counter at 0.
    pub fn reset(&mut self, start: Option<Pose2>) -> Result<(), SimError> {
        let start = start.unwrap_or_else(|| self.world.spawn());
        self.robot.set_pose(&self.world, start)?;
        self.odometry = Self::fresh_odometry(&self.config, start);
        self.physics_steps = 0;
        self.next_frame = 0;
        self.last_command = (0.0, 0.0);
        self.halted = false;
        Ok(())
    }

    /// The world.
    pub fn world(&self) -> &Arc<World> {
        &self.world
    }

    /// The configuration.
    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    /// The lidar.
    pub fn lidar(&self) -> &LidarSpec {
        &self.config.lidar
    }

    /// The robot.
    pub fn robot(&self) -> &DiffDriveRobot {
        &self.robot
    }

    /// Physics step, seconds.
    pub fn physics_dt(&self) -> f64 {
        self.frame_period() / self.steps_per_frame as f64
    }

    /// Time between frames, seconds.
    pub fn frame_period(&self) -> f64 {
        1.0 / self.config.lidar.rate_hz
    }

    /// Simulated time, seconds.
    pub fn time(&self) -> f64 {
        self.physics_steps as f64 * self.physics_dt()
    }

    /// True pose now.
    pub fn truth(&self) -> Pose2 {
        self.robot.pose()
    }

    /// Odometry pose now.
    pub fn odom(&self) -> Pose2 {
        self.odometry.pose()
    }

    fn physics_step(&mut self, command: (f64, f64)) {
        let dt = self.physics_dt();
        let clamped = self.config.robot.clamp_command(command.0, command.1);
        let travel = self.robot.step(&self.world, clamped.0, clamped.1, dt);
        self.odometry.update(travel);
        self.last_command = clamped;
        self.physics_steps += 1;
    }

    fn capture_state(&mut self) -> FrameState {
        let state = FrameState {
            index: self.next_frame,
            stamp: self.time(),
            odom: self.odometry.pose(),
            truth: self.robot.pose(),
            command: self.last_command,
        };
        self.next_frame += 1;
        state
    }

    /// The scan of a frame: ranges from its true pose, noise from `(seed, frame index)`.
    pub fn scan(&self, state: &FrameState) -> Vec<f32> {
        let mut rng = Pcg32::new(
            splitmix64(self.config.seed).wrapping_add(state.index),
            STREAM_LIDAR,
        );
        let mut ranges = vec![0.0; self.config.lidar.count];
        self.config.lidar.scan_with_fan(
            &self.world,
            &self.fan,
            &state.truth,
            &mut rng,
            &mut ranges,
        );
        ranges
    }

    /// Scans for many frames, in parallel (rayon); the result does not depend on the number
    /// of threads.
    pub fn render(&self, states: &[FrameState]) -> Vec<Frame> {
        states
            .par_iter()
            .map(|state| Frame {
                state: *state,
                ranges: self.scan(state),
            })
            .collect()
    }

    /// Advances frame by frame under `control` — called every physics step with the true pose
    /// and the step length, returning a command or `None` to stop — capturing up to
    /// `max_frames` frame states. Returns the states and whether the run ended (control said
    /// `None`, or the next frame would come after `end_time`; a frame at `end_time` is
    /// included). Once
    /// control has said `None`, later calls only capture that final frame (if not yet) until
    /// [`Simulator::reset`] or [`Simulator::start_route`].
    pub fn advance<C>(
        &mut self,
        mut control: C,
        max_frames: usize,
        end_time: f64,
    ) -> (Vec<FrameState>, bool)
    where
        C: FnMut(&Pose2, f64) -> Option<(f64, f64)>,
    {
        let mut states = Vec::with_capacity(max_frames.min(4096));
        let dt = self.physics_dt();
        let frame_period = dt * self.steps_per_frame as f64;
        while states.len() < max_frames {
            states.push(self.capture_state());
            // Stop when the next frame would come after `end_time` (no overshoot).
            if self.halted || self.time() + frame_period > end_time + 1e-9 {
                return (states, true);
            }
            for _ in 0..self.steps_per_frame {
                let command = if self.halted {
                    None
                } else {
                    control(&self.robot.pose(), dt)
                };
                self.halted |= command.is_none();
                self.physics_step(command.unwrap_or((0.0, 0.0)));
            }
        }
        (states, false)
    }

    /// Starts driving `route` for at most `duration` seconds (until the route is done if
    /// `None`), from the current state.
    pub fn start_route(
        &mut self,
        route: &Route,
        duration: Option<f64>,
    ) -> Result<RouteRun, SimError> {
        let duration = duration.unwrap_or(f64::INFINITY);
        if duration.is_nan() || duration < 0.0 {
            return Err(SimError::InvalidParameter(format!(
                "duration must be >= 0 seconds, got {duration}"
            )));
        }
        let follower = WaypointFollower::new(route.waypoints(&self.world)?, self.config.follower)?;
        self.halted = false;
        Ok(RouteRun {
            follower,
            end_time: self.time() + duration,
            route_done: false,
            finished: false,
        })
    }

    /// The next up to `max_frames` frames of a route run (scans computed in parallel); empty
    /// once the run is finished.
    pub fn next_frames(&mut self, run: &mut RouteRun, max_frames: usize) -> Vec<Frame> {
        if run.finished || max_frames == 0 {
            return Vec::new();
        }
        let follower = &mut run.follower;
        let (states, finished) = self.advance(
            |pose, dt| follower.command(pose, dt),
            max_frames,
            run.end_time,
        );
        run.route_done = run.follower.is_done();
        run.finished = finished;
        self.render(&states)
    }

    /// Drives a whole route and returns every frame.
    pub fn run(&mut self, route: &Route, duration: Option<f64>) -> Result<Vec<Frame>, SimError> {
        let mut run = self.start_route(route, duration)?;
        let mut frames = Vec::new();
        while !run.is_finished() {
            frames.extend(self.next_frames(&mut run, 256));
        }
        Ok(frames)
    }
}
