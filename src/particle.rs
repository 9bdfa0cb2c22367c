//! One particle of the filter: a pose, its weights, its own map and its path.

use crate::grid::OccupancyGrid;
use crate::pose::Pose2;
use crate::trajectory::ParticlePath;

/// One hypothesis: a pose, a weight, its own (shared-tile) map and its path.
#[derive(Clone)]
pub struct Particle {
    /// Pose at the last processed scan, map frame.
    pub pose: Pose2,
    /// Log weight since the last resampling (normalised so the largest is 0).
    pub log_weight: f64,
    /// Sum of all weight increments along the particle's ancestry; picks the best particle.
    pub path_log_weight: f64,
    /// The particle's own map (tiles shared with its relatives until written).
    pub grid: OccupancyGrid,
    /// The particle's processed poses, shared with its ancestors.
    pub path: ParticlePath,
}
