//! The particles' paths in the form the state file keeps: every path node once, however many
//! particles descend from it, oldest first, each pointing to its parent by index. Loading
//! gives back paths that share exactly the nodes they shared.

use std::collections::HashMap;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::{ParticlePath, PathNode};
use crate::pose::Pose2;

/// One path node: its step, its pose and its parent's index in [`SavedPaths::nodes`] (always
/// lower than its own).
#[derive(Clone, Debug, Serialize, Deserialize)]
struct SavedNode {
    step: usize,
    pose: Pose2,
    parent: Option<u32>,
}

/// Paths with their shared nodes listed once.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct SavedPaths {
    nodes: Vec<SavedNode>,
    /// Each path's newest node, in the order given.
    heads: Vec<Option<u32>>,
}

impl SavedPaths {
    /// `paths` with every shared node stored once.
    pub fn of<'a>(paths: impl IntoIterator<Item = &'a ParticlePath>) -> Self {
        let mut index: HashMap<*const PathNode, u32> = HashMap::new();
        let mut nodes = Vec::new();
        let mut heads = Vec::new();
        for path in paths {
            // The nodes not stored yet, newest first; then stored oldest first, so that a
            // parent always comes before its children.
            let mut fresh = Vec::new();
            let mut next = path.head.as_ref();
            let mut parent = None;
            while let Some(n) = next {
                if let Some(&i) = index.get(&Arc::as_ptr(n)) {
                    parent = Some(i);
                    break;
                }
                fresh.push(n);
                next = n.parent.as_ref();
            }
            for n in fresh.into_iter().rev() {
                let i = nodes.len() as u32;
                nodes.push(SavedNode {
                    step: n.step,
                    pose: n.pose,
                    parent,
                });
                index.insert(Arc::as_ptr(n), i);
                parent = Some(i);
            }
            heads.push(path.head.as_ref().map(|n| index[&Arc::as_ptr(n)]));
        }
        Self { nodes, heads }
    }

    /// The paths back, sharing the nodes they shared; a message says what is wrong with a list
    /// no paths could have had.
    pub fn restore(&self) -> Result<Vec<ParticlePath>, String> {
        let mut built: Vec<Arc<PathNode>> = Vec::with_capacity(self.nodes.len());
        for (i, n) in self.nodes.iter().enumerate() {
            let parent = match n.parent {
                None => None,
                Some(p) if (p as usize) < i => Some(Arc::clone(&built[p as usize])),
                Some(p) => return Err(format!("path node {i} has parent {p}, not an older node")),
            };
            built.push(Arc::new(PathNode {
                pose: n.pose,
                step: n.step,
                parent,
            }));
        }
        self.heads
            .iter()
            .map(|h| match h {
                None => Ok(ParticlePath::default()),
                Some(i) => built
                    .get(*i as usize)
                    .map(|n| ParticlePath {
                        head: Some(Arc::clone(n)),
                    })
                    .ok_or_else(|| format!("path head {i} of {} nodes", built.len())),
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shared_nodes_are_stored_once_and_shared_again() {
        let mut a = ParticlePath::default();
        for i in 0..3 {
            a.push(i, Pose2::new(i as f64, 0.0, 0.0));
        }
        let mut b = a.clone();
        b.push(3, Pose2::new(9.0, 1.0, 0.5));
        let empty = ParticlePath::default();
        let saved = SavedPaths::of([&a, &b, &empty]);
        assert_eq!(saved.nodes.len(), 4);
        let back = saved.restore().unwrap();
        let steps = |p: &ParticlePath| p.iter().collect::<Vec<_>>();
        assert_eq!(steps(&back[0]), steps(&a));
        assert_eq!(steps(&back[1]), steps(&b));
        assert!(back[2].last().is_none());
        // b's parent is a's head, the same node.
        let a_head = back[0].head.as_ref().unwrap();
        let b_parent = back[1].head.as_ref().unwrap().parent.as_ref().unwrap();
        assert!(Arc::ptr_eq(a_head, b_parent));
    }

    #[test]
    fn a_parent_that_is_not_older_is_refused() {
        let mut a = ParticlePath::default();
        a.push(0, Pose2::IDENTITY);
        a.push(1, Pose2::IDENTITY);
        let mut saved = SavedPaths::of([&a]);
        saved.nodes[0].parent = Some(1);
        assert!(saved.restore().err().unwrap().contains("parent"));
        let mut saved = SavedPaths::of([&a]);
        saved.heads[0] = Some(5);
        assert!(saved.restore().is_err());
    }
}
