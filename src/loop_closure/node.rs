//! What the back end keeps of each processed scan: a node of the pose graph.

use crate::laser::PreparedScan;
use crate::pose::Pose2;

/// Most points of a scan the correlative search uses (every k-th hit beyond this).
pub const MAX_MATCH_POINTS: usize = 160;

/// One processed scan.
#[derive(Clone, serde::Serialize, serde::Deserialize)]
pub struct Node {
    /// Index of the filter step that processed it.
    pub step: usize,
    /// Its stamp, seconds.
    pub stamp: f64,
    /// The scan as the filter prepared it (laser frame); once a newer node is added, without
    /// its likelihood beams, which only the newest node's refinement reads.
    pub scan: PreparedScan,
    /// The laser's mount on the robot at that step.
    pub laser_offset: Pose2,
    /// Path length driven from the first node to this one, metres (by the filter's poses
    /// when the node was added).
    pub travel_m: f64,
}

impl Node {
    /// The scan's hit points in the robot frame, at most [`MAX_MATCH_POINTS`] of them.
    pub fn match_points(&self) -> Vec<[f64; 2]> {
        let hits = &self.scan.hit_points;
        let every = hits.len().div_ceil(MAX_MATCH_POINTS).max(1);
        hits.iter()
            .step_by(every)
            .map(|p| {
                let (x, y) = self.laser_offset.transform_point(p[0], p[1]);
                [x, y]
            })
            .collect()
    }
}
