//! Routes: which waypoints the robot drives.

use crate::error::SimError;
use crate::world::World;

/// What the robot should drive.
#[derive(Clone, Debug, PartialEq)]
pub enum Route {
    /// The world's own exploration route (its file's `route`): it covers the world and closes
    /// at least one loop.
    Explore,
    /// User waypoints, metres, driven in order from the current pose.
    Waypoints(Vec<[f64; 2]>),
}

impl Route {
    /// The waypoints of this route in `world`.
    pub fn waypoints(&self, world: &World) -> Result<Vec<[f64; 2]>, SimError> {
        match self {
            Route::Explore => world.route().map(<[_]>::to_vec).ok_or_else(|| {
                SimError::InvalidParameter(format!(
                    "world '{}' has no exploration route ('route' key); pass waypoints: \
                     Simulator.run(route=[(x, y), ...]), or --route 'x,y;x,y' on the command line",
                    world.name()
                ))
            }),
            Route::Waypoints(w) => Ok(w.clone()),
        }
    }
}
