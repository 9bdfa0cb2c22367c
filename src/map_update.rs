//! The map update: writing one scan into an occupancy grid (docs/ALGORITHM.md, "Building
//! blocks", 4. Map update).
//!
//! A file of its own rather than a part of [`crate::grid`]: the grid is the storage (tiles,
//! cells, copy-on-write, tracing one beam) and knows nothing of scans or lasers, while this is
//! the step that turns a [`PreparedScan`] seen from a pose into beam traces. The filter calls
//! it for every surviving particle once per processed scan.

use crate::grid::OccupancyGrid;
use crate::laser::PreparedScan;
use crate::pose::Pose2;

/// Writes one scan into a grid with the laser at `laser_pose` (world frame): first the beams
/// that only clear free space, then the beams that end in a hit.
pub fn integrate_scan(grid: &mut OccupancyGrid, scan: &PreparedScan, laser_pose: &Pose2) {
    let sensor = (laser_pose.x, laser_pose.y);
    for p in &scan.free_points {
        grid.trace_beam(sensor, laser_pose.transform_point(p[0], p[1]), false);
    }
    for p in &scan.hit_points {
        grid.trace_beam(sensor, laser_pose.transform_point(p[0], p[1]), true);
    }
}
