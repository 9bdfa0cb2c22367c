//! The loop closer: keeps a node per processed scan, looks for loop closures, checks them,
//! and optimises the pose graph when one is accepted (docs/LOOP_CLOSURE.md).
//!
//! Node poses have two sources. Up to the last applied correction they are the graph's (the
//! optimised poses, which the filter was re-seeded on); after it they are the filter's own
//! best particle path, read anew at each step, so the back end always works on the filter's
//! current best estimate. The edges between consecutive nodes of that recent part are taken
//! from the same path when a correction is computed, and kept once it is applied.

use std::sync::Arc;

use crate::grid::OccupancyGrid;
use crate::likelihood::BeamModel;
use crate::loop_closure::correlative::{best_pose, runner_up, SearchWindow};
use crate::loop_closure::node::Node;
use crate::loop_closure::params::{
    LoopClosureParams, AGREE, AMBIGUITY_APART, AMBIGUITY_RATIO, APPLY_THRESHOLD,
    CONSISTENCY_WINDOW, DETECTION_INTERVAL, LOOP_STD, PYRAMID_DEPTH, REST_AFTER_CLOSURE,
    STEP_STD_THETA, STEP_STD_XY, SUBMAP_CACHE, SUBMAP_HALF_TRAVEL_M, SUBMAP_STRIDE_M,
};
use crate::loop_closure::pose_graph::{
    chi2, diagonal_information, Edge, OptimizerParams, PoseGraph,
};
use crate::loop_closure::submap::{grid_of, Submap};
use crate::pose::{wrap_angle, Pose2};
use crate::scan_matcher::{match_scan, MatcherParams};

/// The nodes a submap was built from, with the poses it was built at.
type SubmapMembers = Vec<(usize, Pose2)>;

/// An accepted loop closure.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Closure {
    /// The older node's filter step.
    pub from_step: usize,
    /// The newer node's filter step (the scan that closed the loop).
    pub to_step: usize,
    /// Stamps of the two steps, seconds.
    pub from_stamp: f64,
    /// See `from_stamp`.
    pub to_stamp: f64,
    /// Where the newer pose lies seen from the older one (`older⁻¹ ⊕ newer`), as matched.
    pub relative: Pose2,
    /// The match's score (mean hit likelihood, 0–1).
    pub score: f64,
}

/// A match waiting for a second one that agrees with it.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
struct Candidate {
    closure: Closure,
    from_node: usize,
    to_node: usize,
    /// The newer node's pose as matched, and as the filter had it (map frame).
    matched: Pose2,
    estimate: Pose2,
}

impl Candidate {
    /// Whether the correction this candidate asks for (estimate → matched), applied to the
    /// pose `estimate`, lands within [`AGREE`] of `matched`.
    fn agrees_with(&self, estimate: &Pose2, matched: &Pose2) -> bool {
        let correction = self.matched.compose(&self.estimate.inverse());
        let moved = correction.compose(estimate);
        moved.distance(matched) < AGREE.0 && wrap_angle(moved.theta - matched.theta).abs() < AGREE.1
    }
}

/// What the loop closer did at the last step.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StepCounts {
    /// Closures accepted.
    pub accepted: usize,
    /// Candidates rejected: no match above the score, an ambiguous match, one that no other
    /// agreed with in time, or one the optimised graph disagreed with.
    pub rejected: usize,
}

/// The back end's state.
#[derive(Clone, serde::Serialize, serde::Deserialize)]
pub struct LoopCloser {
    params: LoopClosureParams,
    model: BeamModel,
    matcher: MatcherParams,
    nodes: Vec<Node>,
    /// Graph poses of the first `anchored.len()` nodes.
    anchored: Vec<Pose2>,
    /// Edges among anchored nodes, and every loop edge.
    edges: Vec<Edge>,
    /// The filter's pose at the last node, for the path length.
    last_pose: Option<Pose2>,
    accepted: Vec<Closure>,
    /// Matches awaiting agreement.
    pending: Vec<Candidate>,
    /// Recently accepted matches (a later match may agree with one of them alone).
    recent: Vec<Candidate>,
    counts: StepCounts,
    total_rejected: usize,
    /// Submaps built lately, the most recently used last, with the nodes and poses they were
    /// built from. A cache: not saved, as a submap built again is the same.
    #[serde(skip)]
    submaps: Vec<(SubmapMembers, Arc<Submap>)>,
    /// Detection rests until this node (after an accepted closure).
    rest_until: usize,
}

impl LoopCloser {
    /// A loop closer with the filter's scan model and matcher (for the refinement).
    pub fn new(params: LoopClosureParams, model: BeamModel, matcher: MatcherParams) -> Self {
        Self {
            params,
            model,
            matcher,
            nodes: Vec::new(),
            anchored: Vec::new(),
            edges: Vec::new(),
            last_pose: None,
            accepted: Vec::new(),
            pending: Vec::new(),
            recent: Vec::new(),
            counts: StepCounts::default(),
            total_rejected: 0,
            submaps: Vec::new(),
            rest_until: 0,
        }
    }

    /// The closures accepted so far, oldest first.
    pub fn closures(&self) -> &[Closure] {
        &self.accepted
    }

    /// Candidates rejected so far.
    pub fn rejected_count(&self) -> usize {
        self.total_rejected
    }

    /// What the last step did.
    pub fn step_counts(&self) -> StepCounts {
        self.counts
    }

    /// How many nodes' poses the filter's best path must supply to [`after_step`]: those
    /// after the last applied correction.
    ///
    /// [`after_step`]: Self::after_step
    pub fn recent_len(&self) -> usize {
        self.nodes.len() - self.anchored.len()
    }

    /// The filter steps of every node, oldest first.
    pub fn node_steps(&self) -> impl Iterator<Item = usize> + '_ {
        self.nodes.iter().map(|n| n.step)
    }

    /// The map of every node's scan at `poses` (one per node).
    pub fn map_at(&self, poses: &[Pose2]) -> OccupancyGrid {
        grid_of(
            self.params.resolution,
            self.params.occ_threshold,
            self.nodes.iter().zip(poses),
        )
    }

    /// Adds the node of a processed scan; `pose` is the filter's best pose at it.
    pub fn add_node(&mut self, mut node: Node, pose: &Pose2) {
        let last_travel = self.nodes.last().map_or(0.0, |n| n.travel_m);
        node.travel_m = last_travel + self.last_pose.map_or(0.0, |p| p.distance(pose));
        self.last_pose = Some(*pose);
        // Only the newest node's scan is matched with the filter's matcher (the refinement of
        // its own closure); the older ones serve the submaps, which take hits and free rays.
        if let Some(previous) = self.nodes.last_mut() {
            previous.scan.likelihood_beams = Vec::new();
        }
        self.nodes.push(node);
    }

    /// Looks for a closure at the newest node. `recent` are the filter's best poses of the
    /// nodes after the last applied correction ([`recent_len`](Self::recent_len) of them,
    /// oldest first). Returns every node's corrected pose when a closure was accepted and
    /// moved the newest pose by more than [`APPLY_THRESHOLD`]: the filter then rebuilds its
    /// map from them ([`map_at`](Self::map_at)) and re-seeds its particles.
    pub fn after_step(&mut self, recent: &[Pose2]) -> Option<Vec<Pose2>> {
        debug_assert_eq!(recent.len(), self.recent_len());
        self.counts = StepCounts::default();
        let k = self.nodes.len().checked_sub(1)?;
        self.expire(k);
        if k % DETECTION_INTERVAL != 0 || k < self.rest_until {
            return None;
        }
        let poses: Vec<Pose2> = self.anchored.iter().chain(recent).copied().collect();
        let candidate = self.detect(k, &poses)?;
        let partner = self
            .pending
            .iter()
            .position(|c| c.agrees_with(&candidate.estimate, &candidate.matched));
        let agreed = partner.is_some()
            || self
                .recent
                .iter()
                .any(|c| c.agrees_with(&candidate.estimate, &candidate.matched));
        if !agreed {
            self.pending.push(candidate);
            return None;
        }
        let mut accepted = vec![candidate];
        if let Some(i) = partner {
            accepted.insert(0, self.pending.remove(i));
        }
        self.accept(&accepted, &poses)
    }

    /// Rejects the pending candidates that waited too long.
    fn expire(&mut self, k: usize) {
        let before = self.pending.len();
        self.pending.retain(|c| c.to_node + CONSISTENCY_WINDOW >= k);
        let expired = before - self.pending.len();
        self.reject(expired);
        self.recent.retain(|c| c.to_node + CONSISTENCY_WINDOW >= k);
    }

    fn reject(&mut self, n: usize) {
        self.counts.rejected += n;
        self.total_rejected += n;
    }

    /// The best match of node `k` against the submap of its nearest old candidate, if it
    /// passes the score and is unambiguous.
    fn detect(&mut self, k: usize, poses: &[Pose2]) -> Option<Candidate> {
        let p = self.params;
        let travel_k = self.nodes[k].travel_m;
        let pose_k = poses[k];
        // The old node nearest to the current pose relative to its search radius.
        let mut best: Option<(f64, usize)> = None;
        for (j, node) in self.nodes[..k].iter().enumerate() {
            let back = travel_k - node.travel_m;
            if back < p.min_travel_m {
                break; // travel only grows along the nodes
            }
            let (radius, _) = p.window(back);
            let ratio = poses[j].distance(&pose_k) / radius;
            if ratio <= 1.0 && best.is_none_or(|(r, _)| ratio < r) {
                best = Some((ratio, j));
            }
        }
        let (_, j) = best?;
        let travel_j = self.nodes[j].travel_m;
        let Some(submap) = self.submap_near(travel_j, travel_k, poses) else {
            self.reject(1);
            return None;
        };
        let points = self.nodes[k].match_points();
        let (linear, angular) = p.window(travel_k - travel_j);
        let window = SearchWindow { linear, angular };
        let Some(found) = best_pose(&submap.lookup, &points, &pose_k, &window, p.min_score) else {
            self.reject(1);
            return None;
        };
        let floor = AMBIGUITY_RATIO * found.score;
        if runner_up(
            &submap.lookup,
            &points,
            &pose_k,
            &window,
            &found,
            floor,
            AMBIGUITY_APART,
        )
        .is_some()
        {
            self.reject(1);
            return None;
        }
        // Refine below the cell size with the filter's own matcher on the submap.
        let node = &self.nodes[k];
        let refined = match_scan(
            &self.model,
            &submap.grid,
            &node.scan,
            &node.laser_offset,
            found.pose,
            &self.matcher,
        );
        let matched = if refined.converged
            && refined.pose.distance(&found.pose) <= 2.0 * p.resolution
            && submap.lookup.score(&points, &refined.pose) >= found.score - 0.05
        {
            refined.pose
        } else {
            found.pose
        };
        let from = &self.nodes[j];
        Some(Candidate {
            closure: Closure {
                from_step: from.step,
                to_step: node.step,
                from_stamp: from.stamp,
                to_stamp: node.stamp,
                relative: poses[j].relative(&matched),
                score: found.score,
            },
            from_node: j,
            to_node: k,
            matched,
            estimate: pose_k,
        })
    }

    /// The submap of the path segment around `travel_j` (metres along the path): the nodes
    /// within [`SUBMAP_HALF_TRAVEL_M`] of the segment's centre, all at least `min_travel_m`
    /// behind `travel_k`, at `poses`. Segments are [`SUBMAP_STRIDE_M`] long, so consecutive
    /// candidates share a submap; one built before is reused while its nodes and their poses
    /// are exactly the same.
    fn submap_near(
        &mut self,
        travel_j: f64,
        travel_k: f64,
        poses: &[Pose2],
    ) -> Option<Arc<Submap>> {
        let p = self.params;
        let centre = ((travel_j / SUBMAP_STRIDE_M).floor() + 0.5) * SUBMAP_STRIDE_M;
        let members: SubmapMembers = self
            .nodes
            .iter()
            .enumerate()
            .take_while(|(_, n)| travel_k - n.travel_m >= p.min_travel_m)
            .filter(|(_, n)| (n.travel_m - centre).abs() <= SUBMAP_HALF_TRAVEL_M)
            .map(|(i, _)| (i, poses[i]))
            .collect();
        if let Some(i) = self.submaps.iter().position(|(m, _)| *m == members) {
            let hit = self.submaps.remove(i);
            let submap = Arc::clone(&hit.1);
            self.submaps.push(hit);
            return Some(submap);
        }
        let submap = Arc::new(Submap::build(
            p.resolution,
            p.occ_threshold,
            PYRAMID_DEPTH,
            members.iter().map(|(i, pose)| (&self.nodes[*i], pose)),
        )?);
        if self.submaps.len() == SUBMAP_CACHE {
            self.submaps.remove(0);
        }
        self.submaps.push((members, Arc::clone(&submap)));
        Some(submap)
    }

    /// The edge between consecutive nodes `i − 1` and `i` at `poses`.
    fn step_edge(i: usize, poses: &[Pose2]) -> Edge {
        let z = poses[i - 1].relative(&poses[i]);
        let d = z.x.hypot(z.y);
        let std_xy = STEP_STD_XY.0 + STEP_STD_XY.1 * d;
        let std_theta = STEP_STD_THETA.0 + STEP_STD_THETA.1 * d + STEP_STD_THETA.2 * z.theta.abs();
        Edge {
            from: i - 1,
            to: i,
            measurement: z,
            information: diagonal_information(std_xy, std_theta),
            robust: false,
        }
    }

    /// Adds the closures to the graph; optimises and returns the corrected poses when the
    /// correction they ask for is large enough to apply.
    fn accept(&mut self, candidates: &[Candidate], poses: &[Pose2]) -> Option<Vec<Pose2>> {
        let first_new_edge = self.edges.len();
        for c in candidates {
            self.edges.push(Edge {
                from: c.from_node,
                to: c.to_node,
                measurement: c.closure.relative,
                information: diagonal_information(LOOP_STD.0, LOOP_STD.1),
                robust: true,
            });
        }
        let newest = candidates[candidates.len() - 1];
        let (dx, dth) = (
            newest.matched.distance(&newest.estimate),
            wrap_angle(newest.matched.theta - newest.estimate.theta).abs(),
        );
        let record = |this: &mut Self| {
            for c in candidates {
                this.accepted.push(c.closure);
                this.counts.accepted += 1;
            }
            this.rest_until = newest.to_node + REST_AFTER_CLOSURE;
        };
        if dx < APPLY_THRESHOLD.0 && dth < APPLY_THRESHOLD.1 {
            record(self);
            self.recent.push(newest);
            return None;
        }
        let start = self.anchored.len().max(1);
        let recent_edges: Vec<Edge> = (start..poses.len())
            .map(|i| Self::step_edge(i, poses))
            .collect();
        let mut graph = PoseGraph {
            nodes: poses.to_vec(),
            edges: self.edges.iter().chain(&recent_edges).copied().collect(),
        };
        let params = OptimizerParams::default();
        let optimised = graph.optimize(&params).is_some();
        // The graph must agree with the new closures: a closure the optimum leaves beyond the
        // kernel's width was outvoted by the rest of the graph.
        let limit = params.cauchy_width * params.cauchy_width;
        let consistent = optimised
            && self.edges[first_new_edge..]
                .iter()
                .all(|e| chi2(e, &graph.nodes[e.from], &graph.nodes[e.to]) <= limit);
        if !consistent {
            self.edges.truncate(first_new_edge);
            self.reject(candidates.len());
            return None;
        }
        record(self);
        self.edges.extend(recent_edges);
        self.anchored = graph.nodes.clone();
        self.pending.clear();
        // After the correction the filter's pose is the optimised one: a later match that
        // asks for no further correction agrees with it.
        let k = poses.len() - 1;
        let now = graph.nodes[k];
        self.recent = vec![Candidate {
            matched: now,
            estimate: now,
            to_node: k,
            ..newest
        }];
        self.last_pose = Some(now);
        Some(graph.nodes)
    }
}
