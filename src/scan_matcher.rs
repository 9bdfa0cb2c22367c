//! Hill-climbing scan matcher: from a predicted pose, try steps of ±x, ±y (world axes) and ±θ,
//! move to the best improving one, halve the steps when none improves, and stop after
//! `iterations` halvings. The objective is the beam-endpoint matcher score.

use crate::grid::OccupancyGrid;
use crate::laser::PreparedScan;
use crate::likelihood::{evaluate_robot_pose, BeamEvaluation, BeamModel};
use crate::pose::Pose2;

/// Scan matcher parameters.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct MatcherParams {
    /// Initial translation step, metres (GMapping `lstep`).
    pub linear_step: f64,
    /// Initial rotation step, radians (GMapping `astep`).
    pub angular_step: f64,
    /// Number of step halvings before stopping (GMapping `iterations`).
    pub iterations: u32,
    /// Matches scoring at or below this count as failed (GMapping `minimumScore`).
    pub min_score: f64,
    /// Safety cap on the poses one match tries: every candidate counts, including a move
    /// back to the previous pose that is skipped because its score is known.
    pub max_evaluations: u32,
}

/// Outcome of one match.
#[derive(Clone, Copy, Debug)]
pub struct MatchResult {
    /// Best robot pose found.
    pub pose: Pose2,
    /// Evaluation of the scan at `pose`.
    pub evaluation: BeamEvaluation,
    /// Poses actually evaluated (a skipped move back is not counted).
    pub evaluations: u32,
    /// Whether the score exceeded `min_score`.
    pub converged: bool,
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
    // `max_evaluations` counts every move tried, skipped or not, so the cap ends a match
    // where it always did and the matches do not depend on the skipping below.
    let mut moves_tried = 1u32;
    let mut lstep = params.linear_step;
    let mut astep = params.angular_step;
    let mut halvings = 0u32;
    // The pose `best_pose` was reached from. A move back to exactly that pose (the opposite
    // of the last move, unless rounding in `(x + l) − l` says otherwise) would score what it
    // scored before, lower than `best`, so it is not evaluated again. Only the exact pose is
    // skipped: a pose one rounding step away can fall in another cell and score otherwise.
    let mut came_from: Option<Pose2> = None;
    while halvings < params.iterations && moves_tried < params.max_evaluations {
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
            moves_tried += 1;
            let candidate = Pose2::new(best_pose.x + dx, best_pose.y + dy, best_pose.theta + dt);
            if came_from == Some(candidate) {
                continue;
            }
            let ev = evaluate_robot_pose(model, grid, scan, laser_offset, &candidate);
            evaluations += 1;
            let to_beat = improved.map_or(best.score, |(_, e)| e.score);
            if ev.score > to_beat {
                improved = Some((candidate, ev));
            }
        }
        match improved {
            Some((p, ev)) => {
                came_from = Some(best_pose);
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
    use crate::likelihood::BeamModelParams;
    use crate::map_update::integrate_scan;
    use crate::synthetic::{laser360, Room};

    const TRUTH: Pose2 = Pose2 {
        x: 3.1,
        y: 2.05,
        theta: 0.2,
    };

    /// The room mapped from a few poses around [`TRUTH`], as a robot would have; the model,
    /// the matcher's parameters and the scan taken at the truth.
    fn setup() -> (OccupancyGrid, BeamModel, MatcherParams, PreparedScan) {
        let room = Room::new();
        let laser = laser360();
        let mut grid = OccupancyGrid::new(0.05, 0.25);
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
        let scan = PreparedScan::new(&laser, &room.scan(&laser, &TRUTH), 8.0, 0, false);
        (grid, model, params, scan)
    }

    /// The hill climb as the module documentation states it, every move evaluated, the cap
    /// checked before each round of six moves; `(pose, score, evaluations, moves made)`.
    fn plain_hill_climb(
        model: &BeamModel,
        grid: &OccupancyGrid,
        scan: &PreparedScan,
        start: Pose2,
        params: &MatcherParams,
    ) -> (Pose2, f64, u32, u32) {
        let eval = |p: &Pose2| evaluate_robot_pose(model, grid, scan, &Pose2::IDENTITY, p).score;
        let (mut pose, mut score, mut evaluations, mut moves) = (start, eval(&start), 1, 0);
        let (mut l, mut a, mut halvings) = (params.linear_step, params.angular_step, 0);
        while halvings < params.iterations && evaluations < params.max_evaluations {
            let mut next: Option<(Pose2, f64)> = None;
            for (dx, dy, dt) in [(l, 0., 0.), (-l, 0., 0.), (0., l, 0.), (0., -l, 0.)]
                .into_iter()
                .chain([(0., 0., a), (0., 0., -a)])
            {
                let c = Pose2::new(pose.x + dx, pose.y + dy, pose.theta + dt);
                let s = eval(&c);
                evaluations += 1;
                if s > next.map_or(score, |(_, b)| b) {
                    next = Some((c, s));
                }
            }
            match next {
                Some((p, s)) => {
                    (pose, score) = (p, s);
                    moves += 1;
                }
                None => (l, a, halvings) = (l * 0.5, a * 0.5, halvings + 1),
            }
        }
        (pose, score, evaluations, moves)
    }

    #[test]
    fn skipping_the_way_back_changes_nothing_but_the_work() {
        let (grid, model, mut params, scan) = setup();
        let starts = [
            (0.12, -0.05, 0.06),
            (-0.1, 0.08, -0.04),
            (0.0, 0.15, 0.0),
            (0.3, 0.2, 0.1),
        ];
        // 400: the cap never binds; the small caps end the climbs early, mid-descent
        for cap in [400, 100, 60, 40, 30, 13] {
            params.max_evaluations = cap;
            for (dx, dy, dt) in starts {
                let start = Pose2::new(TRUTH.x + dx, TRUTH.y + dy, TRUTH.theta + dt);
                let m = match_scan(&model, &grid, &scan, &Pose2::IDENTITY, start, &params);
                let (pose, score, evaluations, moves) =
                    plain_hill_climb(&model, &grid, &scan, start, &params);
                assert_eq!(
                    (m.pose, m.evaluation.score),
                    (pose, score),
                    "cap {cap}, {start:?}"
                );
                // at most one evaluation fewer after each move made (none where rounding
                // does not lead back exactly, or after a last move the cap ends the climb on)
                assert!(moves > 0);
                let saved = evaluations - m.evaluations;
                assert!(saved <= moves, "cap {cap}, {start:?}");
                if cap == 400 {
                    assert!(saved * 2 > moves, "saved {saved} of {moves}, {start:?}");
                }
            }
        }
    }

    #[test]
    fn synthetic_room_match_converges_from_offset() {
        let (grid, model, params, scan) = setup();
        let truth = TRUTH;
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
