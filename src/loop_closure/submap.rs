//! Maps built from stored scans at given poses: the local submap a loop candidate is matched
//! against, and the whole map rebuilt after the graph is optimised.

use crate::grid::OccupancyGrid;
use crate::loop_closure::correlative::LookupGrid;
use crate::loop_closure::node::Node;
use crate::map_update::integrate_scan;
use crate::pose::Pose2;

/// An occupancy grid of `resolution` metres (occupied above `occ_threshold`) with the scans
/// of `nodes` written at `poses` (robot poses, map frame; one per node, in the same order).
pub fn grid_of<'a>(
    resolution: f64,
    occ_threshold: f32,
    nodes: impl IntoIterator<Item = (&'a Node, &'a Pose2)>,
) -> OccupancyGrid {
    let mut grid = OccupancyGrid::new(resolution, occ_threshold);
    for (node, pose) in nodes {
        integrate_scan(&mut grid, &node.scan, &pose.compose(&node.laser_offset));
    }
    grid
}

/// The centres (map frame, metres) of the cells of `grid` that are occupied at
/// `occ_threshold`.
pub fn occupied_cells(grid: &OccupancyGrid, occ_threshold: f32) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    if let Some(rect) = grid.visited_bounds() {
        grid.for_each_in(rect, |c, r, cell| {
            if cell.is_some_and(|cell| cell.is_occupied(occ_threshold)) {
                out.push(grid.cell_center(rect.min_x + c as i32, rect.min_y + r as i32));
            }
        });
    }
    out
}

/// A submap ready for matching: its occupancy grid (for the refinement) and its lookup grid
/// (for the correlative search).
pub struct Submap {
    /// The occupancy grid of the submap's scans.
    pub grid: OccupancyGrid,
    /// Its hit likelihood and max-pooled pyramid.
    pub lookup: LookupGrid,
}

impl Submap {
    /// The submap of `nodes` at `poses`; `None` when it holds no occupied cell.
    pub fn build<'a>(
        resolution: f64,
        occ_threshold: f32,
        pyramid_depth: usize,
        nodes: impl IntoIterator<Item = (&'a Node, &'a Pose2)>,
    ) -> Option<Self> {
        let grid = grid_of(resolution, occ_threshold, nodes);
        let cells = occupied_cells(&grid, occ_threshold);
        if cells.is_empty() {
            return None;
        }
        let lookup = LookupGrid::new(&cells, resolution, resolution, pyramid_depth);
        Some(Self { grid, lookup })
    }
}
