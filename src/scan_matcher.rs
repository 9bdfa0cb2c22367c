//! Hill-climbing scan matcher: from a predicted pose, try steps of ±x, ±y (world axes) and ±θ,
//! move to the best improving one, halve the steps when none improves, and stop after
//! `iterations` halvings. The objective is the beam-endpoint matcher score.

use crate::grid::OccupancyGrid;
use crate::laser::PreparedScan;
use crate::likelihood::{BeamEvaluation, BeamModel};
use crate::pose::Pose2;

/// Scan matcher parameters.
#[derive(Clone, Debug)]
pub struct MatcherParams {
    /// Initial translation step, metres (GMapping `lstep`).
    pub linear_step: f64,
    /// Initial rotation step, radians (GMapping `astep`).
    pub angular_step: f64,
    /// Number of step halvings before stopping (GMapping `iterations`).
    pub iterations: u32,
    /// Matches scoring at or below this count as failed (GMapping `minimumScore`).
    pub min_score: f64,
    /// Safety cap on pose evaluations per match.
    pub max_evaluations: u32,
}

/// Outcome of one match.
#[derive(Clone, Copy, Debug)]
pub struct MatchResult {
    /// Best robot pose found.
    pub pose: Pose2,
    /// Evaluation of the scan at `pose`.
    pub evaluation: BeamEvaluation,
    /// Pose evaluations spent.
    pub evaluations: u32,
    /// Whether the score exceeded `min_score`.
    pub converged: bool,
}

/// Scores the scan with the robot at `robot` (the laser at `robot ⊕ laser_offset`).
#[inline]
pub fn evaluate_robot_pose(
    model: &BeamModel,
    grid: &OccupancyGrid,
    scan: &PreparedScan,
    laser_offset: &Pose2,
    robot: &Pose2,
) -> BeamEvaluation {
    model.evaluate(grid, scan, &robot.compose(laser_offset))
}

/// Matches `scan` against `grid` starting from the robot pose `initial`.
pub fn match_scan(
    model: &BeamModel,
    grid: &OccupancyGrid,
    scan: &PreparedScan,
    laser_offset: &Pose2,
    initial: Pose2,
    params: &MatcherParams,
) -> MatchResult {
    let mut best_pose = initial;
    let mut best = evaluate_robot_pose(model, grid, scan, laser_offset, &initial);
    let mut evaluations = 1u32;
    let mut lstep = params.linear_step;
    let mut astep = params.angular_step;
    let mut halvings = 0u32;
    while halvings < params.iterations && evaluations < params.max_evaluations {
        let moves = [
            (lstep, 0.0, 0.0),
            (-lstep, 0.0, 0.0),
            (0.0, lstep, 0.0),
            (0.0, -lstep, 0.0),
            (0.0, 0.0, astep),
            (0.0, 0.0, -astep),
        ];
        let mut improved: Option<(Pose2, BeamEvaluation)> = None;
        for (dx, dy, dt) in moves {
            let candidate = Pose2::new(best_pose.x + dx, best_pose.y + dy, best_pose.theta + dt);
            let ev = evaluate_robot_pose(model, grid, scan, laser_offset, &candidate);
            evaluations += 1;
            let to_beat = improved.map_or(best.score, |(_, e)| e.score);
            if ev.score > to_beat {
                improved = Some((candidate, ev));
            }
        }
        match improved {
            Some((p, ev)) => {
                best_pose = p;
                best = ev;
            }
            None => {
                lstep *= 0.5;
                astep *= 0.5;
                halvings += 1;
            }
        }
    }
    MatchResult {
        pose: best_pose,
        evaluation: best,
        evaluations,
        converged: best.score > params.min_score,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::filter::integrate_scan;
    use crate::likelihood::BeamModelParams;
    use crate::synthetic::{laser360, Room};

    #[test]
    fn synthetic_room_match_converges_from_offset() {
        let room = Room::new();
        let laser = laser360();
        let truth = Pose2::new(3.1, 2.05, 0.2);
        let mut grid = OccupancyGrid::new(0.05);
        // Build the map from a few poses around the truth, as a robot would have.
        for p in [
            Pose2::new(3.0, 2.0, 0.0),
            Pose2::new(3.5, 2.2, 0.5),
            Pose2::new(2.5, 2.6, -0.4),
        ] {
            let scan = PreparedScan::new(&laser, &room.scan(&laser, &p), 8.0, 0, false);
            integrate_scan(&mut grid, &scan, &p);
        }
        let model = BeamModel::new(
            BeamModelParams {
                kernel: 1,
                score_sigma: 0.05,
                likelihood_sigma: 0.075,
                unmatched_distance: 0.2,
                occ_threshold: 0.25,
            },
            0.05,
        );
        let params = MatcherParams {
            linear_step: 0.05,
            angular_step: 0.05,
            iterations: 5,
            min_score: 0.0,
            max_evaluations: 400,
        };
        let scan = PreparedScan::new(&laser, &room.scan(&laser, &truth), 8.0, 0, false);
        let three_deg = 3f64.to_radians();
        for (dx, dy, dt) in [
            (0.1, 0.0, three_deg),
            (0.0, -0.1, -three_deg),
            (-0.07, 0.07, three_deg),
        ] {
            let start = Pose2::new(truth.x + dx, truth.y + dy, truth.theta + dt);
            let m = match_scan(&model, &grid, &scan, &Pose2::IDENTITY, start, &params);
            assert!(m.converged);
            assert!(
                m.pose.distance(&truth) < 0.05,
                "from {start:?}: {:?}",
                m.pose
            );
            assert!(
                crate::pose::wrap_angle(m.pose.theta - truth.theta).abs() < 0.5f64.to_radians(),
                "from {start:?}: {:?}",
                m.pose
            );
        }
    }
}
