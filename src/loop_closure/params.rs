//! The loop closure's parameters: the four a user sets (fields of [`crate::SlamConfig`]) and
//! the fixed ones, each written here once with the reason for its value
//! (docs/LOOP_CLOSURE.md).

use crate::config::SlamConfig;

/// Search radius around a candidate's pose before any travel, metres.
pub const BASE_RADIUS_M: f64 = 1.0;
/// Growth of the search radius with the path driven since the candidate, metres per metre:
/// odometry-class drift (a few per cent of the distance).
pub const RADIUS_PER_METRE: f64 = 0.05;
/// Rotation window before any travel, radians.
pub const BASE_ANGLE_RAD: f64 = 0.1;
/// Growth of the rotation window with the path since the candidate, radians per metre.
pub const ANGLE_PER_METRE: f64 = 0.004;
/// The rotation window at most, radians (about 23°).
pub const MAX_ANGLE_RAD: f64 = 0.4;
/// The submap holds the scans whose path position lies within this of the candidate's,
/// metres, on either side.
pub const SUBMAP_HALF_TRAVEL_M: f64 = 5.0;
/// Submaps are built per stretch of path this long, metres, centred on the stretch the
/// candidate lies in (so the candidate is within `SUBMAP_HALF_TRAVEL_M − SUBMAP_STRIDE_M / 2`
/// of the submap's edge and consecutive candidates share one submap).
pub const SUBMAP_STRIDE_M: f64 = 2.5;
/// Submaps kept for reuse.
pub const SUBMAP_CACHE: usize = 4;
/// After an accepted closure, detection rests for this many processed scans: the filter
/// agrees with the map there; the next closure would say the same.
pub const REST_AFTER_CLOSURE: usize = 6;
/// Levels of the max-pooled pyramid above the base: blocks of up to 2⁷ = 128 cells (6.4 m at
/// 0.05 m), enough for the widest window.
pub const PYRAMID_DEPTH: usize = 7;
/// A second fit of the scan elsewhere in the window scoring at least this fraction of the
/// best makes the match ambiguous, and it is rejected (perceptual aliasing, or a corridor
/// that fits at several places along itself). Not closer to 1: the search's angular step
/// alone can cost a true fit 10 % of its score (correlative.rs's tests).
pub const AMBIGUITY_RATIO: f64 = 0.8;
/// How far (metres, radians) from the best fit a second fit must lie to count as another.
pub const AMBIGUITY_APART: (f64, f64) = (1.0, 0.3);
/// Two closures agree when the corrections they ask for, applied to the newer node, land
/// within this (metres, radians) of each other.
pub const AGREE: (f64, f64) = (0.3, 0.06);
/// A candidate closure waits this many processed scans for another that agrees with it;
/// then it is rejected.
pub const CONSISTENCY_WINDOW: usize = 8;
/// A closure whose correction at the current pose is below this (metres, radians) is kept
/// in the graph but changes nothing now: no optimisation, no rebuilt map. About 3 σ of a
/// closure's own position error and 1.75 σ of its heading error ([`LOOP_STD`]): below that,
/// the correction is mostly the matcher's noise, and applying it made small, well-mapped
/// worlds worse (turtlebot3_house, docs/BENCHMARKS.md).
pub const APPLY_THRESHOLD: (f64, f64) = (0.15, 0.035);
/// Standard deviations of a consecutive-scan edge: a floor plus a part per metre driven
/// (metres; radians, with a part per radian turned).
pub const STEP_STD_XY: (f64, f64) = (0.005, 0.02);
/// See [`STEP_STD_XY`]: floor rad, rad per metre, rad per radian.
pub const STEP_STD_THETA: (f64, f64, f64) = (0.002, 0.01, 0.02);
/// Standard deviations of a loop-closure edge, metres and radians.
pub const LOOP_STD: (f64, f64) = (0.05, 0.02);
/// Loop detection runs at every this-many processed scans.
pub const DETECTION_INTERVAL: usize = 2;

/// The loop closure's settings taken from the filter configuration.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
pub struct LoopClosureParams {
    /// Map resolution, metres (submaps and the rebuilt map use the filter's).
    pub resolution: f64,
    /// Occupancy threshold of the map.
    pub occ_threshold: f32,
    /// A candidate lies at least this far back along the path, metres.
    pub min_travel_m: f64,
    /// The search radius at most, metres.
    pub max_radius_m: f64,
    /// Accept a match only above this score (mean hit likelihood, 0–1).
    pub min_score: f64,
}

impl LoopClosureParams {
    /// The settings of `config`.
    pub fn of(config: &SlamConfig) -> Self {
        Self {
            resolution: config.resolution,
            occ_threshold: config.occupancy_threshold(),
            min_travel_m: config.loop_min_travel,
            max_radius_m: config.loop_search_radius,
            min_score: config.loop_min_score,
        }
    }

    /// Search radius (metres) and rotation window (radians) for a candidate `travel_m`
    /// metres back along the path.
    pub fn window(&self, travel_m: f64) -> (f64, f64) {
        (
            (BASE_RADIUS_M + RADIUS_PER_METRE * travel_m).min(self.max_radius_m),
            (BASE_ANGLE_RAD + ANGLE_PER_METRE * travel_m).min(MAX_ANGLE_RAD),
        )
    }
}
