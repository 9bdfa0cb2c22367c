//! The built-in worlds, embedded from this crate's `worlds/*.json` (written by
//! `tools/make_worlds.py`), so Rust tests, benches and the Python package load them by name.
//!
//! - `turtlebot3_world`, `turtlebot3_house`: the TurtleBot3 Gazebo worlds (ROBOTIS,
//!   `turtlebot3_simulations`; see each file's `source`), geometry at the lidar plane.
//! - `office_loop`: a 36 m × 24 m office floor designed for this project: offices along two long
//!   corridors joined into a loop of about 80 m, too long for raw odometry to close.
//! - `long_corridor`: a 40 m featureless corridor where scan matching is degenerate along its
//!   axis, with a feature-rich room at each end.
//! - `office_ring`: a 50 m × 30 m office floor with a ring corridor of about 128 m, driven
//!   twice: a loop long enough that it needs loop closure.
//! - `twin_rooms`: two identical rooms side by side off a corridor (perceptual aliasing) and
//!   a third room at its end.

/// Names of the built-in worlds, in a stable order.
pub const BUILTIN_NAMES: [&str; 6] = [
    "turtlebot3_world",
    "turtlebot3_house",
    "office_loop",
    "long_corridor",
    "office_ring",
    "twin_rooms",
];

const BUILTIN_JSON: [&str; 6] = [
    include_str!("../worlds/turtlebot3_world.json"),
    include_str!("../worlds/turtlebot3_house.json"),
    include_str!("../worlds/office_loop.json"),
    include_str!("../worlds/long_corridor.json"),
    include_str!("../worlds/office_ring.json"),
    include_str!("../worlds/twin_rooms.json"),
];

/// The JSON text of a built-in world.
pub fn builtin_json(name: &str) -> Option<&'static str> {
    BUILTIN_NAMES
        .iter()
        .position(|n| *n == name)
        .map(|i| BUILTIN_JSON[i])
}
