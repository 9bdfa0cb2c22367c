//! A 2D TurtleBot lidar simulator (issue 3), for testing laser SLAM against ground truth.
//!
//! Built on parry2d / rapier2d (through `rapier2d`'s re-exports); no Python here.
//!
//! - [`World`]: static polygons, circles and segments from the shared JSON format
//!   ([`world_file`]), one parry compound shape with a BVH; built-in worlds by name
//!   ([`World::builtin`], [`worlds`]).
//! - [`DiffDriveRobot`]: a TurtleBot3 Burger ([`RobotParams::burger`]), a kinematic rapier body
//!   swept against the walls, so it never passes through them.
//! - [`WheelOdometry`]: dead reckoning from noisy encoders ([`odometry`] documents the model).
//! - [`LidarSpec`]: `lds01` and `utm30lx` presets, Gaussian range noise, `+inf` for no return;
//!   a scan is one angular sweep over the surfaces in range ([`BeamFan`], [`fan`]).
//! - [`WaypointFollower`] and [`Route`]: each built-in world's exploration route, or user
//!   waypoints.
//! - [`TrueGrid`] and [`World::distance_to_surface`]: ground truth for map accuracy.
//! - [`Simulator`]: all of it, frame by frame, deterministic for a seed.
//!
//! Units: metres, radians, seconds throughout.
//!
//! ```
//! use std::sync::Arc;
//! use sim2d::{Route, SimConfig, Simulator, World};
//!
//! let world = Arc::new(World::builtin("turtlebot3_world").unwrap());
//! let mut sim = Simulator::new(world, SimConfig::default()).unwrap();
//! let frames = sim.run(&Route::Explore, Some(2.0)).unwrap();
//! assert_eq!(frames.len(), 11); // 5 Hz, t = 0 .. 2 s
//! assert_eq!(frames[0].ranges.len(), 360);
//! ```

pub mod controller;
pub mod error;
pub mod fan;
pub mod lidar;
pub mod odometry;
pub mod pose;
pub mod rng;
pub mod robot;
pub mod route;
pub mod sim;
pub mod truth;
pub mod world;
pub mod world_file;
pub mod worlds;

pub use controller::{FollowerConfig, WaypointFollower};
pub use error::SimError;
pub use fan::BeamFan;
pub use lidar::LidarSpec;
pub use odometry::{OdometryNoise, WheelOdometry};
pub use pose::{wrap_angle, Pose2};
pub use rng::Pcg32;
pub use robot::{DiffDriveRobot, RobotParams, WheelTravel};
pub use route::Route;
pub use sim::{Frame, FrameState, RouteRun, SimConfig, Simulator};
pub use truth::TrueGrid;
pub use world::{Surface, World};
