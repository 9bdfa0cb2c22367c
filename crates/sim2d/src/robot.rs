//! The differential-drive robot: TurtleBot3 Burger parameters and a rapier2d body that collides
//! with the world.

use rapier2d::parry::math::{Pose, Rot2, Vector};
use rapier2d::parry::query::ShapeCastOptions;
use rapier2d::parry::shape::Ball;
use rapier2d::prelude::{
    BroadPhaseBvh, ColliderBuilder, ColliderSet, IntegrationParameters, NarrowPhase, QueryFilter,
    RigidBodyBuilder, RigidBodyHandle, RigidBodySet,
};

use crate::error::SimError;
use crate::pose::{wrap_angle, Pose2};
use crate::world::World;

/// Gap kept between the robot body and the walls when it is stopped by them, metres.
const CONTACT_SKIN: f32 = 1.0e-3;

/// Geometry and limits of a differential-drive robot.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotParams {
    /// Preset name.
    pub name: String,
    /// Distance between the wheel contact points, metres.
    pub wheel_separation: f64,
    /// Wheel radius, metres (the encoders count wheel angle; travel = angle × radius).
    pub wheel_radius: f64,
    /// Largest forward/backward speed, m/s.
    pub max_linear_speed: f64,
    /// Largest turn rate, rad/s.
    pub max_angular_speed: f64,
    /// Radius of the circular collision footprint, metres.
    pub body_radius: f64,
}

impl RobotParams {
    /// TurtleBot3 Burger: wheel separation 0.160 m and wheel radius 0.033 m
    /// (`turtlebot3_description` URDF), 0.22 m/s and 2.84 rad/s (ROBOTIS e-Manual
    /// specifications), footprint radius 0.105 m (`turtlebot3_navigation2` `burger.yaml`).
    pub fn burger() -> Self {
        Self {
            name: "burger".into(),
            wheel_separation: 0.160,
            wheel_radius: 0.033,
            max_linear_speed: 0.22,
            max_angular_speed: 2.84,
            body_radius: 0.105,
        }
    }

    /// A preset by name (`"burger"`).
    pub fn preset(name: &str) -> Result<Self, SimError> {
        match name {
            "burger" => Ok(Self::burger()),
            other => Err(SimError::UnknownPreset(format!(
                "robot '{other}'; presets: burger"
            ))),
        }
    }

    /// Checks that every parameter is positive and finite.
    pub fn validate(&self) -> Result<(), SimError> {
        let values = [
            self.wheel_separation,
            self.wheel_radius,
            self.max_linear_speed,
            self.max_angular_speed,
            self.body_radius,
        ];
        if values.iter().all(|v| v.is_finite() && *v > 0.0) {
            Ok(())
        } else {
            Err(SimError::InvalidParameter(format!(
                "robot '{}': every dimension and limit must be > 0 and finite",
                self.name
            )))
        }
    }

    /// Clamps a velocity command to the limits: `(linear m/s, angular rad/s)`. Non-finite
    /// commands become 0.
    pub fn clamp_command(&self, linear: f64, angular: f64) -> (f64, f64) {
        let finite_or_zero = |v: f64| if v.is_finite() { v } else { 0.0 };
        (
            finite_or_zero(linear).clamp(-self.max_linear_speed, self.max_linear_speed),
            finite_or_zero(angular).clamp(-self.max_angular_speed, self.max_angular_speed),
        )
    }
}

/// Distance each wheel's contact point travelled during one step, metres (forward positive).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelTravel {
    /// Left wheel, metres.
    pub left: f64,
    /// Right wheel, metres.
    pub right: f64,
}

/// A differential-drive robot in a world: a kinematic rapier2d body with a ball collider.
///
/// Each step turns the velocity command into the motion of one step (heading change `ω·dt`,
/// translation `v·dt` along the mid-step heading), sweeps the ball along the translation with a
/// shape cast against the world collider, and stops it `1 mm` short of any wall it would hit
/// (checked against the exact distance to the walls, so it never ends inside one);
/// the turn is always possible (the footprint is a circle about the rotation centre). The
/// wheels roll with the body, so a blocked robot's encoders stop too (motors stall against the
/// wall rather than spin), and noise-free odometry stays equal to the true pose.
pub struct DiffDriveRobot {
    params: RobotParams,
    pose: Pose2,
    bodies: RigidBodySet,
    colliders: ColliderSet,
    broad_phase: BroadPhaseBvh,
    narrow_phase: NarrowPhase,
    body: RigidBodyHandle,
    footprint: Ball,
}

fn rapier_pose(pose: &Pose2) -> Pose {
    Pose::from_parts(
        Vector::new(pose.x as f32, pose.y as f32),
        Rot2::new(pose.theta as f32),
    )
}

impl DiffDriveRobot {
    /// Places a robot at `pose` in `world`; fails if its footprint overlaps an obstacle.
    pub fn new(world: &World, params: RobotParams, pose: Pose2) -> Result<Self, SimError> {
        params.validate()?;
        let mut bodies = RigidBodySet::new();
        let mut colliders = ColliderSet::new();
        let mut broad_phase = BroadPhaseBvh::new();
        let ground = bodies.insert(RigidBodyBuilder::fixed());
        let world_collider =
            colliders.insert_with_parent(ColliderBuilder::new(world.shape()), ground, &mut bodies);
        let aabb = colliders[world_collider].compute_aabb();
        broad_phase.set_aabb(&IntegrationParameters::default(), world_collider, aabb);
        // The robot's own collider stays out of the broad phase: only the world is queried.
        let body =
            bodies.insert(RigidBodyBuilder::kinematic_position_based().pose(rapier_pose(&pose)));
        colliders.insert_with_parent(
            ColliderBuilder::ball(params.body_radius as f32),
            body,
            &mut bodies,
        );
        let mut robot = Self {
            footprint: Ball::new(params.body_radius as f32),
            params,
            pose,
            bodies,
            colliders,
            broad_phase,
            narrow_phase: NarrowPhase::new(),
            body,
        };
        robot.set_pose(world, pose)?;
        Ok(robot)
    }

    /// The robot's parameters.
    pub fn params(&self) -> &RobotParams {
        &self.params
    }

    /// The true pose (metres, radians), kept in double precision.
    pub fn pose(&self) -> Pose2 {
        self.pose
    }

    /// Teleports the robot; fails (and leaves it where it was) if the footprint would overlap
    /// an obstacle.
    pub fn set_pose(&mut self, world: &World, pose: Pose2) -> Result<(), SimError> {
        let ok = [pose.x, pose.y, pose.theta].iter().all(|v| v.is_finite())
            && world.is_disc_free([pose.x, pose.y], self.params.body_radius);
        if !ok {
            return Err(SimError::PoseInCollision(format!(
                "({:.3}, {:.3}) m: a {:.3} m footprint there overlaps an obstacle of '{}'",
                pose.x,
                pose.y,
                self.params.body_radius,
                world.name()
            )));
        }
        self.pose = Pose2::new(pose.x, pose.y, pose.theta);
        self.sync_body();
        Ok(())
    }

    fn sync_body(&mut self) {
        let pose = rapier_pose(&self.pose);
        self.bodies[self.body].set_position(pose, false);
    }

    /// Free distance (metres, ≤ `distance`) the footprint can travel from its current position
    /// along the unit vector `direction` before coming `1 mm` short of an obstacle.
    pub fn free_distance(&self, direction: [f64; 2], distance: f64) -> f64 {
        let queries = self.broad_phase.as_query_pipeline(
            self.narrow_phase.query_dispatcher(),
            &self.bodies,
            &self.colliders,
            QueryFilter::default().exclude_rigid_body(self.body),
        );
        let start = Pose::from_translation(Vector::new(self.pose.x as f32, self.pose.y as f32));
        let options = ShapeCastOptions {
            max_time_of_impact: distance as f32,
            target_distance: CONTACT_SKIN,
            stop_at_penetration: false,
            compute_impact_geometry_on_penetration: false,
        };
        let dir = Vector::new(direction[0] as f32, direction[1] as f32);
        match queries.cast_shape(&start, dir, &self.footprint, options) {
            Some((_, hit)) => f64::from(hit.time_of_impact).clamp(0.0, distance),
            None => distance,
        }
    }

    /// Largest `t ∈ [0, distance]` such that moving `t` along `direction` keeps the footprint
    /// at least `radius + skin/2` from every surface (or, when it is already closer, no closer
    /// than it is): a check of the shape cast against the exact distance query, which also
    /// absorbs the cast's single-precision tolerance.
    fn verified_distance(&self, world: &World, direction: [f64; 2], distance: f64) -> f64 {
        let at = |t: f64| {
            world.distance_to_surface([
                self.pose.x + t * direction[0],
                self.pose.y + t * direction[1],
            ])
        };
        let required = (self.params.body_radius + 0.5 * f64::from(CONTACT_SKIN)).min(at(0.0));
        if at(distance) >= required {
            return distance;
        }
        let (mut ok, mut bad) = (0.0, distance);
        for _ in 0..20 {
            let mid = 0.5 * (ok + bad);
            if at(mid) >= required {
                ok = mid;
            } else {
                bad = mid;
            }
        }
        ok
    }

    /// Drives for `dt` seconds with the command `(linear m/s, angular rad/s)` (clamped to the
    /// limits) and returns the distance each wheel rolled.
    pub fn step(&mut self, world: &World, linear: f64, angular: f64, dt: f64) -> WheelTravel {
        let (v, w) = self.params.clamp_command(linear, angular);
        let turn = w * dt;
        let mut travel = v * dt;
        let heading = self.pose.theta + 0.5 * turn;
        let direction = [heading.cos(), heading.sin()];
        if travel != 0.0 {
            let sign = travel.signum();
            let signed_direction = [sign * direction[0], sign * direction[1]];
            let free = self.free_distance(signed_direction, travel.abs());
            travel = sign * self.verified_distance(world, signed_direction, free);
        }
        self.pose = Pose2 {
            x: self.pose.x + travel * direction[0],
            y: self.pose.y + travel * direction[1],
            theta: wrap_angle(self.pose.theta + turn),
        };
        self.sync_body();
        let half_turn_arc = 0.5 * turn * self.params.wheel_separation;
        WheelTravel {
            left: travel - half_turn_arc,
            right: travel + half_turn_arc,
        }
    }
}
