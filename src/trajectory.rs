//! A particle's path as a shared linked list: resampling copies one pointer, not the path.

use std::sync::Arc;

use crate::pose::Pose2;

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

#[cfg(test)]
mod tests {
    use super::*;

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
