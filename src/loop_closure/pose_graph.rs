//! The pose graph and its optimisation (docs/LOOP_CLOSURE.md, "The back end").
//!
//! Nodes are robot poses (map frame); an edge says where node `to` lies seen from node `from`
//! (`from⁻¹ ⊕ to`), with an information matrix (the inverse covariance of that relative pose,
//! in the order x m, y m, θ rad). Node 0 is held fixed: it defines the map frame.
//!
//! [`PoseGraph::optimize`] minimises Σ eᵀ Ω e over the nodes by Levenberg–Marquardt. The
//! residual of an edge is `e = t2v(z⁻¹ ⊕ (x_from⁻¹ ⊕ x_to))` and its Jacobians are the usual
//! closed forms of SE(2) (Grisetti, Kümmerle, Stachniss and Burgard, "A tutorial on
//! graph-based SLAM", 2010, section IV). The sparse normal equations are solved by faer's
//! sparse Cholesky factorisation (its symbolic analysis orders the unknowns to limit fill-in).
//!
//! Edges marked robust (the loop closures) are weighted by the Cauchy kernel
//! ρ(s) = c² log(1 + s / c²) on s = eᵀ Ω e (iteratively reweighted least squares), so a false
//! closure that disagrees with the rest of the graph pulls with a force that fades with its
//! error instead of growing with it.

use std::collections::BTreeMap;

use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};
use nalgebra::{Matrix3, Vector3};

use crate::pose::Pose2;

/// One relative-pose constraint between two nodes.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
pub struct Edge {
    /// The node the measurement is taken from.
    pub from: usize,
    /// The node measured.
    pub to: usize,
    /// Where `to` lies seen from `from` (`from⁻¹ ⊕ to`).
    pub measurement: Pose2,
    /// Inverse covariance of the measurement (x m, y m, θ rad).
    pub information: Matrix3<f64>,
    /// Whether the Cauchy kernel down-weights it (loop closures).
    pub robust: bool,
}

/// When [`PoseGraph::optimize`] stops, and the robust kernel's width.
#[derive(Clone, Copy, Debug)]
pub struct OptimizerParams {
    /// Levenberg–Marquardt iterations at most.
    pub max_iterations: usize,
    /// Stop when no unknown moves by more than this (metres or radians).
    pub tolerance: f64,
    /// Width c of the Cauchy kernel on robust edges, in units of χ (√(eᵀ Ω e)).
    pub cauchy_width: f64,
}

impl Default for OptimizerParams {
    fn default() -> Self {
        Self {
            max_iterations: 30,
            tolerance: 1e-6,
            cauchy_width: 3.0,
        }
    }
}

/// What an optimisation did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OptimizeReport {
    /// Iterations run (accepted or not).
    pub iterations: usize,
    /// Robust cost before and after.
    pub initial_cost: f64,
    /// Robust cost after.
    pub final_cost: f64,
}

/// A planar pose graph.
#[derive(Clone, Debug, Default)]
pub struct PoseGraph {
    /// Node poses, map frame; node 0 is fixed.
    pub nodes: Vec<Pose2>,
    /// The constraints.
    pub edges: Vec<Edge>,
}

/// The residual of `edge` at the poses `a` (from) and `b` (to).
pub fn residual(edge: &Edge, a: &Pose2, b: &Pose2) -> Vector3<f64> {
    let e = edge.measurement.relative(&a.relative(b));
    Vector3::new(e.x, e.y, e.theta)
}

/// The edge's χ² = eᵀ Ω e at the poses `a` (from) and `b` (to).
pub fn chi2(edge: &Edge, a: &Pose2, b: &Pose2) -> f64 {
    let e = residual(edge, a, b);
    e.dot(&(edge.information * e))
}

/// Jacobians of [`residual`] with respect to the `from` and `to` poses (x, y, θ each).
fn jacobians(edge: &Edge, a: &Pose2, b: &Pose2) -> (Matrix3<f64>, Matrix3<f64>) {
    let (si, ci) = a.theta.sin_cos();
    let (sz, cz) = edge.measurement.theta.sin_cos();
    // Rᵢᵀ, its derivative in θᵢ, and R_zᵀ.
    let ri_t = nalgebra::Matrix2::new(ci, si, -si, ci);
    let dri_t = nalgebra::Matrix2::new(-si, ci, -ci, -si);
    let rz_t = nalgebra::Matrix2::new(cz, sz, -sz, cz);
    let dt = nalgebra::Vector2::new(b.x - a.x, b.y - a.y);
    let top = rz_t * ri_t;
    let dtheta = rz_t * dri_t * dt;
    let ja = Matrix3::new(
        -top[(0, 0)],
        -top[(0, 1)],
        dtheta[0],
        -top[(1, 0)],
        -top[(1, 1)],
        dtheta[1],
        0.0,
        0.0,
        -1.0,
    );
    let jb = Matrix3::new(
        top[(0, 0)],
        top[(0, 1)],
        0.0,
        top[(1, 0)],
        top[(1, 1)],
        0.0,
        0.0,
        0.0,
        1.0,
    );
    (ja, jb)
}

impl PoseGraph {
    /// The robust weight of an edge at χ² = `s`: 1 for plain edges, the Cauchy weight
    /// 1 / (1 + s / c²) for robust ones.
    fn weight(edge: &Edge, s: f64, params: &OptimizerParams) -> f64 {
        if edge.robust {
            let c2 = params.cauchy_width * params.cauchy_width;
            1.0 / (1.0 + s / c2)
        } else {
            1.0
        }
    }

    /// The cost Σ ρ(eᵀ Ω e) at `poses` (ρ = identity for plain edges, Cauchy for robust).
    pub fn cost(&self, poses: &[Pose2], params: &OptimizerParams) -> f64 {
        let c2 = params.cauchy_width * params.cauchy_width;
        self.edges
            .iter()
            .map(|e| {
                let s = chi2(e, &poses[e.from], &poses[e.to]);
                if e.robust {
                    c2 * (s / c2).ln_1p()
                } else {
                    s
                }
            })
            .sum()
    }

    /// Optimises the node poses in place (node 0 stays). Returns `None`, leaving the poses as
    /// they were, when the normal equations cannot be factored (an unconstrained node).
    pub fn optimize(&mut self, params: &OptimizerParams) -> Option<OptimizeReport> {
        let n = self.nodes.len();
        if n < 2 || self.edges.is_empty() {
            let cost = self.cost(&self.nodes, params);
            return Some(OptimizeReport {
                iterations: 0,
                initial_cost: cost,
                final_cost: cost,
            });
        }
        let unknowns = 3 * (n - 1);
        let mut poses = self.nodes.clone();
        let initial_cost = self.cost(&poses, params);
        let mut cost = initial_cost;
        let mut lambda = 1e-6;
        let mut iterations = 0;
        while iterations < params.max_iterations {
            iterations += 1;
            let (blocks, gradient) = self.normal_equations(&poses, params);
            let step = solve(&blocks, &gradient, unknowns, lambda)?;
            let mut trial = poses.clone();
            let mut largest = 0.0f64;
            for (i, pose) in trial.iter_mut().enumerate().skip(1) {
                let k = 3 * (i - 1);
                largest = largest.max(step[k].abs().max(step[k + 1].abs()).max(step[k + 2].abs()));
                *pose = Pose2::new(
                    pose.x + step[k],
                    pose.y + step[k + 1],
                    pose.theta + step[k + 2],
                );
            }
            let trial_cost = self.cost(&trial, params);
            if trial_cost <= cost {
                poses = trial;
                cost = trial_cost;
                lambda = (lambda / 10.0).max(1e-12);
                if largest < params.tolerance {
                    break;
                }
            } else {
                lambda *= 10.0;
                if lambda > 1e8 {
                    break;
                }
            }
        }
        self.nodes = poses;
        Some(OptimizeReport {
            iterations,
            initial_cost,
            final_cost: cost,
        })
    }

    /// The lower-triangle 3 × 3 blocks of JᵀWΩJ (keyed by (row node, column node), both ≥ 1,
    /// row ≥ column) and the gradient JᵀWΩe over the unknowns (nodes 1..n).
    #[allow(clippy::type_complexity)]
    fn normal_equations(
        &self,
        poses: &[Pose2],
        params: &OptimizerParams,
    ) -> (BTreeMap<(usize, usize), Matrix3<f64>>, Vec<f64>) {
        let mut blocks: BTreeMap<(usize, usize), Matrix3<f64>> = BTreeMap::new();
        let mut gradient = vec![0.0; 3 * (poses.len() - 1)];
        for edge in &self.edges {
            let (a, b) = (&poses[edge.from], &poses[edge.to]);
            let e = residual(edge, a, b);
            let s = e.dot(&(edge.information * e));
            let omega = edge.information * Self::weight(edge, s, params);
            let (ja, jb) = jacobians(edge, a, b);
            let parts = [(edge.from, ja), (edge.to, jb)];
            for &(i, ji) in &parts {
                if i == 0 {
                    continue;
                }
                let g = ji.transpose() * omega * e;
                for r in 0..3 {
                    gradient[3 * (i - 1) + r] += g[r];
                }
                for &(j, jj) in &parts {
                    if j == 0 || j > i {
                        continue;
                    }
                    let block = ji.transpose() * omega * jj;
                    *blocks.entry((i, j)).or_insert_with(Matrix3::zeros) += block;
                }
            }
        }
        (blocks, gradient)
    }
}

/// Solves (H + λ diag(H)) Δ = −g by sparse Cholesky; H is given by its lower blocks.
fn solve(
    blocks: &BTreeMap<(usize, usize), Matrix3<f64>>,
    gradient: &[f64],
    unknowns: usize,
    lambda: f64,
) -> Option<Vec<f64>> {
    let mut triplets = Vec::with_capacity(blocks.len() * 9);
    for (&(i, j), block) in blocks {
        let (r0, c0) = (3 * (i - 1), 3 * (j - 1));
        for r in 0..3 {
            for c in 0..3 {
                if r0 + r < c0 + c {
                    continue; // the lower triangle only
                }
                let mut v = block[(r, c)];
                if i == j && r == c {
                    v += lambda * v.max(1e-9);
                }
                triplets.push(Triplet::new(r0 + r, c0 + c, v));
            }
        }
    }
    let h =
        SparseColMat::<usize, f64>::try_new_from_triplets(unknowns, unknowns, &triplets).ok()?;
    let llt = h.sp_cholesky(Side::Lower).ok()?;
    let mut rhs = Mat::<f64>::from_fn(unknowns, 1, |r, _| -gradient[r]);
    llt.solve_in_place(rhs.as_mut());
    let step: Vec<f64> = (0..unknowns).map(|r| rhs[(r, 0)]).collect();
    step.iter().all(|v| v.is_finite()).then_some(step)
}

/// The information matrix of independent errors with standard deviations `std_xy` (metres,
/// for x and y) and `std_theta` (radians).
pub fn diagonal_information(std_xy: f64, std_theta: f64) -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(
        1.0 / (std_xy * std_xy),
        1.0 / (std_xy * std_xy),
        1.0 / (std_theta * std_theta),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pose::wrap_angle;

    fn edge(from: usize, to: usize, z: Pose2, robust: bool) -> Edge {
        Edge {
            from,
            to,
            measurement: z,
            information: diagonal_information(0.05, 0.01),
            robust,
        }
    }

    /// A square of side 10 m driven counter-clockwise, one node per corner and per midpoint.
    fn square_truth() -> Vec<Pose2> {
        let mut out = Vec::new();
        let mut p = Pose2::IDENTITY;
        for k in 0..8 {
            out.push(p);
            let turn = if k % 2 == 1 {
                std::f64::consts::FRAC_PI_2
            } else {
                0.0
            };
            p = p.compose(&Pose2::new(5.0, 0.0, turn));
        }
        out
    }

    #[test]
    fn jacobians_match_finite_differences() {
        let e = edge(0, 1, Pose2::new(0.7, -0.2, 0.4), false);
        let a = Pose2::new(1.0, 2.0, 0.3);
        let b = Pose2::new(1.5, 2.4, 0.9);
        let (ja, jb) = jacobians(&e, &a, &b);
        let h = 1e-6;
        for k in 0..3 {
            let mut d = [0.0; 3];
            d[k] = h;
            let a2 = Pose2::new(a.x + d[0], a.y + d[1], a.theta + d[2]);
            let b2 = Pose2::new(b.x + d[0], b.y + d[1], b.theta + d[2]);
            let na = (residual(&e, &a2, &b) - residual(&e, &a, &b)) / h;
            let nb = (residual(&e, &a, &b2) - residual(&e, &a, &b)) / h;
            for r in 0..3 {
                assert!((na[r] - ja[(r, k)]).abs() < 1e-5, "A[{r},{k}]");
                assert!((nb[r] - jb[(r, k)]).abs() < 1e-5, "B[{r},{k}]");
            }
        }
    }

    #[test]
    fn a_loop_closure_pulls_a_drifted_square_back() {
        // Odometry edges with a heading bias of 5° per edge; one loop edge from the last node
        // to the first says where it truly is. The optimum spreads the correction, so the
        // last node lands near its true pose (the closure's information dominates the rest).
        let truth = square_truth();
        let n = truth.len();
        let mut g = PoseGraph::default();
        let bias = 5f64.to_radians();
        let mut p = Pose2::IDENTITY;
        for i in 0..n {
            g.nodes.push(p);
            if i + 1 < n {
                let z = truth[i].relative(&truth[i + 1]);
                let biased = Pose2::new(z.x, z.y, z.theta + bias);
                g.edges.push(edge(i, i + 1, biased, false));
                p = p.compose(&biased);
            }
        }
        let closing = truth[n - 1].relative(&truth[0]);
        g.edges.push(Edge {
            information: diagonal_information(0.01, 0.002),
            ..edge(n - 1, 0, closing, false)
        });
        let before = g.nodes[n - 1].distance(&truth[n - 1]);
        let report = g.optimize(&OptimizerParams::default()).unwrap();
        let after = g.nodes[n - 1].distance(&truth[n - 1]);
        assert!(before > 2.0, "the drift is large: {before}");
        assert!(after < 0.5, "closed: {after} (was {before})");
        assert!(report.final_cost < report.initial_cost);
        assert_eq!(g.nodes[0], Pose2::IDENTITY);
    }

    #[test]
    fn consistent_edges_are_met_exactly() {
        // Edges that all agree with one trajectory: the optimum is that trajectory.
        let truth = square_truth();
        let mut g = PoseGraph {
            nodes: truth
                .iter()
                .map(|p| Pose2::new(p.x + 0.3, p.y - 0.2, p.theta + 0.05))
                .collect(),
            edges: Vec::new(),
        };
        g.nodes[0] = truth[0];
        for i in 0..truth.len() - 1 {
            g.edges
                .push(edge(i, i + 1, truth[i].relative(&truth[i + 1]), false));
        }
        g.edges
            .push(edge(7, 0, truth[7].relative(&truth[0]), false));
        g.edges
            .push(edge(2, 6, truth[2].relative(&truth[6]), false));
        g.optimize(&OptimizerParams::default()).unwrap();
        for (p, t) in g.nodes.iter().zip(&truth) {
            assert!(p.distance(t) < 1e-6 && wrap_angle(p.theta - t.theta).abs() < 1e-6);
        }
    }

    #[test]
    fn the_cauchy_kernel_keeps_a_false_closure_from_bending_the_map() {
        // Exact odometry and one true closure; a false closure claims node 4 sits 3 m from
        // where it is. As a plain edge it would drag the square; as a robust edge it does not.
        let truth = square_truth();
        let build = |robust: bool| {
            let mut g = PoseGraph {
                nodes: truth.clone(),
                edges: Vec::new(),
            };
            for i in 0..truth.len() - 1 {
                g.edges
                    .push(edge(i, i + 1, truth[i].relative(&truth[i + 1]), false));
            }
            g.edges
                .push(edge(7, 0, truth[7].relative(&truth[0]), robust));
            let wrong = truth[0]
                .relative(&truth[4])
                .compose(&Pose2::new(3.0, 0.0, 0.0));
            g.edges.push(edge(0, 4, wrong, robust));
            g.optimize(&OptimizerParams::default()).unwrap();
            g.nodes
                .iter()
                .zip(&truth)
                .map(|(p, t)| p.distance(t))
                .fold(0.0, f64::max)
        };
        let plain = build(false);
        let robust = build(true);
        assert!(plain > 0.5, "a plain false edge bends the map: {plain}");
        assert!(robust < 0.05, "the kernel keeps it straight: {robust}");
    }

    #[test]
    fn an_unconstrained_node_fails_without_changing_the_graph() {
        let mut g = PoseGraph {
            nodes: vec![
                Pose2::IDENTITY,
                Pose2::new(1.0, 0.0, 0.0),
                Pose2::new(2.0, 0.0, 0.0),
            ],
            edges: vec![edge(0, 1, Pose2::new(1.0, 0.0, 0.0), false)],
        };
        let before = g.nodes.clone();
        assert!(g.optimize(&OptimizerParams::default()).is_none());
        assert_eq!(g.nodes, before);
    }
}
