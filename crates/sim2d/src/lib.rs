//! A 2D TurtleBot lidar simulator (see issue 3).
