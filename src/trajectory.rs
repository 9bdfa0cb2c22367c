//! A particle's path as a shared linked list (resampling copies one pointer, not the path),
//! and the poses of the steps between its processed ones.

use std::sync::Arc;

use crate::pose::Pose2;

mod saved;
pub use saved::SavedPaths;

struct PathNode {
    pose: Pose2,
    step: usize,
    parent: Option<Arc<PathNode>>,
}

/// The poses of a particle at its processed steps, newest first, shared with its ancestors.
#[derive(Clone, Default)]
pub struct ParticlePath {
    head: Option<Arc<PathNode>>,
}

impl ParticlePath {
    /// Appends the pose the particle had at step `step` (index of the `step` call).
    pub fn push(&mut self, step: usize, pose: Pose2) {
        let parent = self.head.take();
        self.head = Some(Arc::new(PathNode { pose, step, parent }));
    }

    /// `(step, pose)` from the newest to the oldest.
    pub fn iter(&self) -> impl Iterator<Item = (usize, Pose2)> + '_ {
        std::iter::successors(self.head.as_deref(), |n| n.parent.as_deref())
            .map(|n| (n.step, n.pose))
    }

    /// The newest pose.
    pub fn last(&self) -> Option<(usize, Pose2)> {
        self.head.as_deref().map(|n| (n.step, n.pose))
    }
}

impl Drop for ParticlePath {
    // Iterative, so dropping a path of a million steps cannot overflow the stack.
    fn drop(&mut self) {
        let mut next = self.head.take();
        while let Some(node) = next {
            match Arc::try_unwrap(node) {
                Ok(mut n) => next = n.parent.take(),
                Err(_) => break,
            }
        }
    }
}

/// How the steps the filter did not process get their poses in a trajectory.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Between {
    /// Odometry from the last processed pose (what the filter knew at the time).
    Forward,
    /// The correction (map pose against odometry) blended from the last processed step to
    /// the next one in proportion to the motion between them, so the correction a processed
    /// scan makes is spread over the motion that accumulated it, not put on its last step.
    Interpolated,
    /// [`Interpolated`](Self::Interpolated), then smoothed by least squares over odometry and
    /// the processed poses ([`crate::smoother`]): processed poses move too, by about their
    /// own error.
    Smoothed,
}

/// The motion of the increment `d` (metres): its path length plus `metres_per_radian` × its
/// rotation (radians), in absolute value. The trajectory's one measure of how far a step went.
#[inline]
pub fn step_motion(d: &Pose2, metres_per_radian: f64) -> f64 {
    d.x.hypot(d.y) + metres_per_radian * d.theta.abs()
}

/// The pose of every step, filled as `between` says (`Smoothed` fills like `Interpolated`;
/// the smoothing itself is [`crate::smoother::smooth`]). `processed[i]` is the particle's pose at processed step `i`
/// (`None` for the others; step 0 must be processed); `odom` and `stamps` are every step's
/// odometry pose and time (s). Motion is measured as path length (m) plus
/// `metres_per_radian` × rotation (rad), both summed in absolute value.
pub fn fill_steps(
    processed: &[Option<Pose2>],
    odom: &[Pose2],
    stamps: &[f64],
    metres_per_radian: f64,
    between: Between,
) -> Vec<Pose2> {
    let n = processed.len();
    let mut motion = vec![0.0; n];
    for i in 1..n {
        motion[i] = motion[i - 1] + step_motion(&odom[i - 1].relative(&odom[i]), metres_per_radian);
    }
    // next[i]: the first processed step after i.
    let mut next = vec![None; n];
    let mut upcoming = None;
    for i in (0..n).rev() {
        next[i] = upcoming;
        if processed[i].is_some() {
            upcoming = Some(i);
        }
    }
    let mut out = Vec::with_capacity(n);
    let mut last: Option<usize> = None;
    for i in 0..n {
        if let Some(p) = processed[i] {
            out.push(p);
            last = Some(i);
            continue;
        }
        let a = last.unwrap_or(0);
        let from_a = processed[a]
            .unwrap_or_default()
            .compose(&odom[a].relative(&odom[i]));
        let b = match (between, next[i]) {
            (Between::Interpolated | Between::Smoothed, Some(b)) => b,
            _ => {
                out.push(from_a);
                continue;
            }
        };
        let from_b = processed[b]
            .unwrap_or_default()
            .compose(&odom[b].relative(&odom[i]));
        let span = motion[b] - motion[a];
        let w = if span > 1e-12 {
            (motion[i] - motion[a]) / span
        } else if stamps[b] > stamps[a] {
            (stamps[i] - stamps[a]) / (stamps[b] - stamps[a])
        } else {
            0.0
        }
        .clamp(0.0, 1.0);
        out.push(from_a.interpolate(&from_b, w));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_spreads_the_correction_over_the_motion() {
        // Odometry drives 0, 1, 2, 3 m along x; the processed steps 0 and 3 say the robot
        // really went 3.3 m (and turned 0.3 rad): steps 1 and 2 get a third and two thirds.
        let odom: Vec<Pose2> = (0..4).map(|i| Pose2::new(i as f64, 0.0, 0.0)).collect();
        let stamps = [0.0, 1.0, 2.0, 3.0];
        let processed = [
            Some(Pose2::IDENTITY),
            None,
            None,
            Some(Pose2::new(3.3, 0.0, 0.3)),
        ];
        let fwd = fill_steps(&processed, &odom, &stamps, 2.0, Between::Forward);
        assert!((fwd[2].x - 2.0).abs() < 1e-12 && fwd[2].theta == 0.0);
        let int = fill_steps(&processed, &odom, &stamps, 2.0, Between::Interpolated);
        // From step 3 backwards: 3.3 m, heading 0.3, minus 1 m of odometry along that heading.
        let from_b = Pose2::new(3.3, 0.0, 0.3).compose(&Pose2::new(-1.0, 0.0, 0.0));
        let expect_x = 2.0 + (2.0 / 3.0) * (from_b.x - 2.0);
        assert!((int[2].x - expect_x).abs() < 1e-12, "{:?}", int[2]);
        assert!((int[2].theta - 0.2).abs() < 1e-12);
        assert!((int[1].theta - 0.1).abs() < 1e-12);
        assert_eq!(int[0], Pose2::IDENTITY);
        assert_eq!(int[3], processed[3].unwrap());
        // Steps after the last processed one follow odometry either way.
        let processed = [Some(Pose2::new(0.5, 0.0, 0.0)), None, None, None];
        let int = fill_steps(&processed, &odom, &stamps, 2.0, Between::Interpolated);
        assert!((int[3].x - 3.5).abs() < 1e-12);
    }

    #[test]
    fn shared_paths_and_long_drop() {
        let mut a = ParticlePath::default();
        for i in 0..3 {
            a.push(i, Pose2::new(i as f64, 0.0, 0.0));
        }
        let mut b = a.clone();
        b.push(3, Pose2::new(9.0, 0.0, 0.0));
        assert_eq!(a.iter().map(|(s, _)| s).collect::<Vec<_>>(), vec![2, 1, 0]);
        assert_eq!(
            b.iter().map(|(s, _)| s).collect::<Vec<_>>(),
            vec![3, 2, 1, 0]
        );
        drop(b);
        assert_eq!(a.last().unwrap().0, 2);
        let mut long = ParticlePath::default();
        for i in 0..1_000_000 {
            long.push(i, Pose2::IDENTITY);
        }
        drop(long);
    }
}
